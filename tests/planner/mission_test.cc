// Missions with the lattice planner and the robot file's defaults: bad endpoints and
// the shortening. The scenario missions of both planners are in scenario_test.cc.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "capsule/maps/collision.h"
#include "capsule/maps/map_file.h"
#include "capsule/ocp/params.h"
#include "capsule/planner/mission.h"
#include "capsule/robot/robot_file.h"

namespace capsule::planner {
namespace {

using formats::Mode;
using formats::Plan;
using formats::PlanStatus;

maps::LoadedMap Shipped(const std::string& name) {
  return maps::LoadMap(std::string(CAPSULE_SOURCE_DIR) + "/maps/scenarios/" + name + ".bt");
}

MissionRequest Request(std::vector<double> start, std::vector<double> goal, double resolution_m) {
  MissionRequest r;
  r.start = std::move(start);
  r.goal = std::move(goal);
  r.lattice.air_stride = planner::DefaultAirStride(resolution_m);
  return r;
}

// One mission planned without and then with the shortening (no pure-flight comparison).
struct RawAndShortened {
  MissionResult raw, shortened;
};
RawAndShortened PlanRawAndShortened(const MissionPlanner& mp, std::vector<double> start, std::vector<double> goal,
                                    double resolution_m) {
  MissionRequest raw = Request(std::move(start), std::move(goal), resolution_m);
  raw.shorten = false;
  raw.compare_pure_flight = false;
  MissionRequest shortened = raw;
  shortened.shorten = true;
  return {mp.Run(raw), mp.Run(shortened)};
}

TEST(Mission, BadEndpointsSayWhy) {
  const maps::LoadedMap map = Shipped("incline_cliff");
  const MissionPlanner mp(map.grid, robot::LoadRobot(""), "incline_cliff");
  auto message = [&](std::vector<double> s) {
    try {
      mp.Run(Request(std::move(s), {15, 2}, map.info.resolution_m));
    } catch (const MissionInputError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message({40, 2}).find("outside the map"), std::string::npos);
  EXPECT_NE(message({5, 2, -0.2}).find("inside an obstacle"), std::string::npos);
  EXPECT_NE(message({1, 2, 3, 4}).find("give X,Y or X,Y,Z"), std::string::npos);
  // Three coordinates near the ground snap onto it; high up they are a point in the air.
  LatticeOptions lo;
  lo.air_stride = 4;
  const Lattice lattice(mp.ground(), mp.field(), mp.model(), {}, lo);
  EXPECT_EQ(mp.Resolve({1, 2, 0.3}, lattice, "start").mode, Mode::kWheel);
  const Endpoint air = mp.Resolve({1, 2, 1.5}, lattice, "start");
  EXPECT_EQ(air.mode, Mode::kAir);
  EXPECT_LT((air.p_W - Eigen::Vector3d(1, 2, 1.5)).norm(), 0.4);
  MissionRequest bad = Request({1, 2}, {15, 2}, 0.05);
  bad.planner = "teleport";
  EXPECT_THROW(mp.Run(bad), MissionInputError);
}

}  // namespace
}  // namespace capsule::planner

namespace capsule::planner {
namespace {

TEST(Mission, ShorteningNeverCostsMoreAndStaysClear) {
  const maps::LoadedMap map = Shipped("wall");
  const MissionPlanner mp(map.grid, robot::LoadRobot("", {"planning.air_power_factor=0.04"}), "wall");
  const RawAndShortened r = PlanRawAndShortened(mp, {13, 1}, {15.5, 1}, map.info.resolution_m);
  const MissionResult &a = r.raw, &b = r.shortened;
  ASSERT_EQ(a.plan.status, PlanStatus::kSolved);
  ASSERT_EQ(b.plan.status, PlanStatus::kSolved);
  EXPECT_LE(b.plan.objective, a.plan.objective + 1e-9);
  EXPECT_LT(PricingError(mp.model(), b.plan), 1e-12);
  const maps::CollisionChecker checker(mp.field(), maps::RobotShape{0.0, 0.29});
  for (const auto& s : b.plan.segments) {
    if (s.mode != Mode::kAir) continue;
    for (std::size_t k = 1; k < s.waypoints.size(); ++k) {
      EXPECT_EQ(checker
                    .CheckSegment(s.waypoints[k - 1], Eigen::Quaterniond::Identity(), s.waypoints[k],
                                  Eigen::Quaterniond::Identity())
                    .status,
                maps::CollisionStatus::kFree);
    }
  }
  std::printf("wall flight: %.2f J raw, %.2f J shortened\n", a.plan.objective, b.plan.objective);
}

// A lattice plan that flies is compared with the best pure roll (CompareRollingOnLattice);
// the result records that roll, which is what the same search on wheels alone gives (the
// mission's pure-rolling comparison reuses it): on the wall with cheap flight the roll
// through the gap, on incline_cliff none (the cliff is not rolled down).
TEST(Mission, RecordsThePureRollItComparedWith) {
  struct Case {
    std::string map;
    std::vector<double> start, goal;
    bool roll_exists;
  };
  for (const Case& c : {Case{"wall", {5, 2}, {25, 2}, true}, Case{"incline_cliff", {1, 2}, {15, 2}, false}}) {
    const maps::LoadedMap map = Shipped(c.map);
    const MissionPlanner mp(map.grid, robot::LoadRobot("", {"planning.air_power_factor=0.04"}), c.map);
    MissionRequest request = Request(c.start, c.goal, map.info.resolution_m);
    request.compare_pure_flight = false;
    const MissionResult planned = mp.Run(request);
    ASSERT_EQ(planned.plan.status, PlanStatus::kSolved) << c.map;
    MissionRequest rolling = request;
    rolling.lattice.fly = false;
    const MissionResult rolled = mp.Run(rolling);
    EXPECT_TRUE(planned.pure_roll_searched) << c.map;
    ASSERT_EQ(planned.pure_roll_total.has_value(), c.roll_exists) << c.map;
    ASSERT_EQ(rolled.plan.status == PlanStatus::kSolved, c.roll_exists) << c.map;
    if (!c.roll_exists) continue;
    EXPECT_EQ(planned.pure_roll_total->energy_j, rolled.plan.total.energy_j) << c.map;
    EXPECT_EQ(planned.pure_roll_total->duration_s, rolled.plan.total.duration_s) << c.map;
    EXPECT_EQ(planned.pure_roll_total->length_m, rolled.plan.total.length_m) << c.map;
    std::printf("%s: pure roll %.1f J recorded, %.1f J searched again\n", c.map.c_str(),
                planned.pure_roll_total->energy_j, rolled.plan.total.energy_j);
  }
}

// Canyon's hop over its obstacle: the shortening pulls the air segment's corners off the
// lattice's wide clearance (air nodes >= 0.51 m from obstacles) onto the clearance a
// flight keeps (PullDownAir), so the plan prices the climb the optimizer flies. The
// shortened flight costs less, and every point of it (sampled every 1 cm) keeps the
// optimizer's own distance constraint, the map's smooth distance >= ocp's clearance_m.
TEST(Mission, AirCornersKeepTheOptimizersClearance) {
  const maps::LoadedMap map = Shipped("canyon");
  const robot::Robot robot = robot::LoadRobot("");
  const MissionPlanner mp(map.grid, robot, "canyon");
  const RawAndShortened r = PlanRawAndShortened(mp, {1, 8}, {39, 8}, map.info.resolution_m);
  const MissionResult &a = r.raw, &b = r.shortened;
  ASSERT_EQ(a.plan.status, PlanStatus::kSolved);
  ASSERT_EQ(b.plan.status, PlanStatus::kSolved);
  auto air = [](const Plan& p) {
    for (const auto& s : p.segments) {
      if (s.mode == Mode::kAir) return s;
    }
    return formats::PlanSegment{};
  };
  const formats::PlanSegment air_a = air(a.plan), air_b = air(b.plan);
  ASSERT_GE(air_b.waypoints.size(), 2u);
  EXPECT_LT(air_b.energy_j, air_a.energy_j);
  EXPECT_LT(PricingError(mp.model(), b.plan), 1e-12);
  const double clearance_m = ocp::OcpParamsFromRobot(robot).clearance_m;
  double closest_m = 1e9;
  for (std::size_t k = 1; k < air_b.waypoints.size(); ++k) {
    const Eigen::Vector3d &p = air_b.waypoints[k - 1], &q = air_b.waypoints[k];
    const int n = std::max(1, static_cast<int>(std::ceil((q - p).norm() / 0.01)));
    for (int i = 0; i <= n; ++i) {
      Eigen::Vector3d gradient;
      closest_m = std::min(closest_m, mp.field().SmoothDistance(p + (q - p) * (double(i) / n), &gradient));
    }
  }
  EXPECT_GE(closest_m, clearance_m);
  double top_a = 0, top_b = 0;
  for (const auto& w : air_a.waypoints) top_a = std::max(top_a, w.z());
  for (const auto& w : air_b.waypoints) top_b = std::max(top_b, w.z());
  std::printf("canyon air: %.1f J raw (top z %.3f m), %.1f J shortened (top z %.3f m, %zu waypoints); closest smooth "
              "distance %.3f m, the optimizer's clearance %.3f m\n",
              air_a.energy_j, top_a, air_b.energy_j, top_b, air_b.waypoints.size(), closest_m, clearance_m);
}

}  // namespace
}  // namespace capsule::planner
