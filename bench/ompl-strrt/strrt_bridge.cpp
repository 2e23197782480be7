// OMPL side of the planning-in-time comparison (src/main.rs), linked into the same process.
//
// One call plans one leg in space and time with OMPL's ST-RRT* (Grothe et al. 2022) in
// OMPL's SpaceTimeStateSpace (R³ × time, motions straight in space-time at a speed <= vMax).
// The validity model is skyrelay's own: OMPL's state validity checker and motion validator
// call back into Rust (World::is_point_free / is_segment_free for the statics, and
// SpaceTime::is_point_free_at / is_segment_free for the movers at the times they are flown),
// so both planners answer every query with the same code.
//
// Timing, on this thread's CPU clock: from the creation of the state space to the solution
// path read back (state space, SpaceInformation, SimpleSetup, setup(), solve(), path).
// Termination: a PlannerTerminationCondition built on a plain function evaluated by the
// planner's own loop (no timer thread): stop once the best solution arrives no later than
// `target_arrival_s`, or after `cpu_cap_ms`.
#include <ompl/base/MotionValidator.h>
#include <ompl/base/goals/GoalState.h>
#include <ompl/base/spaces/RealVectorStateSpace.h>
#include <ompl/base/spaces/SpaceTimeStateSpace.h>
#include <ompl/geometric/SimpleSetup.h>
#include <ompl/geometric/planners/rrt/STRRTstar.h>
#include <ompl/util/Console.h>
#include <ompl/util/RandomNumbers.h>

#include <time.h>

#include <cmath>
#include <cstdint>
#include <limits>
#include <memory>

namespace ob = ompl::base;
namespace og = ompl::geometric;

extern "C" {
// p: x, y, z [m] (NED), t [s].
typedef int (*sky_point_free_fn)(const void *ctx, const double *p);
typedef int (*sky_segment_free_fn)(const void *ctx, const double *a, const double *b);

struct StrrtRequest {
  double lo[3], hi[3];       // bounds of the centre, NED [m]
  double start[3];           // NED [m]
  double depart_s;           // the start's time [s]
  double approach[3];        // the goal: the approach point above the leg's goal, NED [m]
  double v_max;              // largest speed [m/s]
  double range;              // ST-RRT*'s range (extension length in its distance) [m]
  uint32_t seed;
  double target_arrival_s;   // stop once the best solution arrives by then [s]
  double cpu_cap_ms;         // or after this long [ms]
};

struct StrrtResult {
  int solved;                // an exact solution
  int reached;               // its arrival <= target_arrival_s
  double ms;                 // setup + solve + path, thread CPU time [ms]
  double first_ms;           // when the first solution was seen [ms] (< 0: none)
  double first_arrival_s;    // its arrival [s]
  double arrival_s;          // the best solution's arrival [s]
  uint64_t ptc_calls;        // termination-condition evaluations (~ iterations)
  int points;                // states written (x, y, z, t each)
};

int strrt_bridge_plan(const StrrtRequest *req, const void *ctx, sky_point_free_fn point_free,
                      sky_segment_free_fn segment_free, StrrtResult *out, double *path, int path_capacity);
}

namespace {

double thread_cpu_ms() {
  timespec ts;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return ts.tv_sec * 1e3 + ts.tv_nsec * 1e-6;
}

void to_xyzt(const ob::State *s, double *p) {
  const auto *c = s->as<ob::CompoundState>();
  const auto *r = c->as<ob::RealVectorStateSpace::StateType>(0);
  p[0] = r->values[0];
  p[1] = r->values[1];
  p[2] = r->values[2];
  p[3] = ob::SpaceTimeStateSpace::getStateTime(s);
}

// A motion is valid when it goes forward in time, no faster than vMax, and skyrelay finds it
// free (statics and movers, straight at constant velocity).
class SpaceTimeCallbackValidator : public ob::MotionValidator {
 public:
  SpaceTimeCallbackValidator(const ob::SpaceInformationPtr &si, const void *ctx, sky_segment_free_fn f,
                             double v_max)
      : ob::MotionValidator(si), ctx_(ctx), f_(f), v_max_(v_max) {}
  bool checkMotion(const ob::State *s1, const ob::State *s2) const override {
    double a[4], b[4];
    to_xyzt(s1, a);
    to_xyzt(s2, b);
    const double dt = b[3] - a[3];
    const double dx = std::sqrt((b[0] - a[0]) * (b[0] - a[0]) + (b[1] - a[1]) * (b[1] - a[1]) +
                                (b[2] - a[2]) * (b[2] - a[2]));
    bool ok = dt > 0.0 && dx <= v_max_ * dt * (1.0 + 1e-12) && si_->isValid(s2) && f_(ctx_, a, b) != 0;
    if (ok) ++valid_; else ++invalid_;
    return ok;
  }
  bool checkMotion(const ob::State *, const ob::State *, std::pair<ob::State *, double> &) const override {
    throw ompl::Exception("SpaceTimeCallbackValidator", "checkMotion with a last valid state is not used");
  }

 private:
  const void *ctx_;
  sky_segment_free_fn f_;
  double v_max_;
};

double path_arrival(const ob::PathPtr &p) {
  auto *g = p->as<og::PathGeometric>();
  if (g->getStateCount() == 0) return std::numeric_limits<double>::infinity();
  return ob::SpaceTimeStateSpace::getStateTime(g->getState(g->getStateCount() - 1));
}

}  // namespace

extern "C" int strrt_bridge_plan(const StrrtRequest *req, const void *ctx, sky_point_free_fn point_free,
                                 sky_segment_free_fn segment_free, StrrtResult *out, double *path,
                                 int path_capacity) {
  static bool quiet = false;
  if (!quiet) {
    ompl::msg::setLogLevel(ompl::msg::LOG_NONE);
    quiet = true;
  }
  ompl::RNG::setSeed(req->seed);
  *out = StrrtResult{0, 0, 0.0, -1.0, NAN, NAN, 0, 0};
  const double cpu0 = thread_cpu_ms();

  auto position = std::make_shared<ob::RealVectorStateSpace>(3);
  ob::RealVectorBounds b(3);
  for (int i = 0; i < 3; ++i) {
    b.setLow(i, req->lo[i]);
    b.setHigh(i, req->hi[i]);
  }
  position->setBounds(b);
  auto space = std::make_shared<ob::SpaceTimeStateSpace>(position, req->v_max);
  // Time left unbounded (no setTimeBounds: bounds of [0, inf] would count as bounded and be
  // sampled uniformly): ST-RRT* then grows its time bound in batches, its intended use. It
  // scales those bounds from the start's time, which the caller therefore sets to 0.
  auto si = std::make_shared<ob::SpaceInformation>(space);
  si->setStateValidityChecker([ctx, point_free](const ob::State *s) {
    double p[4];
    to_xyzt(s, p);
    return point_free(ctx, p) != 0;
  });
  si->setMotionValidator(std::make_shared<SpaceTimeCallbackValidator>(si, ctx, segment_free, req->v_max));
  og::SimpleSetup ss(si);
  ob::ScopedState<> s(space), g(space);
  for (int i = 0; i < 3; ++i) {
    s[i] = req->start[i];
    g[i] = req->approach[i];
  }
  s[3] = req->depart_s;
  g[3] = req->depart_s;  // the goal's time is free: ST-RRT* samples it
  ss.setStartAndGoalStates(s, g);
  auto planner = std::make_shared<og::STRRTstar>(si);
  planner->setRange(req->range);
  ss.setPlanner(planner);
  ss.setup();

  auto pdef = ss.getProblemDefinition();
  uint64_t calls = 0;
  double first_ms = -1.0, first_arrival = NAN, best = std::numeric_limits<double>::infinity();
  const double target = req->target_arrival_s, cap = req->cpu_cap_ms;
  // Each solution ST-RRT* finds (its cost: the arrival time, MinimizeArrivalTime).
  pdef->setIntermediateSolutionCallback(
      [&](const ob::Planner *, const std::vector<const ob::State *> &states, const ob::Cost) {
        if (states.empty()) return;
        const double arrival = ob::SpaceTimeStateSpace::getStateTime(states.back());
        if (first_ms < 0.0) {
          first_ms = thread_cpu_ms() - cpu0;
          first_arrival = arrival;
        }
        best = std::min(best, arrival);
      });
  ob::PlannerTerminationCondition ptc([&]() {
    ++calls;
    return best <= target || thread_cpu_ms() - cpu0 > cap;
  });
  ob::PlannerStatus status = ss.solve(ptc);
  int points = 0;
  double arrival = NAN;
  if (status == ob::PlannerStatus::EXACT_SOLUTION) {
    auto best = pdef->getSolutionPath();
    arrival = path_arrival(best);
    auto *pg = best->as<og::PathGeometric>();
    for (std::size_t i = 0; i < pg->getStateCount() && points < path_capacity; ++i, ++points) {
      to_xyzt(pg->getState(i), path + 4 * points);
    }
  }
  out->ms = thread_cpu_ms() - cpu0;
  out->solved = status == ob::PlannerStatus::EXACT_SOLUTION;
  out->reached = out->solved && arrival <= target;
  out->first_ms = first_ms;
  out->first_arrival_s = first_arrival;
  out->arrival_s = arrival;
  out->ptc_calls = calls;
  out->points = points;
  return points;
}
