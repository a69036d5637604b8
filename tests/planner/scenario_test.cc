// The scenario missions on the shipped maps (maps/scenarios/, geometry in
// docs/maps.md), each written once and run with both planners: the exact lattice and
// the OMPL default (bitstar). The robot file's defaults unless stated. OMPL runs are
// bounded by an iteration budget, not by time, so they are reproducible and
// independent of the machine's load (seed 1, one test per process).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <string>
#include <vector>

#include "capsule/maps/map_file.h"
#include "capsule/planner/mission.h"
#include "capsule/planner/plan_picture.h"
#include "capsule/planner/sampling_planner.h"
#include "capsule/robot/robot_file.h"

namespace capsule::planner {
namespace {

using formats::Mode;
using formats::Plan;
using formats::PlanStatus;

// About 1 s of BIT* on an idle core (a quarter of it refines the wheel runs).
constexpr std::uint64_t kIterations = 40000;

maps::LoadedMap Shipped(const std::string& name) {
  return maps::LoadMap(std::string(CAPSULE_SOURCE_DIR) + "/maps/scenarios/" + name + ".bt");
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

bool InBox(const Eigen::Vector3d& p, double x0, double x1, double y0, double y1) {
  return p.x() >= x0 && p.x() <= x1 && p.y() >= y0 && p.y() <= y1;
}

class Scenario : public ::testing::TestWithParam<std::string> {
 protected:
  bool Lattice() const { return GetParam() == "lattice"; }

  MissionRequest Request(std::vector<double> start, std::vector<double> goal, double resolution_m) const {
    MissionRequest r;
    r.start = std::move(start);
    r.goal = std::move(goal);
    r.lattice.air_stride = planner::DefaultAirStride(resolution_m);
    r.planner = GetParam();
    if (!Lattice()) {
      r.time_limit_s = 1e9;
      r.sampling.iterations = kIterations;
      r.compare_pure_flight = false;
    }
    return r;
  }
};

TEST_P(Scenario, InclineCliffRollsUpTakesOffAtTheCliffLandsBeyond) {
  const maps::LoadedMap map = Shipped("incline_cliff");
  const MissionPlanner mp(map.grid, robot::LoadRobot(""), "incline_cliff");
  MissionRequest req = Request({1, 2}, {15, 2}, map.info.resolution_m);
  req.compare_pure_flight = true;
  const MissionResult r = mp.Run(req);
  ASSERT_EQ(r.plan.status, PlanStatus::kSolved) << r.tried;
  EXPECT_EQ(Modes(r.plan), "wheel takeoff air landing wheel") << r.Summary();
  ASSERT_EQ(r.plan.segments.size(), 5u);
  const auto& up = r.plan.segments[0].waypoints;
  EXPECT_NEAR(up.front().z(), 0.14, 0.01);  // starts on the low flat
  EXPECT_NEAR(up.back().z(), 1.14, 0.03);   // rolled up the incline onto the 1 m platform
  EXPECT_GT(up.back().x(), 10.0);           // took off near the cliff edge at x 11
  EXPECT_LT(up.back().x(), 11.0);
  const auto& down = r.plan.segments[3].waypoints;
  EXPECT_GT(down.back().x(), 11.2);         // landed beyond the cliff foot
  EXPECT_NEAR(down.back().z(), 0.14, 0.03);
  // The landing's descent at control.mode.landing_descent_mps costs its height, so the
  // flight comes down first and the landing starts low (lattice: 0.385 m above the
  // ground pose, the lowest air node there).
  if (Lattice()) {
    EXPECT_LT(down.front().z() - down.back().z(), 0.5);
  }
  EXPECT_NEAR(r.plan.segments[4].waypoints.back().x(), 15.0, 0.05);
  // The per-segment figures are the cost model of the plan's waypoints, and it beats a
  // pure flight by far (lattice: 4918 J against 2200 J).
  EXPECT_LT(PricingError(mp.model(), r.plan), 1e-12);
  ASSERT_TRUE(r.pure_flight_total.has_value());
  EXPECT_GT(r.pure_flight_total->energy_j, 2 * r.plan.total.energy_j);
  if (Lattice()) {
    // The picture is written (looked at by eye: docs/planner.md).
    const std::string png = std::string(CAPSULE_BINARY_DIR) + "/planner_incline_cliff.png";
    RenderPlanPng(mp.ground(), r.plan, "incline_cliff", png);
    std::ifstream in(png, std::ios::binary);
    char magic[4] = {};
    in.read(magic, 4);
    EXPECT_EQ(std::string(magic + 1, 3), "PNG");
    EXPECT_THROW(RenderPlanPng(mp.ground(), r.plan, "x", "/nonexistent/dir/x.png"), std::runtime_error);
  } else {
    // The shortened plan costs no more than the path OMPL returned (besides the take-off
    // stop, which the search leaves out: plan.h).
    ASSERT_TRUE(r.sampling.has_value());
    EXPECT_LE(r.plan.objective - TakeoffStopObjective(mp.model(), r.plan.segments), r.sampling->cost + 1e-6);
    EXPECT_FALSE(r.sampling->history.empty());
    std::printf("incline_cliff %s: %.1f J (search %.1f J, %llu iterations, %.2f s)\n", r.plan.planner.c_str(),
                r.plan.objective, r.sampling->cost, static_cast<unsigned long long>(r.sampling->iterations),
                r.sampling->time_s);
  }
}

TEST_P(Scenario, QuietZoneByTheCliffKeepsTheFlightAwayOrFails) {
  const maps::LoadedMap map = Shipped("incline_cliff");
  const MissionPlanner mp(map.grid, robot::LoadRobot(""), "incline_cliff");
  const Eigen::Vector3d observer(11.0, 2.0, 1.0);
  MissionRequest near = Request({1, 2}, {15, 2}, map.info.resolution_m);
  near.quiet = {{observer, 80.0}};  // rotors must stay 10^(5.4/20) = 1.86 m away
  const MissionResult r = mp.Run(near);
  if (Lattice()) {
    ASSERT_EQ(r.plan.status, PlanStatus::kSolved) << r.tried;
  }
  if (r.plan.status == PlanStatus::kSolved) {
    for (const auto& s : r.plan.segments) {
      const Mode m = s.mode == Mode::kWheel ? Mode::kWheel : Mode::kAir;
      const double limit = mp.model().MinDistance(m, near.quiet[0]);
      if (m == Mode::kAir) {
        EXPECT_GE(limit, std::pow(10.0, 5.4 / 20) - 1e-9);
      }
      for (std::size_t k = 0; k + 1 < s.waypoints.size(); ++k) {
        EXPECT_GE(PointSegmentDistance(observer, s.waypoints[k], s.waypoints[k + 1]), limit - 1e-9)
            << ToString(s.mode) << " piece " << k << "\n" << r.Summary();
      }
    }
  } else {
    EXPECT_NE(r.tried.find("quiet zone"), std::string::npos) << r.tried;
  }
  MissionRequest strict = near;
  strict.quiet = {{observer, 60.0}};  // 18.6 m: no flight anywhere on the 16 m map
  if (!Lattice()) strict.sampling.iterations = 5000;
  const MissionResult s = mp.Run(strict);
  EXPECT_EQ(s.plan.status, PlanStatus::kNoPath);
  EXPECT_NE(s.tried.find("quiet zone"), std::string::npos) << s.tried;
  if (!Lattice()) {
    EXPECT_NE(s.tried.find("no exact solution"), std::string::npos) << s.tried;
  }
}

TEST_P(Scenario, WallRollsThroughTheGapUnlessFlightIsCheap) {
  const maps::LoadedMap map = Shipped("wall");
  {
    const MissionPlanner mp(map.grid, robot::LoadRobot(""), "wall");
    for (const auto& [start, goal] : {std::pair<std::vector<double>, std::vector<double>>{{13, 1}, {15.5, 1}},
                                      std::pair<std::vector<double>, std::vector<double>>{{5, 2}, {25, 2}}}) {
      const MissionResult r = mp.Run(Request(start, goal, map.info.resolution_m));
      ASSERT_EQ(r.plan.status, PlanStatus::kSolved) << r.tried;
      EXPECT_EQ(Modes(r.plan), "wheel") << r.Summary();
      EXPECT_GT(MaxOf(r.plan, 1), 17.0);  // through the gap at y 17 .. 18.5
      EXPECT_LT(MaxOf(r.plan, 1), 18.5);
    }
  }
  {
    const MissionPlanner mp(map.grid, robot::LoadRobot("", {"planning.air_power_factor=0.04"}), "wall");
    const MissionResult r = mp.Run(Request({13, 1}, {15.5, 1}, map.info.resolution_m));
    ASSERT_EQ(r.plan.status, PlanStatus::kSolved) << r.tried;
    if (Lattice()) {
      // Take-off from the start cell itself (it lies on the air sub-lattice).
      EXPECT_EQ(Modes(r.plan), "takeoff air landing wheel") << r.Summary();
    } else {
      EXPECT_NE(Modes(r.plan).find("takeoff air landing"), std::string::npos) << r.Summary();
    }
    EXPECT_GT(MaxOf(r.plan, 2), 2.5 + 0.29);  // over the 2.5 m wall with the robot's clearance
    EXPECT_LT(MaxOf(r.plan, 1), 17.0);        // not round through the gap
  }
}

TEST_P(Scenario, RoughRollsOverTheTwoCentimetreFieldNeverOverTheEight) {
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

INSTANTIATE_TEST_SUITE_P(Planners, Scenario, ::testing::Values(std::string("lattice"), std::string(kDefaultSamplingPlanner)),
                         [](const ::testing::TestParamInfo<std::string>& info) { return info.param; });

}  // namespace
}  // namespace capsule::planner
