// OMPL reference for skyrelay's planner benchmark.
//
// Plans the same legs, in the same world, with the same collision model as skyrelay:
// a state is valid when a sphere of radius `clearance` around it touches no obstacle and its
// centre is inside the bounds; a motion is valid when the swept sphere (a capsule) touches no
// obstacle, checked exactly (the distance from a segment to a convex obstacle is a convex
// function of the segment parameter, minimised by golden-section search), not by sampling.
// Each leg's goal is the approach point `approach_height` above the goal, reached within
// `range_goal`, then the vertical descent to the goal is appended, as skyrelay's RRT does.
//
// Input (text, one item a line, NED metres; written by `cargo run --release --example plan_bench -- --export-ompl FILE`):
//   bounds xmin ymin zmin xmax ymax zmax
//   clearance R
//   delta D
//   range_goal G
//   approach_height H
//   box cx cy cz hx hy hz yaw        (yaw about z [rad])
//   cyl cx cy cz radius half_height   (vertical axis)
//   leg sx sy sz gx gy gz
// Usage: plan_legs SCENE.txt PLANNER(rrt|rrt-connect|rrt-star) SEEDS [STAR_BUDGET_S]
// Output: one line per seed: "seed S total_ms T length_m L solved N/6".
#include <ompl/base/spaces/RealVectorStateSpace.h>
#include <ompl/base/MotionValidator.h>
#include <ompl/geometric/SimpleSetup.h>
#include <ompl/geometric/planners/rrt/RRT.h>
#include <ompl/geometric/planners/rrt/RRTConnect.h>
#include <ompl/geometric/planners/rrt/RRTstar.h>
#include <ompl/util/RandomNumbers.h>
#include <ompl/util/Console.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <fstream>
#include <iostream>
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
  double distance(const V3 &p) const {
    double dx = p[0] - c[0], dy = p[1] - c[1], dz = p[2] - c[2];
    if (is_box) {
      double cs = std::cos(yaw), sn = std::sin(yaw);
      double lx = cs * dx + sn * dy, ly = -sn * dx + cs * dy;
      double qx = std::max(std::abs(lx) - h[0], 0.0), qy = std::max(std::abs(ly) - h[1], 0.0),
             qz = std::max(std::abs(dz) - h[2], 0.0);
      return std::sqrt(qx * qx + qy * qy + qz * qz);
    }
    double radial = std::max(std::sqrt(dx * dx + dy * dy) - h[0], 0.0);
    double axial = std::max(std::abs(dz) - h[2], 0.0);
    return std::sqrt(radial * radial + axial * axial);
  }
};

struct Scene {
  V3 lo{}, hi{};
  double clearance = 0.4, delta = 5.0, range_goal = 3.0, approach = 5.0;
  std::vector<Obstacle> obstacles;
  std::vector<std::pair<V3, V3>> legs;

  bool point_free(const V3 &p) const {
    for (int i = 0; i < 3; ++i)
      if (p[i] < lo[i] || p[i] > hi[i]) return false;
    for (const auto &o : obstacles)
      if (o.distance(p) <= clearance) return false;
    return true;
  }
  bool segment_free(const V3 &a, const V3 &b) const {
    auto at = [&](double t) { return V3{a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1]), a[2] + t * (b[2] - a[2])}; };
    for (const auto &o : obstacles) {
      // Golden-section search of the convex distance along the segment.
      double lo_t = 0.0, hi_t = 1.0;
      const double g = 0.6180339887498949;
      double x1 = hi_t - g * (hi_t - lo_t), x2 = lo_t + g * (hi_t - lo_t);
      double f1 = o.distance(at(x1)), f2 = o.distance(at(x2));
      for (int it = 0; it < 60 && hi_t - lo_t > 1e-9; ++it) {
        if (f1 < f2) { hi_t = x2; x2 = x1; f2 = f1; x1 = hi_t - g * (hi_t - lo_t); f1 = o.distance(at(x1)); }
        else { lo_t = x1; x1 = x2; f1 = f2; x2 = lo_t + g * (hi_t - lo_t); f2 = o.distance(at(x2)); }
      }
      double best = std::min({f1, f2, o.distance(a), o.distance(b)});
      if (best <= clearance) return false;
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
  ExactMotionValidator(const ob::SpaceInformationPtr &si, const Scene &scene) : ob::MotionValidator(si), scene_(scene) {}
  bool checkMotion(const ob::State *s1, const ob::State *s2) const override {
    bool ok = si_->isValid(s2) && scene_.segment_free(to_v3(s1), to_v3(s2));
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
  const Scene &scene_;
};

static double dist(const V3 &a, const V3 &b) {
  return std::sqrt((a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) + (a[2] - b[2]) * (a[2] - b[2]));
}

int main(int argc, char **argv) {
  if (argc < 4) { std::cerr << "usage: plan_legs SCENE.txt rrt|rrt-connect|rrt-star SEEDS [STAR_BUDGET_S]\n"; return 2; }
  Scene scene;
  std::ifstream in(argv[1]);
  if (!in) { std::cerr << "cannot read " << argv[1] << "\n"; return 2; }
  std::string line;
  while (std::getline(in, line)) {
    std::istringstream ls(line);
    std::string kind;
    if (!(ls >> kind) || kind[0] == '#') continue;
    if (kind == "bounds") ls >> scene.lo[0] >> scene.lo[1] >> scene.lo[2] >> scene.hi[0] >> scene.hi[1] >> scene.hi[2];
    else if (kind == "clearance") ls >> scene.clearance;
    else if (kind == "delta") ls >> scene.delta;
    else if (kind == "range_goal") ls >> scene.range_goal;
    else if (kind == "approach_height") ls >> scene.approach;
    else if (kind == "box") { Obstacle o{true, {}, {}, 0}; ls >> o.c[0] >> o.c[1] >> o.c[2] >> o.h[0] >> o.h[1] >> o.h[2] >> o.yaw; scene.obstacles.push_back(o); }
    else if (kind == "cyl") { Obstacle o{false, {}, {}, 0}; ls >> o.c[0] >> o.c[1] >> o.c[2] >> o.h[0] >> o.h[2]; scene.obstacles.push_back(o); }
    else if (kind == "leg") { V3 s, g; ls >> s[0] >> s[1] >> s[2] >> g[0] >> g[1] >> g[2]; scene.legs.push_back({s, g}); }
    else { std::cerr << "unknown line: " << line << "\n"; return 2; }
  }
  const std::string planner = argv[2];
  const int seeds = std::stoi(argv[3]);
  const double star_budget = argc > 4 ? std::stod(argv[4]) : 0.05;
  ompl::msg::setLogLevel(ompl::msg::LOG_NONE);

  for (int seed = 0; seed < seeds; ++seed) {
    ompl::RNG::setSeed(static_cast<std::uint_fast32_t>(seed + 1));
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
      ss.setStartAndGoalStates(s, g, scene.range_goal);
      ob::PlannerPtr p;
      if (planner == "rrt") { auto r = std::make_shared<og::RRT>(si); r->setRange(scene.delta); p = r; }
      else if (planner == "rrt-connect") { auto r = std::make_shared<og::RRTConnect>(si); r->setRange(scene.delta); p = r; }
      else if (planner == "rrt-star") { auto r = std::make_shared<og::RRTstar>(si); r->setRange(scene.delta); p = r; }
      else { std::cerr << "unknown planner " << planner << "\n"; return 2; }
      ss.setPlanner(p);
      ss.setup();
      auto t0 = std::chrono::steady_clock::now();
      ob::PlannerStatus st = planner == "rrt-star" ? ss.solve(star_budget) : ss.solve(10.0);
      auto t1 = std::chrono::steady_clock::now();
      total_ms += std::chrono::duration<double, std::milli>(t1 - t0).count();
      if (st == ob::PlannerStatus::EXACT_SOLUTION || st == ob::PlannerStatus::APPROXIMATE_SOLUTION) {
        const auto &path = ss.getSolutionPath();
        std::vector<V3> pts;
        for (std::size_t i = 0; i < path.getStateCount(); ++i) pts.push_back(to_v3(path.getState(i)));
        pts.push_back(approach);
        pts.push_back(goal);
        for (std::size_t i = 1; i < pts.size(); ++i) total_len += dist(pts[i - 1], pts[i]);
        if (st == ob::PlannerStatus::EXACT_SOLUTION) ++solved;
      }
    }
    std::cout << "seed " << seed << " total_ms " << total_ms << " length_m " << total_len << " solved " << solved << "/" << scene.legs.size() << "\n";
  }
  return 0;
}
