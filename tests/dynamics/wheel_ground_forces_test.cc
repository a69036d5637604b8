// The ground's force on each wheel (wheel_ground_forces.h) against the laws it must obey
// along trajectories of the wheel model: Newton's law for the whole robot with the COM's
// acceleration from finite differences of its position, Euler's equation about the
// vertical, the roll balance of a steady turn; and a state that needs a ground that pulls.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <vector>

#include "capsule/dynamics/integrator.h"
#include "capsule/dynamics/wheel_ground_forces.h"
#include "capsule/dynamics/wheel_model.h"
#include "support/default_robot.h"
#include "support/units.h"
#include "support/wheel_state.h"

namespace capsule::dynamics {
namespace {

using I = WheelIndex;
using test_support::kDeg;
using test_support::WheelAt;

const WheelParams<double> Params() { return WheelParamsFromRobot(test_support::DefaultRobot()); }

// The whole robot's COM in W on a plane rising along x_W at beta through the origin,
// heading yaw: the axle at r from the plane, the body's COM at l (sin delta', cos delta')
// from it in the heading's vertical plane, the wheels' on the axle.
Vec3<double> Com_W(const WheelParams<double>& p, const WheelState<double>& x, double beta_plane) {
  const double pitch = x[I::kPitch] + p.body_com_angle_rad;
  const double lever = p.body_mass_kg * p.body_com_distance_m / p.total_mass_kg;
  const Vec3<double> heading(std::cos(x[I::kYaw]), std::sin(x[I::kYaw]), 0);
  const Vec3<double> axle(x[I::kX], x[I::kY], x[I::kX] * std::tan(beta_plane) + p.wheel_radius_m / std::cos(beta_plane));
  return axle + lever * (std::sin(pitch) * heading + std::cos(pitch) * Vec3<double>::UnitZ());
}

// A trajectory of the wheel model at step h: states x_0 .. x_n.
std::vector<WheelState<double>> Integrate(const WheelParams<double>& p, WheelState<double> x, const WheelInput<double>& u,
                                          const WheelEnvironment<double>& env, double h, int n) {
  std::vector<WheelState<double>> xs{x};
  for (int k = 0; k < n; ++k) {
    x = Rk4Step(x, h, [&](const WheelState<double>& s) { return WheelDerivative(p, s, u, env); });
    xs.push_back(x);
  }
  return xs;
}

TEST(WheelGroundForces, AtRestOnFlatGroundEachWheelCarriesHalfTheWeight) {
  const WheelParams<double> p = Params();
  const WheelState<double> x = WheelAt(WheelBalancePitch(p), 0, 0, 0);
  const WheelGroundForces<double> f = GroundForces(p, x, WheelInput<double>(0, 0), WheelEnvironment<double>{});
  for (int i = 0; i < 2; ++i) {
    EXPECT_NEAR(f.normal_n[i], p.total_mass_kg * p.gravity_mps2 / 2, 1e-12);
    EXPECT_NEAR(f.traction_n[i], 0, 1e-12);
    EXPECT_NEAR(f.lateral_n[i], 0, 1e-12);
  }
}

// Straight up a 10 degree slope (no turn: the model's neglected terms vanish), the body
// swinging, the servos driving and the rotors pushing: the ground's total force plus
// gravity and thrust equals M times the COM's acceleration from second differences.
TEST(WheelGroundForces, NewtonsLawHoldsAlongATrajectoryOnASlope) {
  const WheelParams<double> p = Params();
  WheelEnvironment<double> env;
  env.slope_rad = 10 * kDeg;
  env.thrust_n = Vec2<double>(3.0, 2.0);
  const WheelState<double> x0 = WheelAt(0.3, 0.4, 0, 0.8);
  const WheelInput<double> u(2.5, 2.5);
  const double h = 5e-5;
  const auto xs = Integrate(p, x0, u, env, h, 4000);
  const double beta = env.slope_rad;
  const Vec3<double> t(std::cos(beta), 0, std::sin(beta)), n(-std::sin(beta), 0, std::cos(beta));
  double worst = 0, range = 0;
  for (int k = 200; k < 4000; k += 200) {
    const Vec3<double> a = (Com_W(p, xs[k + 1], beta) - 2 * Com_W(p, xs[k], beta) + Com_W(p, xs[k - 1], beta)) / (h * h);
    const WheelGroundForces<double> f = GroundForces(p, xs[k], u, env);
    Vec3<double> thrust = Vec3<double>::Zero();
    Vec2<double> thrust_normal;
    for (int i = 0; i < 2; ++i) {
      const double from_vertical = xs[k][I::kPitch] + xs[k][I::kServo + i];
      const Vec3<double> thrust_i = env.thrust_n[i] * Vec3<double>(std::sin(from_vertical), 0, std::cos(from_vertical));
      thrust += thrust_i;
      thrust_normal[i] = thrust_i.dot(n);
    }
    const Vec3<double> ground = (f.normal_n.sum()) * n + (f.traction_n.sum()) * t;
    const Vec3<double> residual =
        ground + thrust - p.total_mass_kg * p.gravity_mps2 * Vec3<double>::UnitZ() - p.total_mass_kg * a;
    worst = std::max(worst, residual.norm());
    range = std::max(range, (p.total_mass_kg * a).norm());
    EXPECT_NEAR(f.lateral_n.sum(), 0, 1e-12);
    // Roll balance without a turn: each rotor unloads its own wheel.
    EXPECT_NEAR(f.normal_n[0] - f.normal_n[1], -(thrust_normal[0] - thrust_normal[1]), 1e-9) << k;
  }
  std::printf("M a_G up to %.3f N: Newton residual %.3g N\n", range, worst);
  EXPECT_GT(range, 1.0);     // the COM does accelerate
  EXPECT_LT(worst, 2e-5);    // N; the differences' h^2 error (3.5e-6 measured; 1.4e-5 at h = 1e-4 s)
}

// Turning on flat ground (the wheels driven apart): about the vertical, the traction's
// moment and the tyre scrub turn the whole robot, d/2 (F_t,2 - F_t,1) - c_psi psi_dot =
// J_zz psi_ddot, psi_ddot from differences of the yaw rate; across the heading the
// ground's lateral force turns the axle's path, L = M a_lat, a_lat from second differences
// of the axle's position.
TEST(WheelGroundForces, EulersEquationAboutTheVerticalAndTheTurnsLateralForceHold) {
  const WheelParams<double> p = Params();
  const double j_zz = test_support::DefaultRobot().body.inertia_kg_m2[2];
  const WheelState<double> x0 = WheelAt(0.05, 0.5, 0.3, 0);
  const WheelInput<double> u(2.0, 4.5);
  // The servo's speed loop turns the yaw rate with a 7 ms time constant: a short step.
  const double h = 1e-5;
  const WheelEnvironment<double> env;
  const auto xs = Integrate(p, x0, u, env, h, 30000);
  double worst_yaw = 0, worst_lateral = 0, moment_range = 0;
  for (int k = 1000; k < 30000; k += 1000) {
    const WheelGroundForces<double> f = GroundForces(p, xs[k], u, env);
    const double yaw_accel = (xs[k + 1][I::kYawRate] - xs[k - 1][I::kYawRate]) / (2 * h);
    const double moment = p.track_m / 2 * (f.traction_n[1] - f.traction_n[0]) - p.yaw_damping_n_m_s * xs[k][I::kYawRate];
    worst_yaw = std::max(worst_yaw, std::abs(moment - j_zz * yaw_accel));
    moment_range = std::max(moment_range, std::abs(moment));
    const Vec2<double> a = (xs[k + 1].head<2>() - 2 * xs[k].head<2>() + xs[k - 1].head<2>()) / (h * h);
    const Vec2<double> left(-std::sin(xs[k][I::kYaw]), std::cos(xs[k][I::kYaw]));
    worst_lateral = std::max(worst_lateral, std::abs(f.lateral_n.sum() - p.total_mass_kg * a.dot(left)));
  }
  std::printf("yaw moment up to %.3f N m: Euler residual %.3g N m, lateral residual %.3g N\n", moment_range, worst_yaw,
              worst_lateral);
  EXPECT_GT(moment_range, 0.01);
  EXPECT_LT(worst_yaw, 1e-6);      // N m; the differences' h^2 error (1.5e-7 measured, 100 x that at h = 1e-4 s)
  EXPECT_LT(worst_lateral, 1e-5);  // N
}

// A steady left turn loads the outer (right, 2) wheel: the roll balance about the heading
// d/2 (N_1 - N_2) = -h L - 2 I_w (v / r) psi_dot with L = M v psi_dot, h the COM's height.
TEST(WheelGroundForces, ASteadyLeftTurnLoadsTheOuterWheel) {
  const WheelParams<double> p = Params();
  const WheelState<double> x = WheelAt(WheelBalancePitch(p), 0.5, 1.0, 0);
  const WheelState<double> x_dot = WheelState<double>::Zero();  // steady
  const WheelGroundForces<double> f = GroundForces(p, x, x_dot, Vec2<double>(0, 0), WheelEnvironment<double>{});
  const double lateral = p.total_mass_kg * 0.5 * 1.0;
  const double com_height = p.wheel_radius_m + p.body_mass_kg * p.body_com_distance_m / p.total_mass_kg;
  const double expected = -(com_height * lateral + 2 * p.wheel_inertia_kg_m2 * 0.5 / p.wheel_radius_m * 1.0) /
                          (p.track_m / 2);
  EXPECT_NEAR(f.normal_n[0] - f.normal_n[1], expected, 1e-12);
  EXPECT_LT(f.normal_n[0], f.normal_n[1]);
  EXPECT_NEAR(f.normal_n.sum(), p.total_mass_kg * p.gravity_mps2, 1e-12);
  EXPECT_NEAR(f.lateral_n.sum(), lateral, 1e-12);
  EXPECT_NEAR(f.lateral_n[0] / f.normal_n[0], f.lateral_n[1] / f.normal_n[1], 1e-12);  // shared by load
  // No servo torque: each wheel's traction is half the rolling resistance, backwards.
  const double rolling = p.rolling_resistance * p.total_mass_kg * p.gravity_mps2 * std::tanh(0.5 / 0.01);
  EXPECT_NEAR(f.traction_n[0], -rolling / 2, 1e-12);
  const Vec2<double> mu = FrictionNeeded(f);
  for (int i = 0; i < 2; ++i) EXPECT_NEAR(mu[i], std::hypot(rolling / 2, f.lateral_n[i]) / f.normal_n[i], 1e-12);
}

// Both servos braking at their torque limit with the body leaning 35 degrees up a 10
// degree slope: the body's reaction throws it forward and down faster than gravity, and
// the model's motion needs the ground to pull the wheels down (N < 0), which a real
// ground cannot: the wheels lift.
TEST(WheelGroundForces, HardBrakingOnTheSlopeNeedsAGroundThatPulls) {
  const WheelParams<double> p = Params();
  WheelEnvironment<double> env;
  env.slope_rad = 10 * kDeg;
  const WheelState<double> x = WheelAt(35 * kDeg, 0.5, 0, 0);
  const WheelInput<double> u(-p.servo_speed_limit_rad_s, -p.servo_speed_limit_rad_s);
  ASSERT_NEAR(ServoTorque(p, x, u)[0], -p.servo_torque_limit_n_m, 1e-12);
  const WheelGroundForces<double> f = GroundForces(p, x, u, env);
  EXPECT_LT(f.normal_n[0], 0.0);
  EXPECT_LT(f.normal_n[1], 0.0);
  EXPECT_TRUE(std::isinf(FrictionNeeded(f)[0]));
  // The same state with the servos idle (no torque) needs no pull.
  const WheelInput<double> idle = ServoRelativeSpeed(p, x);
  EXPECT_GT(GroundForces(p, x, idle, env).normal_n.minCoeff(), 0.0);
}

}  // namespace
}  // namespace capsule::dynamics
