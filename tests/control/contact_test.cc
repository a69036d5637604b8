// The wheel's contact with the terrain (terrain.h) and what the simulator does with it:
// the envelope over steps and edges, falling off a cliff, dropping off a small step,
// being blocked by a wall, falling over.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "capsule/control/simulator.h"
#include "capsule/control/terrain.h"
#include "capsule/control/wheel_controller.h"
#include "capsule/robot/robot_file.h"
#include "support/default_robot.h"
#include "support/units.h"

namespace capsule::control {
namespace {

using test_support::DefaultRobot;
using test_support::kDeg;

constexpr double kR = 0.14;  // the robot file's wheel radius (checked below)

TEST(WheelContact, OnARampTheAxleIsROverCosBetaAboveTheSurface) {
  ASSERT_DOUBLE_EQ(DefaultRobot().geometry.wheel_radius_m, kR);
  const double beta = 10 * kDeg;
  const ProfileTerrain ramp({{0.0, 0.0}, {10.0, 10.0 * std::tan(beta)}});
  for (double x : {3.0, 5.0, 9.95}) {  // 9.95: within reach of the top vertex (sampled, not closed form)
    const WheelContact c = FindWheelContact(ramp, x, 0, 0, 10, kR);
    ASSERT_TRUE(c.ground);
    {
      EXPECT_NEAR(c.axle_z_m, x * std::tan(beta) + kR / std::cos(beta), 1e-12) << x;
      EXPECT_NEAR(c.slope_rad, beta, 1e-12) << x;
      EXPECT_EQ(c.curvature_1pm, 0.0);
    }
    // Heading backwards: the same axle height, the slope downhill.
    const WheelContact back = FindWheelContact(ramp, x, 0, M_PI, 10, kR);
    EXPECT_NEAR(back.axle_z_m, c.axle_z_m, 1e-9) << x;
  }
  // From x_top - r sin(beta) to the top vertex the wheel pivots on it (the convex kink
  // onto the flat top): z = h_top + sqrt(r^2 - d^2), the vertex d ahead.
  const double top = 10.0 * std::tan(beta);
  const WheelContact over = FindWheelContact(ramp, 10.0 - 0.01, 0, 0, 10, kR);
  EXPECT_NEAR(over.axle_z_m, top + std::sqrt(kR * kR - 0.01 * 0.01), 1e-9);
  EXPECT_NEAR(over.curvature_1pm, 1 / kR, 1e-9);
  EXPECT_NEAR(over.slope_rad, std::asin(0.01 / kR), 1e-9);
  EXPECT_NEAR(FindWheelContact(ramp, 10.01, 0, 0, 10, kR).axle_z_m, top + kR, 1e-12);  // on the top
}

TEST(WheelContact, RidesOverAStepLowerThanTheAxleAndIsBlockedByOneAsHigh) {
  const double step = 0.05;
  const ProfileTerrain low_step({{0.0, 0.0}, {2.0, 0.0}, {2.0, step}});
  // The wheel's rim meets the step's edge at d = sqrt(r^2 - (r - h)^2) before it.
  const double d_touch = std::sqrt(kR * kR - (kR - step) * (kR - step));
  const WheelContact before = FindWheelContact(low_step, 2.0 - d_touch - 0.005, 0, 0, kR, kR);
  EXPECT_NEAR(before.axle_z_m, kR, 1e-12);
  const WheelContact on_edge = FindWheelContact(low_step, 2.0 - 0.05, 0, 0, kR, kR);
  EXPECT_NEAR(on_edge.axle_z_m, step + std::sqrt(kR * kR - 0.05 * 0.05), 1e-9);
  EXPECT_NEAR(on_edge.slope_rad, std::asin(0.05 / kR), 1e-9);  // climbing on the edge
  EXPECT_FALSE(on_edge.blocked_ahead);
  // A face as high as the axle: blocked once it is within r ahead, not before.
  const ProfileTerrain wall({{0.0, 0.0}, {3.0, 0.0}, {3.0, 0.5}});
  EXPECT_FALSE(FindWheelContact(wall, 3.0 - kR - 0.001, 0, 0, kR, kR).blocked_ahead);
  const WheelContact against = FindWheelContact(wall, 3.0 - kR + 0.001, 0, 0, kR, kR);
  EXPECT_TRUE(against.blocked_ahead);
  EXPECT_FALSE(against.blocked_behind);
  EXPECT_NEAR(against.face_top_m, 0.5, 1e-12);
  // Heading away from it, the same face is behind.
  EXPECT_TRUE(FindWheelContact(wall, 3.0 - kR + 0.001, 0, M_PI, kR, kR).blocked_behind);
}

struct Drive {
  std::vector<std::pair<SimEvent, std::string>> events;
  bool crashed = false;
  std::string crash_reason;
  double x = 0, z = 0, max_pitch = 0;
};

// Rolls from (x0, z0) at `speed` (reached in 1 s) for `duration` or until a crash.
Drive RollAt(const Terrain& terrain, double x0, double z0, double speed, double duration,
             double pitch_kick_rad = 0) {
  InitialState init;
  init.p_WA = Vec3<double>(x0, 0, z0);
  Simulator sim(DefaultRobot(), terrain, init);
  if (pitch_kick_rad != 0) sim.AddPitch(pitch_kick_rad);
  Drive d;
  while (sim.time_s() < duration && !sim.crashed()) {
    Reference ref;
    ref.locomotion = Locomotion::kWheel;
    ref.forward_speed_mps = speed * std::min(1.0, sim.time_s());
    const SimEvent e = sim.Step(ref);
    if (e != SimEvent::kNone) d.events.emplace_back(e, sim.event_reason());
    if (!sim.airborne()) d.max_pitch = std::max(d.max_pitch, std::abs(sim.Pitch()));
  }
  d.crashed = sim.crashed();
  d.crash_reason = sim.crash_reason();
  std::printf("after %.2f s at x %.3f m, z %.3f m, max pitch %.1f deg%s%s\n", sim.time_s(), sim.CentrePosition_W()[0],
              sim.CentrePosition_W()[2], d.max_pitch / kDeg, d.crashed ? ", crashed: " : "", d.crash_reason.c_str());
  for (const auto& [ev, why] : d.events) std::printf("  event %d: %s\n", static_cast<int>(ev), why.c_str());
  d.x = sim.CentrePosition_W()[0];
  d.z = sim.CentrePosition_W()[2];
  return d;
}

bool Has(const Drive& d, SimEvent e) {
  for (const auto& [ev, why] : d.events) {
    if (ev == e) return true;
  }
  return false;
}

std::string Events(const Drive& d) {
  std::string s;
  for (const auto& [ev, why] : d.events) s += "\n  " + std::to_string(static_cast<int>(ev)) + " " + why;
  return s;
}

// The cliff scenario's platform (0.5 m, edge at x 6) rolled off at 0.6 m/s: the wheel
// leaves the lip, falls 0.5 m and lands at about sqrt(2 g h) > 1 m/s: a crash.
TEST(SimulatorContact, RollingOffACliffFallsAndCrashesWithTheFallHeight) {
  const ProfileTerrain cliff({{1.0, 0.0}, {1.0 + 0.5 / std::tan(10 * kDeg), 0.5}, {6.0, 0.5}, {6.0, 0.0}});
  const Drive d = RollAt(cliff, 4.5, 0.5, 0.6, 10);
  ASSERT_TRUE(d.crashed) << Events(d);
  EXPECT_TRUE(Has(d, SimEvent::kLeftGround)) << Events(d);
  double height = 0, x_edge = 0, y_edge = 0, v = 0;
  ASSERT_EQ(std::sscanf(d.crash_reason.c_str(), "fell %lf m off an edge at (%lf, %lf): touch-down %lf m/s", &height,
                        &x_edge, &y_edge, &v),
            4)
      << d.crash_reason;
  EXPECT_NEAR(height, 0.5, 0.01) << d.crash_reason;
  EXPECT_NEAR(x_edge, 6.0, kR) << d.crash_reason;  // left the lip within a wheel radius of it
  // At least the free fall from the lip's height less r, at most from the whole height with the speed.
  EXPECT_GT(v, std::sqrt(2 * robot::kGravity * (0.5 - kR))) << d.crash_reason;
  EXPECT_LT(v, std::sqrt(0.6 * 0.6 + 2 * robot::kGravity * 0.5)) << d.crash_reason;
  EXPECT_GT(d.x, 6.0);
  EXPECT_NEAR(d.z, kR, 1e-6);  // on the low ground
}

// Off a 5 cm step at 0.3 m/s: the wheel rolls round the edge (v^2 / r = 0.64 m/s^2, far
// below g) onto the low ground and goes on.
TEST(SimulatorContact, ASlowRollOffASmallStepDropsAndGoesOn) {
  const ProfileTerrain step({{0.0, 0.05}, {2.0, 0.05}, {2.0, 0.0}});
  const Drive d = RollAt(step, 1.0, 0.05, 0.3, 12);
  EXPECT_FALSE(d.crashed) << d.crash_reason;
  EXPECT_FALSE(Has(d, SimEvent::kLeftGround)) << Events(d);
  EXPECT_GT(d.x, 4.0);
  EXPECT_NEAR(d.z, kR, 1e-9);
  EXPECT_LT(d.max_pitch, 45 * kDeg);
}

TEST(SimulatorContact, AWallBlocksTheWheels) {
  const ProfileTerrain wall({{0.0, 0.0}, {3.0, 0.0}, {3.0, 0.5}});
  const Drive d = RollAt(wall, 1.0, 0.0, 0.3, 15);
  ASSERT_TRUE(Has(d, SimEvent::kBlocked)) << Events(d);
  bool named = false;
  for (const auto& [ev, why] : d.events) named |= ev == SimEvent::kBlocked && why.find("blocked by a 0.50 m step at (3.00") == 0;
  EXPECT_TRUE(named) << Events(d);
  EXPECT_LT(d.x, 3.0 - kR + 1e-3);  // the rim against the face, not through it
  EXPECT_GT(d.x, 3.0 - kR - 0.05);
  EXPECT_NEAR(d.z, kR, 1e-9);
}

TEST(SimulatorContact, APushedOverRobotIsACrashWithItsPitch) {
  const ProfileTerrain flat = FlatTerrain();
  const Drive d = RollAt(flat, 0.0, 0.0, 0.0, 5, 1.5);
  ASSERT_TRUE(d.crashed) << Events(d);
  double pitch_deg = 0;
  ASSERT_EQ(std::sscanf(d.crash_reason.c_str(), "fell over: pitch %lf deg", &pitch_deg), 1) << d.crash_reason;
  EXPECT_GE(std::abs(pitch_deg), 90.0);  // the message gives whole degrees
  EXPECT_LT(std::abs(pitch_deg), 95.0);  // caught within a step or two of passing 90 degrees
}

// Standing on a 10 degree slope needs tan(10 deg) = 0.18 of friction at least: with mu
// 0.15 the wheels slip at the first step (the event names the wheel, the time, the force
// and the limit); with mu 0.25 they hold.
TEST(SimulatorGroundForces, StandingOnASlopeWithTooLittleFrictionSlips) {
  const double beta = 10 * kDeg;
  const ProfileTerrain slope({{-10.0, -10.0 * std::tan(beta)}, {10.0, 10.0 * std::tan(beta)}});
  for (double mu : {0.15, 0.25}) {
    robot::Robot r = DefaultRobot();
    r.wheels.friction_coefficient = mu;
    const dynamics::WheelParams<double> p = dynamics::WheelParamsFromRobot(r);
    InitialState init;
    init.pitch_rad = BalancePitch(p, beta, 0, 0);
    Simulator sim(r, slope, init);
    Reference ref;
    ref.locomotion = Locomotion::kWheel;
    ref.wheel_feed_forward.pitch_rad = BalancePitch(p, beta, 0, 0) - BalancePitch(p, 0, 0, 0);
    std::vector<std::pair<SimEvent, std::string>> events;
    while (sim.time_s() < 2) {
      const SimEvent e = sim.Step(ref);
      if (e != SimEvent::kNone) events.emplace_back(e, sim.event_reason());
    }
    const Vec2<double> need = sim.FrictionNeeded();
    std::printf("mu %.2f: friction needed %.3f, %.3f; %zu events%s%s\n", mu, need[0], need[1], events.size(),
                events.empty() ? "" : ", the first: ", events.empty() ? "" : events[0].second.c_str());
    EXPECT_FALSE(sim.crashed()) << sim.crash_reason();
    EXPECT_GT(need.minCoeff(), std::tan(beta) - 0.01);
    if (mu < std::tan(beta)) {
      ASSERT_EQ(events.size(), 1u);  // once: the slip goes on
      EXPECT_EQ(events[0].first, SimEvent::kWheelSlipped);
      double t = 0, mu_needed = 0, mu_file = 0;
      ASSERT_EQ(std::sscanf(events[0].second.c_str(), "wheel %*d slipped at %lf s at (%*f, %*f): it needs %*f N of "
                            "friction on %*f N of normal force, mu %lf, above wheels.friction_coefficient %lf",
                            &t, &mu_needed, &mu_file), 3)
          << events[0].second;
      EXPECT_LT(t, 0.05);  // at once, once the servos have taken the load
      EXPECT_GT(mu_needed, mu);
      EXPECT_DOUBLE_EQ(mu_file, mu);
    } else {
      EXPECT_TRUE(events.empty()) << events[0].second;
    }
  }
}

// A hard push on the body standing on flat ground: a pitch impulse of 0.6 N m s sets it
// turning so fast that the body's centripetal acceleration (M_b l delta_dot^2 more than
// M g) would need the ground to pull the wheels down (-169 N per wheel). The simulator
// reports kWheelLifted, a crash, at the first step, and holds the plant from then on.
TEST(SimulatorGroundForces, AMotionThatNeedsAGroundThatPullsIsACrashAndTheRunStops) {
  const ProfileTerrain flat = FlatTerrain();
  Simulator sim(DefaultRobot(), flat, InitialState{});
  Reference ref;
  ref.locomotion = Locomotion::kWheel;
  ASSERT_EQ(sim.Step(ref), SimEvent::kNone);
  sim.KickPitch(0.6);
  const SimEvent e = sim.Step(ref);
  std::printf("pushed: %s\n", sim.crash_reason().c_str());
  ASSERT_TRUE(sim.crashed());
  EXPECT_EQ(e, SimEvent::kWheelLifted);
  EXPECT_EQ(EventText(e, sim), "crash: " + sim.crash_reason());
  double t = 0, n = 0;
  ASSERT_EQ(std::sscanf(sim.crash_reason().c_str(), "wheel %*d lifted at %lf s at (%*f, %*f): its normal force would be %lf N",
                        &t, &n), 2) << sim.crash_reason();
  EXPECT_LE(t, 2 * sim.dt_s() + 1e-9);
  EXPECT_LE(n, 0.0);
  // Held: nothing integrates after it.
  const Vec3<double> at = sim.CentrePosition_W();
  const double pitch = sim.Pitch();
  EXPECT_EQ(sim.Step(ref), SimEvent::kNone);
  EXPECT_EQ(sim.CentrePosition_W(), at);
  EXPECT_EQ(sim.Pitch(), pitch);
}

// The hard slope ramp of docs/physics.md at the robot file's 400 Hz: up 10 degrees, the
// speed ramped 0 -> 0.6 m/s over 1 s from 0.5 s with the follower's feed-forward lean
// (39.7 deg asked, 35 deg the limit, a 21 deg step where the ramp starts). The controller
// keeps the wheels on the ground (no event, N above 5 N per wheel) and out of a limit
// cycle (after 0.6 s the wheel command moves less than 1 rad/s a step).
TEST(SimulatorGroundForces, TheHardSlopeRampKeepsContactWithoutALimitCycle) {
  robot::Robot r = DefaultRobot();
  r.sim.estimator_in_loop = 0;
  const dynamics::WheelParams<double> p = dynamics::WheelParamsFromRobot(r);
  const double beta = 10 * kDeg;
  const ProfileTerrain slope({{-100.0, -100.0 * std::tan(beta)}, {100.0, 100.0 * std::tan(beta)}});
  InitialState init;
  init.pitch_rad = BalancePitch(p, beta, 0, 0);
  Simulator sim(r, slope, init);
  double min_normal = 1e9, max_normal = -1e9, max_step = 0, max_mu = 0, last = 0;
  int events = 0;
  while (sim.time_s() < 2.5) {
    const double t = sim.time_s();
    const double accel = t > 0.5 && t < 1.5 ? 0.6 : 0.0;
    const double speed = 0.6 * std::clamp(t - 0.5, 0.0, 1.0);
    Reference ref;
    ref.locomotion = Locomotion::kWheel;
    ref.forward_speed_mps = speed;
    ref.wheel_feed_forward.pitch_rad = BalancePitch(p, beta, accel, speed) - BalancePitch(p, 0, 0, 0);
    if (sim.Step(ref) != SimEvent::kNone) ++events;
    const double u = sim.last_row().wheel_cmd_rad_s[0];
    min_normal = std::min(min_normal, sim.ground_forces().normal_n.minCoeff());
    max_normal = std::max(max_normal, sim.ground_forces().normal_n.maxCoeff());
    max_mu = std::max(max_mu, sim.FrictionNeeded().maxCoeff());
    if (t > 0.6) max_step = std::max(max_step, std::abs(u - last));  // after the start's transient
    last = u;
  }
  std::printf("hard ramp at %.0f Hz: N per wheel %.1f .. %.1f N, friction need up to %.2f, the wheel command moves up "
              "to %.2f rad/s a step, %d events, %.2f m/s at the end\n",
              r.sim.control_rate_hz, min_normal, max_normal, max_mu, max_step, events, sim.ForwardSpeed());
  EXPECT_EQ(events, 0) << sim.event_reason();
  EXPECT_GT(min_normal, 5.0);
  EXPECT_LT(max_mu, r.wheels.friction_coefficient);
  EXPECT_LT(max_step, 1.0);
  EXPECT_GT(sim.ForwardSpeed(), 0.5);
}

}  // namespace
}  // namespace capsule::control
