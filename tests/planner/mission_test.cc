// Missions on the shipped scenario maps (maps/scenarios/, geometry in docs/maps.md)
// with the lattice planner and the robot file's defaults unless stated.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <string>
#include <vector>

#include "capsule/maps/collision.h"
#include "capsule/maps/map_file.h"
#include "capsule/planner/mission.h"
#include "capsule/planner/plan_picture.h"
#include "capsule/robot/robot_file.h"

namespace capsule::planner {
namespace {

maps::LoadedMap Shipped(const std::string& name) {
  return maps::LoadMap(std::string(CAPSULE_SOURCE_DIR) + "/maps/scenarios/" + name + ".bt");
}

MissionRequest Request(std::vector<double> start, std::vector<double> goal, double resolution_m) {
  MissionRequest r;
  r.start = std::move(start);
  r.goal = std::move(goal);
  r.lattice.air_stride = std::max(1, static_cast<int>(std::lround(0.2 / resolution_m)));
  return r;
}

std::string Modes(const Plan& p) {
  std::string s;
  for (const auto& seg : p.segments) s += std::string(s.empty() ? "" : " ") + ToString(seg.mode);
  return s;
}

TEST(Mission, InclineCliffRollsUpTakesOffAtTheCliffLandsBeyond) {
  const maps::LoadedMap map = Shipped("incline_cliff");
  const robot::Robot robot = robot::LoadRobot("");
  const MissionPlanner mp(map.grid, robot, "incline_cliff");
  const MissionResult r = mp.Run(Request({1, 2}, {15, 2}, map.info.resolution_m));
  ASSERT_EQ(r.plan.status, PlanStatus::kSolved) << r.tried;
  EXPECT_EQ(Modes(r.plan), "wheel takeoff air landing wheel") << r.Summary();
  ASSERT_EQ(r.plan.segments.size(), 5u);
  const auto& up = r.plan.segments[0].waypoints;
  EXPECT_NEAR(up.front().z(), 0.14, 0.01);                   // starts on the low flat
  EXPECT_NEAR(up.back().z(), 1.14, 0.03);                    // rolled up onto the 1 m platform
  EXPECT_GT(up.back().x(), 10.0);                            // take-off near the cliff at x 11
  EXPECT_LT(up.back().x(), 11.0);
  const auto& down = r.plan.segments[3].waypoints;
  EXPECT_GT(down.back().x(), 11.2);                          // landed beyond the cliff foot
  EXPECT_NEAR(down.back().z(), 0.14, 0.03);
  EXPECT_NEAR(r.plan.segments[4].waypoints.back().x(), 15.0, 0.05);
  // The plan's figures are the cost model of its waypoints, and it beats a pure flight.
  EXPECT_LT(PricingError(mp.model(), r.plan), 1e-12);
  ASSERT_TRUE(r.pure_flight_total.has_value());
  EXPECT_GT(r.pure_flight_total->energy_j, 3 * r.plan.total.energy_j);
  // The picture is written (looked at by eye: docs/planner.md).
  const std::string png = std::string(CAPSULE_BINARY_DIR) + "/planner_incline_cliff.png";
  RenderPlanPng(mp.ground(), r.plan, "incline_cliff", png);
  std::ifstream in(png, std::ios::binary);
  char magic[4] = {};
  in.read(magic, 4);
  EXPECT_EQ(std::string(magic + 1, 3), "PNG");
  EXPECT_THROW(RenderPlanPng(mp.ground(), r.plan, "x", "/nonexistent/dir/x.png"), std::runtime_error);
}

double ClosestAirApproach(const Plan& p, const Eigen::Vector3d& q) {
  double d = 1e9;
  for (const auto& s : p.segments) {
    if (s.mode == Mode::kWheel) continue;
    for (std::size_t k = 0; k < s.waypoints.size(); ++k) {
      const auto& b = s.waypoints[std::min(k + 1, s.waypoints.size() - 1)];
      d = std::min(d, PointSegmentDistance(q, s.waypoints[k], b));
    }
  }
  return d;
}

TEST(Mission, QuietZoneByTheCliffKeepsTheFlightAwayOrFails) {
  const maps::LoadedMap map = Shipped("incline_cliff");
  const robot::Robot robot = robot::LoadRobot("");
  const MissionPlanner mp(map.grid, robot, "incline_cliff");
  const Eigen::Vector3d observer(11.0, 2.0, 1.0);
  MissionRequest near = Request({1, 2}, {15, 2}, map.info.resolution_m);
  near.quiet = {{observer, 80.0}};  // air must stay 10^(5.4/20) = 1.86 m away
  const MissionResult r = mp.Run(near);
  ASSERT_EQ(r.plan.status, PlanStatus::kSolved) << r.tried;
  EXPECT_GE(ClosestAirApproach(r.plan, observer), std::pow(10.0, 5.4 / 20) - 1e-9) << r.Summary();
  MissionRequest strict = near;
  strict.quiet = {{observer, 60.0}};  // 18.6 m: no flight anywhere on the 16 m map
  const MissionResult s = mp.Run(strict);
  EXPECT_EQ(s.plan.status, PlanStatus::kNoPath);
  EXPECT_NE(s.tried.find("quiet zone"), std::string::npos) << s.tried;
}

TEST(Mission, WallRollsThroughTheGapUnlessFlightIsCheap) {
  const maps::LoadedMap map = Shipped("wall");
  {
    const MissionPlanner mp(map.grid, robot::LoadRobot(""), "wall");
    const MissionResult r = mp.Run(Request({13, 1}, {15.5, 1}, map.info.resolution_m));
    ASSERT_EQ(r.plan.status, PlanStatus::kSolved) << r.tried;
    EXPECT_EQ(Modes(r.plan), "wheel") << r.Summary();
    double max_y = 0;
    for (const auto& p : r.plan.segments[0].waypoints) max_y = std::max(max_y, p.y());
    EXPECT_GT(max_y, 17.0);  // through the gap at y 17 .. 18.5
    EXPECT_LT(max_y, 18.5);
  }
  {
    const MissionPlanner mp(map.grid, robot::LoadRobot("", {"planning.air_power_w=20"}), "wall");
    const MissionResult r = mp.Run(Request({13, 1}, {15.5, 1}, map.info.resolution_m));
    ASSERT_EQ(r.plan.status, PlanStatus::kSolved) << r.tried;
    // Take-off from the start cell itself (it lies on the air sub-lattice).
    EXPECT_EQ(Modes(r.plan), "takeoff air landing wheel") << r.Summary();
    double max_z = 0;
    for (const auto& s : r.plan.segments) {
      for (const auto& p : s.waypoints) max_z = std::max(max_z, p.z());
    }
    EXPECT_GT(max_z, 2.5 + 0.29);  // over the 2.5 m wall with the robot's clearance
  }
}

bool InBox(const Eigen::Vector3d& p, double x0, double x1, double y0, double y1) {
  return p.x() >= x0 && p.x() <= x1 && p.y() >= y0 && p.y() <= y1;
}

TEST(Mission, RoughRollsOverTheTwoCentimetreFieldNeverOverTheEight) {
  const maps::LoadedMap map = Shipped("rough");
  const MissionPlanner mp(map.grid, robot::LoadRobot(""), "rough");
  // Across field A (x 1..3, y 0.3..1.3, tiles 0/2/3 cm): from one side of it to the other.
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
  // A goal in field B cannot be rolled to: a bad input naming the goal.
  try {
    mp.Run(Request({0.5, 2.2}, {2.0, 2.2}, map.info.resolution_m));
    ADD_FAILURE() << "no error";
  } catch (const MissionInputError& e) {
    EXPECT_NE(std::string(e.what()).find("goal"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("no traversable surface"), std::string::npos) << e.what();
  }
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
  const MissionPlanner mp(map.grid, robot::LoadRobot("", {"planning.air_power_w=20"}), "wall");
  MissionRequest raw = Request({13, 1}, {15.5, 1}, map.info.resolution_m);
  raw.shorten = false;
  raw.compare_pure_flight = false;
  MissionRequest shortened = raw;
  shortened.shorten = true;
  const MissionResult a = mp.Run(raw), b = mp.Run(shortened);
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

}  // namespace
}  // namespace capsule::planner
