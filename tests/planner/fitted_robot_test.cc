// A robot file written the way `capsule fit` writes one (robot::EmitRobotYaml with a
// comment on each fitted key, apps/cmd_log.cc) changes the plan by the model's own
// ratios: body.mass_kg 1.8 -> 2.3 kg (a heavier robot, as a fit of a loaded robot's logs
// would give) raises every flight segment's price by the rotor model's power ratio
// (momentum theory: about (2.3 / 1.8)^1.5 = 1.44), leaves level rolling alone, and the
// planner still finds the same take-off and landing on incline_cliff.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include "capsule/maps/map_file.h"
#include "capsule/planner/mission.h"
#include "capsule/planner/plan.h"
#include "capsule/robot/robot_file.h"

namespace capsule::planner {
namespace {

using formats::Mode;

TEST(FittedRobot, FlightPricesMoveByTheModelsRatio) {
  robot::Robot fitted = robot::LoadRobot("");
  robot::SetParameter(fitted, "body.mass_kg", 2.3);
  const std::string path = (std::filesystem::path(CAPSULE_BINARY_DIR) / "fitted_heavy_robot.yaml").string();
  {
    std::ofstream out(path);
    out << robot::EmitRobotYaml(fitted, {{"body.mass_kg", "fitted: 2.3 +- 0.01 kg (hover thrust of a loaded log)"}});
  }
  const robot::Robot heavy = robot::LoadRobot(path);
  ASSERT_DOUBLE_EQ(heavy.body.mass_kg, 2.3);
  const robot::Robot base = robot::LoadRobot("");

  const maps::LoadedMap map = maps::LoadMap(std::string(CAPSULE_SOURCE_DIR) + "/maps/scenarios/incline_cliff.bt");
  MissionRequest req;
  req.start = {1, 2};
  req.goal = {15, 2};
  req.lattice.air_stride = DefaultAirStride(map.info.resolution_m);
  req.compare_pure_flight = false;
  const MissionResult a = MissionPlanner(map.grid, base, "incline_cliff").Run(req);
  const MissionResult b = MissionPlanner(map.grid, heavy, "incline_cliff").Run(req);
  ASSERT_EQ(a.plan.status, formats::PlanStatus::kSolved);
  ASSERT_EQ(b.plan.status, formats::PlanStatus::kSolved);
  ASSERT_EQ(a.plan.segments.size(), b.plan.segments.size());

  const FlightFigures fa = FlightFiguresOf(base), fb = FlightFiguresOf(heavy);
  const double hover_ratio = fb.hover_power_w / fa.hover_power_w;
  EXPECT_NEAR(hover_ratio, std::pow(2.3 / 1.8, 1.5), 0.01);
  const CostModel base_model(base);
  for (size_t i = 0; i < b.plan.segments.size(); ++i) {
    const formats::PlanSegment& s = b.plan.segments[i];
    ASSERT_EQ(s.mode, a.plan.segments[i].mode) << i;
    // The heavy plan's own waypoints priced with the base robot: the ratio is the model's.
    const double base_j = PlanSegmentCost(base_model, b.plan.segments, i).energy_j;
    const double ratio = s.energy_j / base_j;
    std::printf("segment %zu %-8s heavy %7.1f J, same waypoints with the base robot %7.1f J: x %.3f\n", i,
                formats::ToString(s.mode), s.energy_j, base_j, ratio);
    if (s.mode == Mode::kWheel) {
      // Rolling: planning.wheel_power_w at wheel_speed_mps, and the climb m g c / eta (mass ratio 1.28).
      EXPECT_GE(ratio, 1.0 - 1e-9);
      EXPECT_LE(ratio, 2.3 / 1.8 + 1e-9);
    } else {
      // Flight: the rotor model's ratio, a little less for the take-off's 2 s idle hold.
      EXPECT_NEAR(ratio, hover_ratio, (s.mode == Mode::kTakeoff ? 0.03 : 0.015) * hover_ratio);
    }
  }
  // The search sees the same choice (take-off at the lip, landing low beyond the cliff).
  for (size_t i = 1; i + 1 < b.plan.segments.size(); ++i) {
    EXPECT_LT((b.plan.segments[i].waypoints.front() - a.plan.segments[i].waypoints.front()).norm(), 0.5) << i;
  }
  std::printf("plan %.1f J with the base robot, %.1f J with the fitted heavy one (x %.3f)\n", a.plan.total.energy_j,
              b.plan.total.energy_j, b.plan.total.energy_j / a.plan.total.energy_j);
}

}  // namespace
}  // namespace capsule::planner
