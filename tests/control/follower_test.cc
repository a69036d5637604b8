// Following a planned motion: the wheel feed-forward's balance pitch against the wheel
// model, a rest-to-rest run up a 10-degree ramp tracked by the follower, the take-off
// held aligned on the ground, and an air-first trajectory's start.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

#include "capsule/control/simulator.h"
#include "capsule/control/trajectory_follower.h"
#include "capsule/control/wheel_controller.h"
#include "capsule/dynamics/centre.h"
#include "capsule/dynamics/wheel_model.h"
#include "capsule/robot/robot_file.h"
#include "support/default_robot.h"
#include "support/units.h"

namespace capsule::control {

using formats::Mode;

namespace {

using WI = dynamics::WheelIndex;
using test_support::DefaultRobot;
using test_support::kDeg;

// At BalancePitch the wheel model rides steadily: with the servo torque that moves the
// axle at a, the model's own accelerations are a along the surface and 0 in pitch.
TEST(WheelFeedForward, BalancePitchIsWhereTheWheelModelRidesSteadily) {
  const dynamics::WheelParams<double> p = dynamics::WheelParamsFromRobot(DefaultRobot());
  const double r = p.wheel_radius_m, m_eff = p.total_mass_kg + 2 * p.wheel_inertia_kg_m2 / (r * r);
  for (double slope_deg : {-10.0, 0.0, 5.0, 10.5}) {
    for (double accel : {-0.5, 0.0, 0.8}) {
      const double slope = slope_deg * kDeg, speed = 0.5;
      const double pitch = BalancePitch(p, slope, accel, speed);
      dynamics::WheelState<double> x = dynamics::WheelState<double>::Zero();
      x[WI::kPitch] = pitch;
      x[WI::kSpeed] = speed;
      const double rolling = p.rolling_resistance * p.total_mass_kg * p.gravity_mps2 * std::cos(slope) * std::tanh(speed / 0.01);
      const double torque = r * (m_eff * accel + p.total_mass_kg * p.gravity_mps2 * std::sin(slope) + rolling) / 2;
      ASSERT_LT(std::abs(torque), p.servo_torque_limit_n_m);
      const dynamics::Vec2<double> rel = dynamics::ServoRelativeSpeed(p, x);
      const dynamics::WheelInput<double> u = rel + dynamics::Vec2<double>::Constant(torque / p.servo_gain_n_m_s);
      dynamics::WheelEnvironment<double> env;
      env.slope_rad = slope;
      const dynamics::WheelState<double> dx = dynamics::WheelDerivative(p, x, u, env);
      EXPECT_NEAR(dx[WI::kSpeed], accel, 1e-9) << slope_deg << " deg, " << accel << " m/s^2";
      EXPECT_NEAR(dx[WI::kPitchRate], 0, 1e-9) << slope_deg << " deg, " << accel << " m/s^2";
    }
  }
  std::printf("balance pitch at rest on 10.5 degrees: %.1f deg (flat %.1f deg)\n",
              BalancePitch(p, 10.5 * kDeg, 0, 0) / kDeg, BalancePitch(p, 0, 0, 0) / kDeg);
}

// A ramp 2 m long at 10 degrees between two flats.
ProfileTerrain Ramp() {
  const double rise = 2 * std::tan(10 * kDeg);
  return ProfileTerrain({{0.0, 0.0}, {3.0, 0.0}, {5.0, rise}, {12.0, rise}});
}

// Rest to rest over 8 m along x at up to 0.6 m/s (accelerations in 1.5 s, smooth), at
// 50 Hz, on `terrain`: what ocp's wheel segments look like.
std::vector<formats::Setpoint> RampRun(const Terrain& terrain) {
  const double v = 0.6, ramp_s = 1.5, length = 8.0;
  const double cruise_s = (length - v * ramp_s) / v, total = 2 * ramp_s + cruise_s;
  std::vector<formats::Setpoint> out;
  double x = 1.0;
  for (int k = 0; k * 0.02 <= total + 1e-9; ++k) {
    const double t = k * 0.02;
    double speed = v;
    if (t < ramp_s) speed = v * 0.5 * (1 - std::cos(M_PI * t / ramp_s));
    if (t > total - ramp_s) speed = v * 0.5 * (1 - std::cos(M_PI * (total - t) / ramp_s));
    if (k > 0) x += 0.5 * (speed + out.back().forward_speed_mps) * 0.02;
    formats::Setpoint sp;
    sp.t_s = t;
    sp.p_WA = Vec3<double>(x, 0, terrain.Height(x, 0) + DefaultRobot().geometry.wheel_radius_m);
    sp.v_W = Vec3<double>(speed, 0, 0);
    sp.forward_speed_mps = speed;
    out.push_back(sp);
  }
  return out;
}

TEST(TrajectoryFollower, TracksARestToRestRunUpATenDegreeRamp) {
  const ProfileTerrain ramp = Ramp();
  const std::vector<formats::Setpoint> sps = RampRun(ramp);
  const TrajectoryRun run = FlyTrajectory(DefaultRobot(), ramp, sps, 1, 1);
  std::printf("10-degree ramp, rest to rest: wheel RMSE %.4f m\n", run.wheel_position_rmse_m);
  EXPECT_TRUE(run.completed);
  EXPECT_FALSE(run.crashed);
  // Measured 0.012 m; the balance cascade alone (no feed-forward) fell 0.09 m behind
  // on the hand-written incline_cliff plan.
  EXPECT_LT(run.wheel_position_rmse_m, 0.02);
}

TEST(OnboardController, HoldsTheTakeOffAlignedOnTheGroundUntilReleased) {
  const ProfileTerrain ground = FlatTerrain();
  Simulator sim(DefaultRobot(), ground, InitialState{});
  Reference ref;
  ref.locomotion = Locomotion::kAir;
  ref.air.p_W = Vec3<double>(0, 0, 1.0);
  ref.hold_takeoff = true;
  for (int k = 0; k < 1600; ++k) sim.Step(ref);  // 4 s
  EXPECT_EQ(sim.mode(), Mode::kTransition);
  EXPECT_FALSE(sim.airborne());
  const Vec2<double> a = sim.ServoAngles();
  EXPECT_LT(std::abs(sim.Pitch() + dynamics::WrapAngle(a[0])), 2 * kDeg);
  EXPECT_LT(std::abs(sim.Pitch() + dynamics::WrapAngle(a[1])), 2 * kDeg);
  ref.hold_takeoff = false;
  double airborne_after = -1;
  for (int k = 0; k < 400 && airborne_after < 0; ++k) {
    sim.Step(ref);
    if (sim.mode() == Mode::kAir) airborne_after = (k + 1) * sim.dt_s();
  }
  std::printf("take-off released after 4 s aligned: in the air %.3f s later\n", airborne_after);
  EXPECT_GE(airborne_after, 0);
  EXPECT_LT(airborne_after, 0.5);
}

// An air-first trajectory starts hovering with its centre, not its COM, at the first
// setpoint's centre: holding that point, the centre neither starts off it nor moves off it
// (a COM placed at the centre starts |(c_x, 0, -H)| = 6 cm above it).
TEST(FlyTrajectory, AnAirFirstTrajectoryStartsWithItsCentreAtTheFirstSetpoint) {
  const ProfileTerrain ground = FlatTerrain();
  const dynamics::AerialParams<double> aerial = dynamics::AerialParamsFromRobot(DefaultRobot());
  std::vector<formats::Setpoint> hold;
  for (int k = 0; k <= 150; ++k) {
    formats::Setpoint sp;
    sp.t_s = k * 0.02;
    sp.mode = Mode::kAir;
    sp.p_WA = Vec3<double>(1, 2, 1.5);
    sp.q_WB = dynamics::QuaternionFromYawPitchRoll(0.4, 0.0, 0.0);
    sp.yaw_rad = 0.4;
    sp.thrust_n = aerial.mass_kg * aerial.gravity_mps2;  // hover: the attitude loop's feed-forward
    hold.push_back(sp);
  }
  double first_error_m = -1, worst_error_m = 0;
  const TrajectoryRun run = FlyTrajectory(DefaultRobot(), ground, hold, 1, 1, [&](const LogRow& row) {
    const Vec3<double> centre =
        dynamics::CentreFromCom(aerial, row.p_W, dynamics::RotationFromQuaternion(row.q_WB.normalized()));
    const double e = (centre - hold.front().p_WA).norm();
    if (first_error_m < 0) first_error_m = e;
    worst_error_m = std::max(worst_error_m, e);
  });
  std::printf("air-first hold: centre %.4f m off at the first step, at most %.4f m, air RMSE %.4f m\n", first_error_m,
              worst_error_m, run.air_position_rmse_m);
  EXPECT_TRUE(run.completed);
  EXPECT_FALSE(run.crashed);
  EXPECT_LT(first_error_m, 0.005);
  EXPECT_LT(worst_error_m, 0.02);
  EXPECT_EQ(run.tracking_undefined_reason, "");
}

// The same hold at a control rate the loops cannot be stable at (robot check refuses
// it; set here in the value itself) diverges: its position RMSEs are undefined, and
// the reason says the run diverged, where and why.
TEST(FlyTrajectory, ADivergedRunHasNoTrackingFigures) {
  robot::Robot coarse = DefaultRobot();
  coarse.sim.control_rate_hz = 10;
  const dynamics::AerialParams<double> aerial = dynamics::AerialParamsFromRobot(coarse);
  std::vector<formats::Setpoint> hold;
  for (int k = 0; k <= 500; ++k) {
    formats::Setpoint sp;
    sp.t_s = k * 0.02;
    sp.mode = Mode::kAir;
    sp.p_WA = Vec3<double>(0, 5 * k * 0.02, 1.5);
    sp.thrust_n = aerial.mass_kg * aerial.gravity_mps2;
    hold.push_back(sp);
  }
  const TrajectoryRun run = FlyTrajectory(coarse, FlatTerrain(), hold, 1, 1);
  std::printf("diverged run: %s; air RMSE field %g m\n", run.tracking_undefined_reason.c_str(), run.air_position_rmse_m);
  EXPECT_TRUE(run.crashed);
  EXPECT_EQ(run.tracking_undefined_reason.rfind("the run diverged", 0), 0u) << run.tracking_undefined_reason;
  EXPECT_NE(run.tracking_undefined_reason.find("control rate 10 Hz"), std::string::npos) << run.tracking_undefined_reason;
}

}  // namespace
}  // namespace capsule::control
