// OMPL side of the fair benchmark (bench/ompl/src/main.rs), linked into the same process.
//
// One call plans one leg with one OMPL planner. The collision model is skyrelay's own: OMPL's
// state validity checker and motion validator call back into Rust (World::is_point_free and
// World::is_segment_free, the exact capsule test), so both sides answer every query with the
// same code at the same cost.
//
// Timing: from the creation of the state space to the solution path read back (state space,
// SimpleSetup, setup(), solve(), path), on std::chrono::steady_clock. Termination is a
// PlannerTerminationCondition built on a plain function evaluated by the planner's own loop
// (no timer thread, unlike solve(double)): an iteration cap for RRT and RRT-Connect (the same
// cap as skyrelay's max_iterations; both stop at their first solution anyway), and for the
// asymptotically optimal planners a target cost or a wall-time cap read in that function.
//
// Goals: RRT and RRT-Connect get skyrelay's goal test (within range_goal of the approach point
// and a free straight motion to it; the path is completed with that motion). RRT*, BIT* and
// ABIT* get the approach point itself (a GoalState with a zero threshold): the optimum of the
// two problems is the same path (skyrelay's RRT* path also ends at the approach point), and
// BIT*/ABIT* only ever connect to goal samples anyway.
#include <ompl/base/MotionValidator.h>
#include <ompl/base/goals/GoalState.h>
#include <ompl/base/objectives/PathLengthOptimizationObjective.h>
#include <ompl/base/spaces/RealVectorStateSpace.h>
#include <ompl/geometric/PathSimplifier.h>
#include <ompl/geometric/SimpleSetup.h>
#include <ompl/geometric/planners/informedtrees/ABITstar.h>
#include <ompl/geometric/planners/informedtrees/BITstar.h>
#include <ompl/geometric/planners/rrt/RRT.h>
#include <ompl/geometric/planners/rrt/RRTConnect.h>
#include <ompl/geometric/planners/rrt/RRTstar.h>
#include <ompl/util/Console.h>
#include <ompl/util/RandomNumbers.h>

#include <time.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <memory>

namespace ob = ompl::base;
namespace og = ompl::geometric;

extern "C" {
typedef int (*sky_point_free_fn)(const void *ctx, const double *p);
typedef int (*sky_segment_free_fn)(const void *ctx, const double *a, const double *b);

struct OmplLeg {
  double lo[3], hi[3];   // bounds of the state (the centre), NED [m]
  double start[3];       // NED [m]
  double approach[3];    // the approach point above the goal, NED [m]
  double range_goal;     // goal region radius (RRT, RRT-Connect) [m]
  double delta;          // range (RRT family) [m]
};

// planner: 0 RRT, 1 RRT-Connect, 2 RRT*, 3 BIT*, 4 ABIT*
struct OmplRequest {
  int planner;
  double goal_bias;        // RRT, RRT*; < 0: OMPL's default
  uint32_t seed;
  uint64_t max_iterations; // RRT, RRT-Connect: termination-condition evaluations
  double target_cost;      // RRT*, BIT*, ABIT*: stop once the path start..approach is this short [m]
  double time_cap_s;       // RRT*, BIT*, ABIT*: give up after this long [s]
  int simplify;            // 1: SimpleSetup::simplifySolution() on the path start..approach, inside the timing
  int thread_cpu;          // 1: ms is this thread's CPU time (CLOCK_THREAD_CPUTIME_ID); 0: steady_clock wall time
};

struct OmplResult {
  int solved;              // an exact solution
  int reached;             // optimal planners: cost <= target_cost
  double ms;               // setup + solve + path [ms]
  uint64_t ptc_calls;      // termination-condition evaluations (~ iterations)
  int points;              // path points written (start .. approach)
};

int ompl_bridge_plan(const OmplLeg *leg, const OmplRequest *req, const void *ctx, sky_point_free_fn point_free,
                     sky_segment_free_fn segment_free, OmplResult *out, double *path, int path_capacity);

// Simplifies a given path (start .. approach) with OMPL's PathSimplifier::simplifyMax, the
// procedure SimpleSetup::simplifySolution() runs; for comparing the two simplifiers on the same
// input paths. Returns the number of points written to `out_path`; `*ms` the thread CPU time it took.
int ompl_bridge_simplify(const OmplLeg *leg, uint32_t seed, const void *ctx, sky_point_free_fn point_free,
                         sky_segment_free_fn segment_free, const double *in_path, int in_points, double *out_path,
                         int out_capacity, double *ms);
}

namespace {

// This thread's CPU time [ms]: what the bench measures by default on a shared machine, where
// a wall-clock interval also holds the time other processes ran (the Rust side reads the same
// clock).
double thread_cpu_ms() {
  timespec ts;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return ts.tv_sec * 1e3 + ts.tv_nsec * 1e-6;
}

// The state space of a leg: the centre's position, within the leg's bounds.
std::shared_ptr<ob::RealVectorStateSpace> bounded_space(const OmplLeg *leg) {
  auto space = std::make_shared<ob::RealVectorStateSpace>(3);
  ob::RealVectorBounds b(3);
  for (int i = 0; i < 3; ++i) {
    b.setLow(i, leg->lo[i]);
    b.setHigh(i, leg->hi[i]);
  }
  space->setBounds(b);
  return space;
}

void to_xyz(const ob::State *s, double *p) {
  const auto *r = s->as<ob::RealVectorStateSpace::StateType>();
  p[0] = r->values[0];
  p[1] = r->values[1];
  p[2] = r->values[2];
}

class CallbackMotionValidator : public ob::MotionValidator {
 public:
  CallbackMotionValidator(const ob::SpaceInformationPtr &si, const void *ctx, sky_segment_free_fn f)
      : ob::MotionValidator(si), ctx_(ctx), f_(f) {}
  bool checkMotion(const ob::State *s1, const ob::State *s2) const override {
    double a[3], b[3];
    to_xyz(s1, a);
    to_xyz(s2, b);
    bool ok = f_(ctx_, a, b) != 0;
    if (ok) ++valid_; else ++invalid_;
    return ok;
  }
  bool checkMotion(const ob::State *s1, const ob::State *s2, std::pair<ob::State *, double> &last) const override {
    if (checkMotion(s1, s2)) return true;
    si_->copyState(last.first, s1);
    last.second = 0.0;
    return false;
  }

 private:
  const void *ctx_;
  sky_segment_free_fn f_;
};

// skyrelay's goal test: within range_goal of the approach point and a free motion to it.
class ApproachGoal : public ob::GoalState {
 public:
  ApproachGoal(const ob::SpaceInformationPtr &si, const void *ctx, sky_segment_free_fn f, const double *approach)
      : ob::GoalState(si), ctx_(ctx), f_(f) {
    for (int i = 0; i < 3; ++i) approach_[i] = approach[i];
  }
  bool isSatisfied(const ob::State *st, double *distance) const override {
    if (!ob::GoalState::isSatisfied(st, distance)) return false;
    double p[3];
    to_xyz(st, p);
    return f_(ctx_, p, approach_) != 0;
  }
  bool isSatisfied(const ob::State *st) const override { return isSatisfied(st, nullptr); }

 private:
  const void *ctx_;
  sky_segment_free_fn f_;
  double approach_[3];
};

}  // namespace

extern "C" int ompl_bridge_plan(const OmplLeg *leg, const OmplRequest *req, const void *ctx,
                                sky_point_free_fn point_free, sky_segment_free_fn segment_free, OmplResult *out,
                                double *path, int path_capacity) {
  static bool quiet = false;
  if (!quiet) {
    ompl::msg::setLogLevel(ompl::msg::LOG_NONE);
    quiet = true;
  }
  // Re-seeds OMPL's seed generator: the RNGs created after this call (planner, sampler) draw
  // a sequence fixed by the seed (OMPL warns that sampling already started; silenced).
  ompl::RNG::setSeed(req->seed);
  *out = OmplResult{0, 0, 0.0, 0, 0};
  const bool optimal = req->planner >= 2;
  using Clock = std::chrono::steady_clock;
  const auto t0 = Clock::now();
  const double cpu0 = thread_cpu_ms();

  auto space = bounded_space(leg);
  og::SimpleSetup ss(space);
  auto si = ss.getSpaceInformation();
  ss.setStateValidityChecker([ctx, point_free](const ob::State *s) {
    double p[3];
    to_xyz(s, p);
    return point_free(ctx, p) != 0;
  });
  si->setMotionValidator(std::make_shared<CallbackMotionValidator>(si, ctx, segment_free));
  ob::ScopedState<> s(space), g(space);
  for (int i = 0; i < 3; ++i) {
    s[i] = leg->start[i];
    g[i] = leg->approach[i];
  }
  ss.setStartState(s);
  if (optimal) {
    auto goal = std::make_shared<ob::GoalState>(si);
    goal->setState(g);
    goal->setThreshold(1e-9);  // GoalRegion::isSatisfied is strict (d < threshold)
    ss.setGoal(goal);
    auto objective = std::make_shared<ob::PathLengthOptimizationObjective>(si);
    objective->setCostThreshold(ob::Cost(req->target_cost));
    ss.setOptimizationObjective(objective);
  } else {
    auto goal = std::make_shared<ApproachGoal>(si, ctx, segment_free, leg->approach);
    goal->setState(g);
    goal->setThreshold(leg->range_goal);
    ss.setGoal(goal);
  }
  ob::PlannerPtr planner;
  switch (req->planner) {
    case 0: {
      auto r = std::make_shared<og::RRT>(si);
      r->setRange(leg->delta);
      if (req->goal_bias >= 0.0) r->setGoalBias(req->goal_bias);
      planner = r;
      break;
    }
    case 1: {
      auto r = std::make_shared<og::RRTConnect>(si);
      r->setRange(leg->delta);
      planner = r;
      break;
    }
    case 2: {
      auto r = std::make_shared<og::RRTstar>(si);
      r->setRange(leg->delta);
      if (req->goal_bias >= 0.0) r->setGoalBias(req->goal_bias);
      planner = r;
      break;
    }
    case 3:
      planner = std::make_shared<og::BITstar>(si);
      break;
    case 4:
      planner = std::make_shared<og::ABITstar>(si);
      break;
    default:
      return 1;
  }
  ss.setPlanner(planner);
  // Reached the target cost: reported by the planners that publish intermediate solutions;
  // the objective's cost threshold makes them stop on their own as well.
  bool reached = false;
  const double target = req->target_cost;
  if (optimal) {
    ss.getProblemDefinition()->setIntermediateSolutionCallback(
        [&reached, target](const ob::Planner *, const std::vector<const ob::State *> &, const ob::Cost c) {
          if (c.value() <= target) reached = true;
        });
  }
  ss.setup();
  uint64_t calls = 0;
  const uint64_t max_calls = req->max_iterations;
  const auto deadline = t0 + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(req->time_cap_s));
  ob::PlannerTerminationCondition ptc(
      optimal ? ob::PlannerTerminationConditionFn([&]() {
        ++calls;
        return reached || Clock::now() >= deadline;
      })
              : ob::PlannerTerminationConditionFn([&]() { return ++calls > max_calls; }));
  ob::PlannerStatus status = ss.solve(ptc);
  const bool exact = status == ob::PlannerStatus::EXACT_SOLUTION;
  int points = 0;
  double cost = 0.0;
  if (exact) {
    auto &p = ss.getSolutionPath();
    double last[3];
    to_xyz(p.getState(p.getStateCount() - 1), last);
    // RRT / RRT-Connect end in the goal region: complete with the (checked) motion to the approach point.
    if (last[0] != leg->approach[0] || last[1] != leg->approach[1] || last[2] != leg->approach[2]) p.append(g.get());
    // OMPL's default simplification (simplifyMax: vertex reduction, partial shortcuts, a
    // better-goal search, B-spline smoothing, repeated until the vertex reduction stops
    // gaining), on the whole path start .. approach point, as skyrelay shortcuts it.
    if (req->simplify == 1) ss.simplifySolution();
    cost = p.length();
    for (std::size_t i = 0; i < p.getStateCount() && points < path_capacity; ++i, ++points)
      to_xyz(p.getState(i), path + 3 * points);
  }
  const auto t1 = Clock::now();
  const double cpu1 = thread_cpu_ms();
  out->solved = exact ? 1 : 0;
  out->reached = (exact && optimal && cost <= target) ? 1 : 0;
  out->ms = req->thread_cpu ? cpu1 - cpu0 : std::chrono::duration<double, std::milli>(t1 - t0).count();
  out->ptc_calls = calls;
  out->points = points;
  return 0;
}

extern "C" int ompl_bridge_simplify(const OmplLeg *leg, uint32_t seed, const void *ctx, sky_point_free_fn point_free,
                                    sky_segment_free_fn segment_free, const double *in_path, int in_points,
                                    double *out_path, int out_capacity, double *ms) {
  ompl::msg::setLogLevel(ompl::msg::LOG_NONE);
  ompl::RNG::setSeed(seed);
  auto space = bounded_space(leg);
  auto si = std::make_shared<ob::SpaceInformation>(space);
  si->setStateValidityChecker([ctx, point_free](const ob::State *s) {
    double p[3];
    to_xyz(s, p);
    return point_free(ctx, p) != 0;
  });
  si->setMotionValidator(std::make_shared<CallbackMotionValidator>(si, ctx, segment_free));
  si->setup();
  auto goal = std::make_shared<ob::GoalState>(si);
  ob::ScopedState<> g(space);
  for (int i = 0; i < 3; ++i) g[i] = in_path[3 * (in_points - 1) + i];
  goal->setState(g);
  goal->setThreshold(1e-9);
  og::PathGeometric path(si);
  ob::ScopedState<> s(space);
  for (int k = 0; k < in_points; ++k) {
    for (int i = 0; i < 3; ++i) s[i] = in_path[3 * k + i];
    path.append(s.get());
  }
  const double t0 = thread_cpu_ms();
  og::PathSimplifier simplifier(si, goal);
  simplifier.simplifyMax(path);
  *ms = thread_cpu_ms() - t0;
  int points = 0;
  for (std::size_t i = 0; i < path.getStateCount() && points < out_capacity; ++i, ++points)
    to_xyz(path.getState(i), out_path + 3 * points);
  return points;
}
