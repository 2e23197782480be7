// OMPL reference for skyrelay's planner benchmark.
//
// Plans the same legs, in the same world, with the same collision model as skyrelay's
// `World::is_point_free` / `World::is_segment_free` (src/world/mod.rs):
// - a state is valid when its centre is inside the closed bounds (only the centre is bounded),
//   the clearance sphere stays above the ground (`ground - z > clearance`), and the sphere is
//   farther than `clearance` from every obstacle (touching counts as a collision);
// - a motion is valid when both ends pass the bounds and ground tests (the bounds box and the
//   half-space above the ground are convex, so the whole segment then does) and the swept
//   sphere (a capsule) touches no obstacle. The capsule test is exact up to the search
//   tolerance: the distance from a point of the segment to a convex obstacle is a convex
//   function of the segment parameter, minimised by golden-section search, after an exact
//   pre-test that skips obstacles whose box grown by the clearance the segment misses (as
//   skyrelay's AABB ray pre-test does).
// Each leg's goal is the approach point `approach_height` above the goal. As in skyrelay, a
// state satisfies the goal when it is within `range_goal` of the approach point *and* the
// straight motion from it to the approach point is valid; the path is then completed with
// that motion and the vertical descent to the goal.
//
// Input (text, one item a line, NED metres; written by
// `cargo run --release --example plan_bench -- --export-ompl FILE`):
//   bounds xmin ymin zmin xmax ymax zmax
//   ground Z                          (the half-space z_ned >= Z is solid; skyrelay: Z = 0)
//   clearance R
//   delta D
//   range_goal G
//   approach_height H
//   box cx cy cz hx hy hz yaw         (half extents; yaw about the NED z axis [rad])
//   cyl cx cy cz radius half_height   (vertical axis)
//   leg sx sy sz gx gy gz
//
// Usage:
//   plan_legs SCENE.txt PLANNER SEEDS [--time S] [--simplify] [--goal-bias B] [--informed]
//     PLANNER: rrt | rrt-connect | rrt-star. --time: RRT* budget per leg [s] (default 0.05);
//     the other planners stop at their first solution (limit 10 s per leg). --simplify: run
//     SimpleSetup::simplifySolution() (to convergence) on start..approach, timed with the
//     planning. --goal-bias: override OMPL's default (0.05) for RRT and RRT*. --informed:
//     RRT* informed sampling (skyrelay's RRT* default).
//     Output: one line per seed, "seed S total_ms T length_m L solved N/6" (times and lengths
//     for all legs together; a leg without an exact solution counts as not solved).
//   plan_legs SCENE.txt check QUERIES.txt
//     QUERIES lines: "point x y z ANSWER" or "segment ax ay az bx by bz ANSWER" (ANSWER 1 free,
//     0 not, as skyrelay answered). Prints every disagreement and a summary; exit 1 if any
//     disagreement is farther than BOUNDARY_TOLERANCE_M from the boundary of the free set.
#include <ompl/base/MotionValidator.h>
#include <ompl/base/goals/GoalState.h>
#include <ompl/base/spaces/RealVectorStateSpace.h>
#include <ompl/geometric/SimpleSetup.h>
#include <ompl/geometric/planners/rrt/RRT.h>
#include <ompl/geometric/planners/rrt/RRTConnect.h>
#include <ompl/geometric/planners/rrt/RRTstar.h>
#include <ompl/util/Console.h>
#include <ompl/util/RandomNumbers.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <fstream>
#include <iostream>
#include <limits>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

namespace ob = ompl::base;
namespace og = ompl::geometric;
using V3 = std::array<double, 3>;

struct Obstacle {
  bool is_box;
  V3 c;
  V3 h;        // box half extents; for cylinders h[0] = radius, h[2] = half height
  double yaw;  // boxes only
  double cs = 1.0, sn = 0.0;
  V3 aabb_lo{}, aabb_hi{};  // world-axis bounding box

  void prepare() {
    cs = std::cos(yaw);
    sn = std::sin(yaw);
    V3 e;
    if (is_box) {
      e = {std::abs(cs) * h[0] + std::abs(sn) * h[1], std::abs(sn) * h[0] + std::abs(cs) * h[1], h[2]};
    } else {
      e = {h[0], h[0], h[2]};
    }
    for (int i = 0; i < 3; ++i) {
      aabb_lo[i] = c[i] - e[i];
      aabb_hi[i] = c[i] + e[i];
    }
  }

  double distance(const V3 &p) const {
    double dx = p[0] - c[0], dy = p[1] - c[1], dz = p[2] - c[2];
    if (is_box) {
      // Local frame: rotate by -yaw about z (skyrelay: pose rotation = rotation_z(yaw)).
      double lx = cs * dx + sn * dy, ly = -sn * dx + cs * dy;
      double qx = std::max(std::abs(lx) - h[0], 0.0), qy = std::max(std::abs(ly) - h[1], 0.0),
             qz = std::max(std::abs(dz) - h[2], 0.0);
      return std::sqrt(qx * qx + qy * qy + qz * qz);
    }
    double radial = std::max(std::sqrt(dx * dx + dy * dy) - h[0], 0.0);
    double axial = std::max(std::abs(dz) - h[2], 0.0);
    return std::sqrt(radial * radial + axial * axial);
  }

  // Exact: false only if the segment a-b misses the closed box `aabb` grown by r, in which
  // case every point of the segment is farther than r from the obstacle.
  bool segment_may_touch(const V3 &a, const V3 &b, double r) const {
    double t0 = 0.0, t1 = 1.0;
    for (int i = 0; i < 3; ++i) {
      double lo = aabb_lo[i] - r, hi = aabb_hi[i] + r, d = b[i] - a[i];
      if (d == 0.0) {
        if (a[i] < lo || a[i] > hi) return false;
        continue;
      }
      double u0 = (lo - a[i]) / d, u1 = (hi - a[i]) / d;
      if (u0 > u1) std::swap(u0, u1);
      t0 = std::max(t0, u0);
      t1 = std::min(t1, u1);
      if (t0 > t1) return false;
    }
    return true;
  }
};

struct Scene {
  V3 lo{}, hi{};
  bool has_ground = false;
  double ground = 0.0;
  double clearance = 0.4, delta = 5.0, range_goal = 3.0, approach = 5.0;
  std::vector<Obstacle> obstacles;
  std::vector<std::pair<V3, V3>> legs;

  // Bounds (closed) and ground, the convex part of the model.
  bool centre_allowed(const V3 &p) const {
    for (int i = 0; i < 3; ++i)
      if (!(p[i] >= lo[i] && p[i] <= hi[i])) return false;
    if (has_ground && ground - p[2] <= clearance) return false;
    return true;
  }
  bool point_free(const V3 &p) const {
    if (!centre_allowed(p)) return false;
    for (const auto &o : obstacles)
      if (o.distance(p) <= clearance) return false;
    return true;
  }
  // Smallest distance [m] from the segment to any obstacle (golden section to convergence);
  // used to report how close a disagreement is, not for planning.
  double segment_obstacle_distance(const V3 &a, const V3 &b) const {
    auto at = [&](double t) {
      return V3{a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1]), a[2] + t * (b[2] - a[2])};
    };
    double best = std::numeric_limits<double>::infinity();
    for (const auto &o : obstacles) {
      double lo_t = 0.0, hi_t = 1.0;
      const double g = 0.6180339887498949;
      double x1 = hi_t - g * (hi_t - lo_t), x2 = lo_t + g * (hi_t - lo_t);
      double f1 = o.distance(at(x1)), f2 = o.distance(at(x2));
      for (int it = 0; it < 200 && hi_t - lo_t > 1e-15; ++it) {
        if (f1 < f2) {
          hi_t = x2; x2 = x1; f2 = f1; x1 = hi_t - g * (hi_t - lo_t); f1 = o.distance(at(x1));
        } else {
          lo_t = x1; x1 = x2; f1 = f2; x2 = lo_t + g * (hi_t - lo_t); f2 = o.distance(at(x2));
        }
      }
      best = std::min({best, f1, f2, o.distance(a), o.distance(b)});
    }
    return best;
  }
  bool segment_free(const V3 &a, const V3 &b) const {
    if (!centre_allowed(a) || !centre_allowed(b)) return false;
    if (a == b) return point_free(a);
    auto at = [&](double t) {
      return V3{a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1]), a[2] + t * (b[2] - a[2])};
    };
    for (const auto &o : obstacles) {
      if (!o.segment_may_touch(a, b, clearance)) continue;
      // Golden-section search of the convex distance along the segment; stop early once a
      // point within the clearance is found.
      double fa = o.distance(a), fb = o.distance(b);
      if (fa <= clearance || fb <= clearance) return false;
      double lo_t = 0.0, hi_t = 1.0;
      const double g = 0.6180339887498949;
      double x1 = hi_t - g * (hi_t - lo_t), x2 = lo_t + g * (hi_t - lo_t);
      double f1 = o.distance(at(x1)), f2 = o.distance(at(x2));
      for (int it = 0; it < 80 && hi_t - lo_t > 1e-12; ++it) {
        if (std::min(f1, f2) <= clearance) return false;
        if (f1 < f2) {
          hi_t = x2; x2 = x1; f2 = f1; x1 = hi_t - g * (hi_t - lo_t); f1 = o.distance(at(x1));
        } else {
          lo_t = x1; x1 = x2; f1 = f2; x2 = lo_t + g * (hi_t - lo_t); f2 = o.distance(at(x2));
        }
      }
      if (std::min(f1, f2) <= clearance) return false;
    }
    return true;
  }
};

static V3 to_v3(const ob::State *s) {
  const auto *r = s->as<ob::RealVectorStateSpace::StateType>();
  return {r->values[0], r->values[1], r->values[2]};
}

class ExactMotionValidator : public ob::MotionValidator {
 public:
  ExactMotionValidator(const ob::SpaceInformationPtr &si, const Scene &scene)
      : ob::MotionValidator(si), scene_(scene) {}
  bool checkMotion(const ob::State *s1, const ob::State *s2) const override {
    bool ok = scene_.segment_free(to_v3(s1), to_v3(s2));
    if (ok) ++valid_; else ++invalid_;
    return ok;
  }
  bool checkMotion(const ob::State *s1, const ob::State *s2,
                   std::pair<ob::State *, double> &last) const override {
    if (checkMotion(s1, s2)) return true;
    si_->copyState(last.first, s1);
    last.second = 0.0;
    return false;
  }

 private:
  const Scene &scene_;
};

// skyrelay's goal test: within range_goal of the approach point and a free straight motion to it.
class ApproachGoal : public ob::GoalState {
 public:
  ApproachGoal(const ob::SpaceInformationPtr &si, const Scene &scene, const V3 &approach)
      : ob::GoalState(si), scene_(scene), approach_(approach) {}
  bool isSatisfied(const ob::State *st, double *distance) const override {
    return ob::GoalState::isSatisfied(st, distance) && scene_.segment_free(to_v3(st), approach_);
  }
  bool isSatisfied(const ob::State *st) const override { return isSatisfied(st, nullptr); }

 private:
  const Scene &scene_;
  V3 approach_;
};

static double dist(const V3 &a, const V3 &b) {
  return std::sqrt((a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) + (a[2] - b[2]) * (a[2] - b[2]));
}

static bool read_scene(const char *file, Scene &scene) {
  std::ifstream in(file);
  if (!in) { std::cerr << "cannot read " << file << "\n"; return false; }
  std::string line;
  while (std::getline(in, line)) {
    std::istringstream ls(line);
    std::string kind;
    if (!(ls >> kind) || kind[0] == '#') continue;
    if (kind == "bounds") ls >> scene.lo[0] >> scene.lo[1] >> scene.lo[2] >> scene.hi[0] >> scene.hi[1] >> scene.hi[2];
    else if (kind == "ground") { ls >> scene.ground; scene.has_ground = true; }
    else if (kind == "clearance") ls >> scene.clearance;
    else if (kind == "delta") ls >> scene.delta;
    else if (kind == "range_goal") ls >> scene.range_goal;
    else if (kind == "approach_height") ls >> scene.approach;
    else if (kind == "box") { Obstacle o{true, {}, {}, 0}; ls >> o.c[0] >> o.c[1] >> o.c[2] >> o.h[0] >> o.h[1] >> o.h[2] >> o.yaw; o.prepare(); scene.obstacles.push_back(o); }
    else if (kind == "cyl") { Obstacle o{false, {}, {}, 0}; ls >> o.c[0] >> o.c[1] >> o.c[2] >> o.h[0] >> o.h[2]; o.prepare(); scene.obstacles.push_back(o); }
    else if (kind == "leg") { V3 s, g; ls >> s[0] >> s[1] >> s[2] >> g[0] >> g[1] >> g[2]; scene.legs.push_back({s, g}); }
    else { std::cerr << "unknown line: " << line << "\n"; return false; }
    if (ls.fail()) { std::cerr << "bad line: " << line << "\n"; return false; }
  }
  return true;
}

// Disagreements whose obstacle distance is within this of the clearance are reported as
// boundary cases (parry's GJK in skyrelay answers "touching" up to a tolerance of ~1e-7 m),
// not failures.
static const double BOUNDARY_TOLERANCE_M = 1e-6;

static int run_check(const Scene &scene, const char *file) {
  std::ifstream in(file);
  if (!in) { std::cerr << "cannot read " << file << "\n"; return 2; }
  std::string line;
  long points = 0, segments = 0, mismatches = 0, boundary = 0, free_answers = 0;
  double point_s = 0.0, segment_s = 0.0;
  std::cout.precision(17);
  while (std::getline(in, line)) {
    std::istringstream ls(line);
    std::string kind;
    if (!(ls >> kind) || kind[0] == '#') continue;
    V3 a{}, b{};
    int expected = -1;
    bool got;
    if (kind == "point") {
      ls >> a[0] >> a[1] >> a[2] >> expected;
      b = a;
      auto t0 = std::chrono::steady_clock::now();
      got = scene.point_free(a);
      point_s += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      ++points;
    } else if (kind == "segment") {
      ls >> a[0] >> a[1] >> a[2] >> b[0] >> b[1] >> b[2] >> expected;
      auto t0 = std::chrono::steady_clock::now();
      got = scene.segment_free(a, b);
      segment_s += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      ++segments;
    } else { std::cerr << "unknown query: " << line << "\n"; return 2; }
    if (ls.fail() || (expected != 0 && expected != 1)) { std::cerr << "bad query: " << line << "\n"; return 2; }
    free_answers += got;
    if (got != (expected == 1)) {
      // Margin of the obstacle part (bounds and ground are exact comparisons on the ends).
      double margin = scene.segment_obstacle_distance(a, b) - scene.clearance;
      bool near = scene.centre_allowed(a) && scene.centre_allowed(b) && std::abs(margin) <= BOUNDARY_TOLERANCE_M;
      if (near) ++boundary; else ++mismatches;
      std::cout << (near ? "BOUNDARY " : "MISMATCH ") << line << " | ompl side says " << (got ? "free" : "blocked")
                << ", obstacle distance - clearance = " << margin << " m\n";
    }
  }
  std::cout.precision(6);
  std::cout << file << ": " << points << " points (" << (points ? point_s * 1e6 / points : 0.0) << " us each), "
            << segments << " segments (" << (segments ? segment_s * 1e6 / segments : 0.0) << " us each), "
            << free_answers << " free; " << mismatches << " mismatches, " << boundary
            << " boundary disagreements within " << BOUNDARY_TOLERANCE_M << " m\n";
  return mismatches == 0 ? 0 : 1;
}

int main(int argc, char **argv) {
  const char *usage =
      "usage: plan_legs SCENE.txt rrt|rrt-connect|rrt-star SEEDS [--time S] [--simplify] [--goal-bias B] [--informed]\n"
      "       plan_legs SCENE.txt check QUERIES.txt\n";
  if (argc < 4) { std::cerr << usage; return 2; }
  Scene scene;
  if (!read_scene(argv[1], scene)) return 2;
  const std::string planner = argv[2];
  if (planner == "check") return run_check(scene, argv[3]);
  const int seeds = std::stoi(argv[3]);
  double star_budget = 0.05, goal_bias = -1.0;
  bool simplify = false, informed = false;
  for (int i = 4; i < argc; ++i) {
    std::string a = argv[i];
    if (a == "--time" && i + 1 < argc) star_budget = std::stod(argv[++i]);
    else if (a == "--goal-bias" && i + 1 < argc) goal_bias = std::stod(argv[++i]);
    else if (a == "--simplify") simplify = true;
    else if (a == "--informed") informed = true;
    else { std::cerr << usage; return 2; }
  }
  if (planner != "rrt" && planner != "rrt-connect" && planner != "rrt-star") { std::cerr << usage; return 2; }
  ompl::msg::setLogLevel(ompl::msg::LOG_NONE);

  // Seed -1 is a warm-up pass (caches, lazy initialisation), not printed, as in plan_bench.
  for (int seed = -1; seed < seeds; ++seed) {
    // Re-seeds OMPL's seed generator: RNGs created after this call (one per planner and
    // sampler) draw a sequence fixed by `seed` (OMPL logs an error that we silence).
    ompl::RNG::setSeed(static_cast<std::uint_fast32_t>(seed + 2));
    double total_ms = 0.0, total_len = 0.0;
    int solved = 0;
    for (const auto &[start, goal] : scene.legs) {
      auto space = std::make_shared<ob::RealVectorStateSpace>(3);
      ob::RealVectorBounds b(3);
      for (int i = 0; i < 3; ++i) { b.setLow(i, scene.lo[i]); b.setHigh(i, scene.hi[i]); }
      space->setBounds(b);
      og::SimpleSetup ss(space);
      auto si = ss.getSpaceInformation();
      ss.setStateValidityChecker([&](const ob::State *s) { return scene.point_free(to_v3(s)); });
      si->setMotionValidator(std::make_shared<ExactMotionValidator>(si, scene));
      V3 approach = goal;
      approach[2] -= scene.approach;  // NED: up is -z
      ob::ScopedState<> s(space), g(space);
      for (int i = 0; i < 3; ++i) { s[i] = start[i]; g[i] = approach[i]; }
      ss.setStartState(s);
      auto goal_region = std::make_shared<ApproachGoal>(si, scene, approach);
      goal_region->setState(g);
      goal_region->setThreshold(scene.range_goal);
      ss.setGoal(goal_region);
      ob::PlannerPtr p;
      if (planner == "rrt") {
        auto r = std::make_shared<og::RRT>(si);
        r->setRange(scene.delta);
        if (goal_bias >= 0.0) r->setGoalBias(goal_bias);
        p = r;
      } else if (planner == "rrt-connect") {
        auto r = std::make_shared<og::RRTConnect>(si);
        r->setRange(scene.delta);
        p = r;
      } else {
        auto r = std::make_shared<og::RRTstar>(si);
        r->setRange(scene.delta);
        if (goal_bias >= 0.0) r->setGoalBias(goal_bias);
        if (informed) r->setInformedSampling(true);
        p = r;
      }
      ss.setPlanner(p);
      ss.setup();
      auto t0 = std::chrono::steady_clock::now();
      ob::PlannerStatus st = planner == "rrt-star" ? ss.solve(star_budget) : ss.solve(10.0);
      const bool exact = st == ob::PlannerStatus::EXACT_SOLUTION;
      if (exact) {
        // The path ends in the goal region; the motion to the approach point is free (goal test).
        auto &path = ss.getSolutionPath();
        if (dist(to_v3(path.getState(path.getStateCount() - 1)), approach) > 0.0) path.append(g.get());
        if (simplify) ss.simplifySolution();
      }
      auto t1 = std::chrono::steady_clock::now();
      total_ms += std::chrono::duration<double, std::milli>(t1 - t0).count();
      if (exact) {
        const auto &path = ss.getSolutionPath();
        std::vector<V3> pts;
        for (std::size_t i = 0; i < path.getStateCount(); ++i) pts.push_back(to_v3(path.getState(i)));
        pts.push_back(goal);
        for (std::size_t i = 1; i < pts.size(); ++i) total_len += dist(pts[i - 1], pts[i]);
        ++solved;
      }
    }
    if (seed < 0) continue;
    std::cout << "seed " << seed << " total_ms " << total_ms << " length_m " << total_len << " solved " << solved
              << "/" << scene.legs.size() << "\n";
  }
  return 0;
}
