// The rolling speed the planner prices against the one the optimizer rolls at
// (docs/ocp.md, "Wheel speed"). Energy per metre on level ground at a steady speed v,
//   e(v) = P(v) / v = P_idle / v + C_rr M g / eta_gear + 2 R (C_rr M g r / 2 k_t)^2 / v,
// falls with v, so the energy-optimal speed is the fastest allowed: the wheel NLP's
// speed limit, which is the robot file's planning.wheel_speed_mps (SettingsFromRobot),
// and planning.wheel_power_w is P at that speed.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <stdexcept>
#include <vector>

#include "capsule/control/terrain.h"
#include "capsule/control/trajectory_follower.h"
#include "capsule/dynamics/power.h"
#include "capsule/ocp/refine.h"
#include "capsule/ocp/sampling.h"
#include "capsule/planner/cost_model.h"
#include "capsule/planner/plan.h"
#include "test_problems.h"

namespace capsule::ocp {
namespace {

// The wheel model's electrical power rolling steadily at speed_mps on level ground: each
// servo holds half the rolling resistance's torque, C_rr M g r / 2, at v / r.
double SteadyRollingPowerW(const OcpParams& p, double speed_mps) {
  const double torque = p.wheel.rolling_resistance * p.wheel.total_mass_kg * p.wheel.gravity_mps2 * p.wheel.wheel_radius_m / 2;
  return p.power.IdlePower() + 2 * dynamics::ServoElectricalPower(p.power, torque, speed_mps / p.wheel.wheel_radius_m);
}

TEST(OcpWheelSpeed, RobotFilePricesTheWheelModelAtTheSpeedLimit) {
  const robot::Robot& robot = testing::DefaultRobot();
  const OcpParams p = OcpParamsFromRobot(robot);
  EXPECT_DOUBLE_EQ(SettingsFromRobot(robot).max_wheel_speed_mps, robot.planning.wheel_speed_mps);
  // 4.89 W idle + 0.353 W rolling resistance + 0.005 W copper = 5.248 W.
  EXPECT_NEAR(robot.planning.wheel_power_w, SteadyRollingPowerW(p, robot.planning.wheel_speed_mps), 0.01);
  // Energy per metre falls with the speed up to the limit.
  for (double v = 0.1; v < robot.planning.wheel_speed_mps; v += 0.1) {
    EXPECT_GT(SteadyRollingPowerW(p, v) / v, SteadyRollingPowerW(p, v + 0.1) / (v + 0.1)) << v;
  }
  robot::Robot too_fast = robot;
  too_fast.planning.wheel_speed_mps = 1.0;  // over 7 rad/s x 0.14 m
  EXPECT_THROW(SettingsFromRobot(too_fast), std::invalid_argument);
}

struct Rolled {
  double plan_j = 0, plan_s = 0, predicted_j = 0, predicted_s = 0, simulated_j = 0, peak_speed_mps = 0;
};

// A 50 m straight roll planned (the planner's cost model), refined and flown in the
// closed loop (seed 1) with the robot's rolling speed at speed_mps.
Rolled RollFiftyMetres(double speed_mps) {
  robot::Robot robot = testing::DefaultRobot();
  robot.planning.wheel_speed_mps = speed_mps;
  robot.planning.wheel_power_w = SteadyRollingPowerW(OcpParamsFromRobot(robot), speed_mps);
  const double r = robot.geometry.wheel_radius_m;
  formats::Plan plan;
  plan.status = formats::PlanStatus::kSolved;
  formats::PlanSegment seg;
  seg.mode = formats::Mode::kWheel;
  seg.waypoints = {Eigen::Vector3d(0, 0, r), Eigen::Vector3d(50, 0, r)};
  plan.segments.push_back(seg);
  planner::PriceSegments(planner::CostModel(robot), &plan);
  Rolled out;
  out.plan_j = plan.segments[0].energy_j;
  out.plan_s = plan.segments[0].duration_s;
  const RefineResult refined = RefinePlan(robot, plan, {}, SettingsFromRobot(robot));
  if (refined.failure) {
    ADD_FAILURE() << refined.failure->message;
    return out;
  }
  out.predicted_j = refined.trajectory.predicted_energy_j;
  out.predicted_s = refined.trajectory.duration_s;
  for (const auto& x : refined.trajectory.segments[0].wheel->x) {
    out.peak_speed_mps = std::max(out.peak_speed_mps, x[dynamics::WheelIndex::kSpeed]);
  }
  const formats::Trajectory tf = ToFormatsTrajectory(robot, refined.trajectory, 50);
  const control::ProfileTerrain flat = control::FlatTerrain(0);
  const control::TrajectoryRun run = control::FlyTrajectory(robot, flat, tf.setpoints, static_cast<int>(tf.segments.size()), 1);
  EXPECT_TRUE(run.completed && !run.crashed);
  out.simulated_j = run.energy_j;
  std::printf("rolling at %.2f m/s: plan %.1f J %.1f s (%.2f J/m) | optimizer %.1f J %.1f s, peak %.3f m/s | simulated %.1f J"
              " (%.2f J/m)\n",
              speed_mps, out.plan_j, out.plan_s, out.plan_j / 50, out.predicted_j, out.predicted_s, out.peak_speed_mps,
              out.simulated_j, out.simulated_j / 50);
  return out;
}

// The plan prices the speed the optimizer rolls at, and that speed is the cheaper one
// in the closed loop too.
TEST(OcpWheelSpeed, PlanPricesTheSpeedTheOptimizerRollsAt) {
  const robot::Robot& robot = testing::DefaultRobot();
  const Rolled limit = RollFiftyMetres(robot.planning.wheel_speed_mps);
  // The optimizer cruises at the limit; the plan's price leaves out its start and stop,
  // a few seconds at about the rolling power (measured +4.6 s, +22.2 J on 83.3 s and
  // 437.3 J). Priced at 0.5 m/s, the plan would be 12 s longer than the optimizer's.
  EXPECT_NEAR(limit.peak_speed_mps, robot.planning.wheel_speed_mps, 1e-3);
  constexpr double kStartAndStopS = 6;
  EXPECT_GE(limit.predicted_s, limit.plan_s);
  EXPECT_LE(limit.predicted_s, limit.plan_s + kStartAndStopS);
  EXPECT_NEAR(limit.predicted_j, limit.plan_j, robot.planning.wheel_power_w * kStartAndStopS);
  // Rolling slower costs more, planned, optimized and simulated.
  const Rolled slower = RollFiftyMetres(0.5);
  EXPECT_GT(slower.plan_j, limit.plan_j);
  EXPECT_GT(slower.predicted_j, limit.predicted_j);
  EXPECT_GT(slower.simulated_j, limit.simulated_j);
}

}  // namespace
}  // namespace capsule::ocp
