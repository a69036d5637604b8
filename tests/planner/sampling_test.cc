// The OMPL planner (sampling_planner.h) on the shipped scenarios, with the robot file's
// defaults unless stated. Runs are bounded by an iteration budget, not by time, so
// they are reproducible and independent of the machine's load (one process, seed 1).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "capsule/maps/map_file.h"
#include "capsule/planner/mission.h"
#include "capsule/planner/sampling_planner.h"
#include "capsule/robot/robot_file.h"

namespace capsule::planner {
namespace {

// About 1 s of BIT* on an idle core.
constexpr std::uint64_t kIterations = 40000;

maps::LoadedMap Shipped(const std::string& name) {
  return maps::LoadMap(std::string(CAPSULE_SOURCE_DIR) + "/maps/scenarios/" + name + ".bt");
}

MissionRequest Request(std::vector<double> start, std::vector<double> goal, double resolution_m,
                       const std::string& planner = kDefaultSamplingPlanner) {
  MissionRequest r;
  r.start = std::move(start);
  r.goal = std::move(goal);
  r.lattice.air_stride = std::max(1, static_cast<int>(std::lround(0.2 / resolution_m)));
  r.planner = planner;
  r.time_limit_s = 1e9;
  r.sampling.iterations = kIterations;
  r.compare_pure_flight = false;
  return r;
}

std::string Modes(const Plan& p) {
  std::string s;
  for (const auto& seg : p.segments) s += std::string(s.empty() ? "" : " ") + ToString(seg.mode);
  return s;
}

double MaxOf(const Plan& p, int axis) {
  double m = -1e9;
  for (const auto& s : p.segments) {
    for (const auto& w : s.waypoints) m = std::max(m, w[axis]);
  }
  return m;
}

TEST(Sampling, InclineCliffRollsUpTakesOffAtTheCliffLandsBeyond) {
  const maps::LoadedMap map = Shipped("incline_cliff");
  const MissionPlanner mp(map.grid, robot::LoadRobot(""), "incline_cliff");
  const MissionResult r = mp.Run(Request({1, 2}, {15, 2}, map.info.resolution_m));
  ASSERT_EQ(r.plan.status, PlanStatus::kSolved) << r.tried;
  ASSERT_TRUE(r.sampling.has_value());
  EXPECT_EQ(Modes(r.plan), "wheel takeoff air landing wheel") << r.Summary();
  ASSERT_EQ(r.plan.segments.size(), 5u);
  const auto& up = r.plan.segments[0].waypoints;
  EXPECT_NEAR(up.back().z(), 1.14, 0.03);  // rolled up the incline onto the 1 m platform
  EXPECT_GT(up.back().x(), 10.0);          // took off near the cliff edge at x 11
  EXPECT_LT(up.back().x(), 11.0);
  const auto& down = r.plan.segments[3].waypoints;
  EXPECT_GT(down.back().x(), 11.2);        // landed beyond the cliff foot
  EXPECT_NEAR(down.back().z(), 0.14, 0.03);
  EXPECT_NEAR(r.plan.segments[4].waypoints.back().x(), 15.0, 0.05);
  // The per-segment figures are the cost model of the plan's waypoints, and the
  // shortened plan costs no more than the path OMPL returned.
  EXPECT_LT(PricingError(mp.model(), r.plan), 1e-12);
  EXPECT_LE(r.plan.objective, r.sampling->cost + 1e-6);
  EXPECT_FALSE(r.sampling->history.empty());
  std::printf("incline_cliff %s: %.1f J (search %.1f J, %llu iterations, %.2f s)\n", r.plan.planner.c_str(),
              r.plan.objective, r.sampling->cost, static_cast<unsigned long long>(r.sampling->iterations),
              r.sampling->time_s);
}

TEST(Sampling, QuietZoneByTheCliffKeepsTheFlightAwayOrFails) {
  const maps::LoadedMap map = Shipped("incline_cliff");
  const MissionPlanner mp(map.grid, robot::LoadRobot(""), "incline_cliff");
  const Eigen::Vector3d observer(11.0, 2.0, 1.0);
  MissionRequest near = Request({1, 2}, {15, 2}, map.info.resolution_m);
  near.quiet = {{observer, 80.0}};  // rotors must stay 10^(5.4/20) = 1.86 m away
  const MissionResult r = mp.Run(near);
  if (r.plan.status == PlanStatus::kSolved) {
    for (const auto& s : r.plan.segments) {
      const Mode m = s.mode == Mode::kWheel ? Mode::kWheel : Mode::kAir;
      const double limit = mp.model().MinDistance(m, near.quiet[0]);
      for (std::size_t k = 0; k + 1 < s.waypoints.size(); ++k) {
        EXPECT_GE(PointSegmentDistance(observer, s.waypoints[k], s.waypoints[k + 1]), limit - 1e-9)
            << ToString(s.mode) << " piece " << k;
      }
    }
  } else {
    EXPECT_NE(r.tried.find("quiet zone"), std::string::npos) << r.tried;
  }
  MissionRequest strict = near;
  strict.quiet = {{observer, 60.0}};  // 18.6 m: no flight anywhere on the 16 m map
  strict.sampling.iterations = 5000;
  const MissionResult s = mp.Run(strict);
  EXPECT_EQ(s.plan.status, PlanStatus::kNoPath);
  EXPECT_NE(s.tried.find("quiet zone"), std::string::npos) << s.tried;
  EXPECT_NE(s.tried.find("no exact solution"), std::string::npos) << s.tried;
}

TEST(Sampling, WallRollsThroughTheGapUnlessFlightIsCheap) {
  const maps::LoadedMap map = Shipped("wall");
  {
    const MissionPlanner mp(map.grid, robot::LoadRobot(""), "wall");
    const MissionResult r = mp.Run(Request({5, 2}, {25, 2}, map.info.resolution_m));
    ASSERT_EQ(r.plan.status, PlanStatus::kSolved) << r.tried;
    EXPECT_EQ(Modes(r.plan), "wheel") << r.Summary();
    EXPECT_GT(MaxOf(r.plan, 1), 17.0);  // through the gap at y 17 .. 18.5
    EXPECT_LT(MaxOf(r.plan, 1), 18.5);
  }
  {
    const MissionPlanner mp(map.grid, robot::LoadRobot("", {"planning.air_power_w=20"}), "wall");
    const MissionResult r = mp.Run(Request({13, 1}, {15.5, 1}, map.info.resolution_m));
    ASSERT_EQ(r.plan.status, PlanStatus::kSolved) << r.tried;
    EXPECT_NE(Modes(r.plan).find("takeoff air landing"), std::string::npos) << r.Summary();
    EXPECT_GT(MaxOf(r.plan, 2), 2.5 + 0.29);  // over the 2.5 m wall with the robot's clearance
    EXPECT_LT(MaxOf(r.plan, 1), 17.0);        // not round through the gap
  }
}

bool InBox(const Eigen::Vector3d& p, double x0, double x1, double y0, double y1) {
  return p.x() >= x0 && p.x() <= x1 && p.y() >= y0 && p.y() <= y1;
}

TEST(Sampling, RoughRollsOverTheTwoCentimetreFieldNeverOverTheEight) {
  const maps::LoadedMap map = Shipped("rough");
  const MissionPlanner mp(map.grid, robot::LoadRobot(""), "rough");
  // Across field A (x 1..3, y 0.3..1.3, tiles 0/2/3 cm).
  const MissionResult a = mp.Run(Request({1.2, 0.8}, {2.8, 0.8}, map.info.resolution_m));
  ASSERT_EQ(a.plan.status, PlanStatus::kSolved) << a.tried;
  EXPECT_EQ(Modes(a.plan), "wheel");
  EXPECT_LT(a.plan.total.length_m, 1.6 * 1.1);
  // Past field B (x 1..3, y 1.7..2.7, 0/8 cm): around it, no point over it.
  const MissionResult b = mp.Run(Request({0.5, 2.2}, {3.5, 2.2}, map.info.resolution_m));
  ASSERT_EQ(b.plan.status, PlanStatus::kSolved) << b.tried;
  EXPECT_EQ(Modes(b.plan), "wheel");
  const auto& w = b.plan.segments[0].waypoints;
  for (std::size_t k = 0; k + 1 < w.size(); ++k) {
    for (double t = 0; t <= 1.0; t += 0.01) {
      const Eigen::Vector3d p = w[k] + t * (w[k + 1] - w[k]);
      EXPECT_FALSE(InBox(p, 1.0, 3.0, 1.7, 2.7)) << "over field B at " << p.transpose();
    }
  }
}

// The OMPL plan's objective against the lattice optimum J* (the lattice search cost)
// on every shipped scenario. Measured at kIterations, seed 1 (docs/planner.md).
TEST(Sampling, CostWithinAStatedFactorOfTheLatticeOptimum) {
  struct Case {
    const char* map;
    std::vector<double> start, goal;
  };
  const std::vector<Case> cases = {{"incline_cliff", {1, 2}, {15, 2}}, {"wall", {5, 2}, {25, 2}},
                                   {"rough", {0.5, 2.2}, {3.5, 2.2}},  {"building", {2, 8}, {10, 8}},
                                   {"canyon", {1, 8}, {39, 8}},        {"hills_50", {5, 5}, {45, 45}}};
  constexpr double kFactor = 1.25;
  for (const Case& c : cases) {
    const maps::LoadedMap map = Shipped(c.map);
    const MissionPlanner mp(map.grid, robot::LoadRobot(""), c.map);
    MissionRequest lat = Request(c.start, c.goal, map.info.resolution_m, "lattice");
    lat.time_limit_s.reset();
    const MissionResult l = mp.Run(lat);
    const MissionResult o = mp.Run(Request(c.start, c.goal, map.info.resolution_m));
    ASSERT_EQ(l.plan.status, PlanStatus::kSolved) << c.map;
    ASSERT_EQ(o.plan.status, PlanStatus::kSolved) << c.map << ": " << o.tried;
    EXPECT_LT(PricingError(mp.model(), o.plan), 1e-12) << c.map;
    const double ratio = o.plan.objective / l.search.cost;
    EXPECT_LE(ratio, kFactor) << c.map << ": " << o.Summary();
    std::printf("%-14s lattice J* %8.1f  OMPL %8.1f (plan %8.1f)  ratio %.3f\n", c.map, l.search.cost,
                o.sampling->cost, o.plan.objective, ratio);
  }
}

TEST(Sampling, UnknownPlannerAndEveryNameWork) {
  const maps::LoadedMap map = Shipped("rough");
  const MissionPlanner mp(map.grid, robot::LoadRobot(""), "rough");
  MissionRequest bad = Request({1.2, 0.8}, {2.8, 0.8}, map.info.resolution_m, "rrt_magic");
  try {
    mp.Run(bad);
    ADD_FAILURE() << "no error";
  } catch (const MissionInputError& e) {
    EXPECT_NE(std::string(e.what()).find("bitstar"), std::string::npos) << e.what();
  }
  for (const std::string& name : SamplingPlannerNames()) {
    MissionRequest r = Request({1.2, 0.8}, {2.8, 0.8}, map.info.resolution_m, name);
    r.sampling.iterations = 300;
    const MissionResult o = mp.Run(r);
    EXPECT_EQ(o.plan.status, PlanStatus::kSolved) << name << ": " << o.tried;
    if (o.plan.status == PlanStatus::kSolved) EXPECT_LT(PricingError(mp.model(), o.plan), 1e-12) << name;
  }
}

TEST(Sampling, SameSeedAndIterationBudgetGiveTheSamePlan) {
  const maps::LoadedMap map = Shipped("incline_cliff");
  const MissionPlanner mp(map.grid, robot::LoadRobot(""), "incline_cliff");
  MissionRequest req = Request({1, 2}, {15, 2}, map.info.resolution_m);
  req.sampling.iterations = 8000;
  req.sampling.seed = 7;
  const MissionResult a = mp.Run(req), b = mp.Run(req);
  ASSERT_EQ(a.plan.status, PlanStatus::kSolved) << a.tried;
  ASSERT_EQ(b.plan.status, PlanStatus::kSolved) << b.tried;
  EXPECT_EQ(a.sampling->iterations, b.sampling->iterations);
  EXPECT_EQ(a.sampling->cost, b.sampling->cost);
  ASSERT_EQ(a.sampling->states.size(), b.sampling->states.size());
  for (std::size_t k = 0; k < a.sampling->states.size(); ++k) {
    EXPECT_EQ(a.sampling->states[k].p_W, b.sampling->states[k].p_W) << k;
  }
  req.sampling.seed = 8;
  const MissionResult c = mp.Run(req);
  ASSERT_EQ(c.plan.status, PlanStatus::kSolved) << c.tried;
  EXPECT_NE(a.sampling->cost, c.sampling->cost);  // another sample sequence
}

}  // namespace
}  // namespace capsule::planner
