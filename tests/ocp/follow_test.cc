// The refined incline_cliff trajectory flown by the onboard controllers in the
// closed-loop simulator (control/trajectory_follower.h): tracking and energy.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <string>
#include <utility>
#include <vector>

#include "capsule/control/trajectory_follower.h"
#include "capsule/maps/map_file.h"
#include "capsule/mission/sim_adapters.h"
#include "capsule/ocp/refine.h"
#include "capsule/ocp/sampling.h"
#include "capsule/planner/mission.h"
#include "test_problems.h"

namespace capsule::ocp {
namespace {

// The refined `plan` on maps/scenarios/<map_name>.bt flown in the closed loop; the
// prediction into predicted_j, the trajectory's segments into segments, the energy of
// the simulation's last second (the run goes on 1 s past the trajectory's end, and that
// second counts to the last segment) into tail_j.
control::TrajectoryRun RefineAndFlyPlan(const std::string& map_name, const formats::Plan& plan, double* predicted_j,
                                        std::vector<formats::TrajectorySegment>* segments = nullptr,
                                        double* tail_j = nullptr) {
  const robot::Robot& robot = testing::DefaultRobot();
  const OcpSettings s = SettingsFromRobot(robot);
  const maps::LoadedMap map = maps::LoadMap(std::string(CAPSULE_SOURCE_DIR) + "/maps/scenarios/" + map_name + ".bt");
  const maps::DistanceField field(map.grid, maps::FromRobot(robot).unknown_fly);
  const maps::GroundModel ground(map.grid, maps::FromRobot(robot));
  const RefineResult r = RefinePlan(robot, plan, {&field, &ground}, s);
  if (r.failure) {
    ADD_FAILURE() << r.failure->message;
    return {};
  }
  // Round trip through trajectory.json, as capsule simulate --trajectory reads it.
  const formats::Trajectory tf =
      formats::TrajectoryFromJsonText(formats::TrajectoryToJsonText(ToFormatsTrajectory(robot, r.trajectory, 50)), "test");
  const std::vector<formats::Setpoint>& sps = tf.setpoints;
  // The map's ground as the simulator's terrain, as capsule simulate --trajectory does.
  const mission::MapTerrain terrain(ground);
  formats::Mode last_mode = formats::Mode::kWheel;
  std::vector<std::pair<double, double>> power;  // (t, W) of every step
  const control::TrajectoryRun run = control::FlyTrajectory(
      robot, terrain, sps, static_cast<int>(tf.segments.size()), 1, [&last_mode, &power](const control::LogRow& row) {
        power.emplace_back(row.t_s, row.power_w);
        if (std::getenv("OCP_DEBUG") && std::fmod(row.t_s, 1.0) < 0.0025) {
          std::printf("  t %6.2f p (%.2f %.2f %.2f) v (%.2f %.2f %.2f) wheel_cmd %.2f %.2f\n", row.t_s, row.p_W[0], row.p_W[1], row.p_W[2], row.v_W[0],
                      row.v_W[1], row.v_W[2], row.wheel_cmd_rad_s[0], row.wheel_cmd_rad_s[1]);
        }
        if (row.mode != last_mode) {
          std::printf("  t = %6.2f s  mode %s at (%.2f, %.2f, %.2f)\n", row.t_s, formats::ToString(row.mode), row.p_W[0],
                      row.p_W[1], row.p_W[2]);
          last_mode = row.mode;
        }
      });
  std::printf("closed loop: completed %d crashed %d, %.1f s; RMSE air %.3f m wheel %.3f m; energy %.1f J measured, %.1f J predicted\n",
              run.completed, run.crashed, run.duration_s, run.air_position_rmse_m, run.wheel_position_rmse_m, run.energy_j,
              tf.predicted_energy_j);
  for (size_t i = 0; i < run.segments.size(); ++i) {
    std::printf("  segment %zu %-8s rmse %.3f m (%ld samples)  energy %.1f J  predicted %.1f J\n", i, ToString(tf.segments[i].mode),
                run.segments[i].position_rmse_m, run.segments[i].samples, run.segments[i].energy_j,
                tf.segments[i].predicted_energy_j);
  }
  *predicted_j = tf.predicted_energy_j;
  if (segments) *segments = tf.segments;
  if (tail_j && power.size() > 1) {
    const double dt = power[1].first - power[0].first, end = power.back().first;
    *tail_j = 0;
    for (const auto& [t, w] : power) {
      if (t > end - 1.0 + dt / 2) *tail_j += w * dt;
    }
  }
  return run;
}

control::TrajectoryRun RefineAndFly(const std::string& map_name, const std::string& plan_name, double* predicted_j) {
  const formats::Plan plan = formats::ReadPlanFile(std::string(CAPSULE_SOURCE_DIR) + "/tests/ocp/plans/" + plan_name + ".json");
  return RefineAndFlyPlan(map_name, plan, predicted_j);
}

// maps/scenarios/<map>.bt's trajectory of tests/ocp/plans/<plan>.json flown to its end,
// no crash, within the bounds: the issue asks for 0.10 m in the air and 0.05 m on wheels;
// the bounds leave about twice the noisy figures; the energy bound is the issue's.
void ExpectFlownWithinBounds(const std::string& map_name, const std::string& plan_name) {
  double predicted = 0;
  const control::TrajectoryRun run = RefineAndFly(map_name, plan_name, &predicted);
  EXPECT_TRUE(run.completed);
  EXPECT_FALSE(run.crashed);
  EXPECT_LE(run.air_position_rmse_m, 0.06);
  EXPECT_LE(run.wheel_position_rmse_m, 0.03);
  EXPECT_NEAR(run.energy_j, predicted, 0.10 * predicted);
}

// Measured air 0.028 m, wheel 0.008 m, energy -3.1 % (docs/ocp.md; with the ICM20608's
// noise, a bias and a 5 ms delay, seeds 1-3: air 0.030-0.048 m, wheel 0.008-0.010 m,
// energy +1.6-2.2 %).
TEST(OcpFollow, InclineCliffTrajectoryInTheClosedLoop) { ExpectFlownWithinBounds("incline_cliff", "incline_cliff"); }

// Over the wall (hand-written plan tests/ocp/plans/wall_over.json): measured air 0.017 m,
// wheel 0.009 m, energy -0.2 % (noisy, seeds 1-3: air 0.019 m, wheel 0.010-0.011 m).
TEST(OcpFollow, WallTrajectoryInTheClosedLoop) { ExpectFlownWithinBounds("wall", "wall_over"); }

// The default mission's plan (`capsule mission`: the lattice on incline_cliff from (1, 2)
// to (15, 2)), refined and flown: each wheel segment's simulated energy within 8 % of
// the optimizer's prediction (measured +2.9 % on the climb, +5.9 % on the roll after the
// landing, whose simulated energy here leaves out the 1 s the simulation runs on past
// the end). The optimizer prices the planned servo torques and speeds with the
// simulator's own power model (dynamics/power.h); what it cannot see is the balance
// loop's corrections around them (docs/ocp.md, "Wheel energy").
TEST(OcpFollow, DefaultMissionWheelEnergyAsPredicted) {
  const robot::Robot& robot = testing::DefaultRobot();
  const maps::LoadedMap map = maps::LoadMap(std::string(CAPSULE_SOURCE_DIR) + "/maps/scenarios/incline_cliff.bt");
  const planner::MissionPlanner mp(map.grid, robot, "incline_cliff");
  planner::MissionRequest req;
  req.start = {1, 2};
  req.goal = {15, 2};
  req.planner = "lattice";
  req.lattice.air_stride = planner::DefaultAirStride(map.info.resolution_m);
  req.compare_pure_flight = false;
  const planner::MissionResult plan = mp.Run(req);
  ASSERT_EQ(plan.plan.status, formats::PlanStatus::kSolved) << plan.tried;
  double predicted = 0, tail = 0;
  std::vector<formats::TrajectorySegment> segments;
  const control::TrajectoryRun run = RefineAndFlyPlan("incline_cliff", plan.plan, &predicted, &segments, &tail);
  ASSERT_TRUE(run.completed);
  ASSERT_EQ(run.segments.size(), segments.size());
  int wheel_segments = 0;
  for (size_t i = 0; i < segments.size(); ++i) {
    if (segments[i].mode != formats::Mode::kWheel) continue;
    ++wheel_segments;
    const double simulated = run.segments[i].energy_j - (i + 1 == segments.size() ? tail : 0.0);
    const double predicted_j = segments[i].predicted_energy_j;
    std::printf("  wheel segment %zu: simulated %.1f J, predicted %.1f J (%+.1f %%)\n", i, simulated, predicted_j,
                100 * (simulated / predicted_j - 1));
    EXPECT_NEAR(simulated, predicted_j, 0.08 * predicted_j) << "segment " << i;
  }
  EXPECT_EQ(wheel_segments, 2);
}

}  // namespace
}  // namespace capsule::ocp
