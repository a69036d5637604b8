#include <gtest/gtest.h>

#include <cmath>
#include <iostream>

#include "capsule/dynamics/aerial_model.h"
#include "capsule/dynamics/integrator.h"
#include "capsule/dynamics/power.h"
#include "capsule/dynamics/rotor.h"
#include "capsule/dynamics/wheel_model.h"
#include "capsule/robot/robot_file.h"
#include "support/default_robot.h"
#include "support/wheel_state.h"

namespace capsule::dynamics {
namespace {

using AI = AerialIndex;
using WI = WheelIndex;
using test_support::WheelAt;

const robot::Robot& Robot() { return test_support::DefaultRobot(); }

TEST(AerialModel, HoverIsAnEquilibrium) {
  const AerialParams<double> p = AerialParamsFromRobot(Robot());
  const AerialState<double> x = HoverState(p, Vec3<double>(1, 2, 3), 0.7);
  AerialInput<double> u;
  const double u_hover = CommandForThrust(p.rotor, x[AI::kThrust], p.rotor.nominal_voltage_v);
  u << u_hover, u_hover, 0, 0;
  const AerialState<double> dx = AerialDerivative(p, x, u, p.rotor.nominal_voltage_v);
  EXPECT_LT(dx.cwiseAbs().maxCoeff(), 1e-12) << dx.transpose();
  // The accelerometer reads +g along z_B at hover.
  const Vec3<double> f = AerialSpecificForce_B(p, x);
  EXPECT_NEAR(f[2], p.gravity_mps2, 1e-12);
  // And it stays there over 10 s of RK4.
  AerialState<double> y = x;
  for (int k = 0; k < 4000; ++k) {
    y = Rk4Step(y, 0.0025, [&](const AerialState<double>& s) {
      return AerialDerivative(p, s, u, p.rotor.nominal_voltage_v);
    });
  }
  EXPECT_LT((y - x).cwiseAbs().maxCoeff(), 1e-9);
}

TEST(AerialModel, ThrustPushesUpAndTiltPushesForward) {
  const AerialParams<double> p = AerialParamsFromRobot(Robot());
  AerialState<double> x = HoverState(p, Vec3<double>::Zero());
  x[AI::kThrust] = x[AI::kThrust + 1] = p.mass_kg * p.gravity_mps2;  // 2 g of thrust
  AerialInput<double> u = AerialInput<double>::Zero();
  AerialState<double> dx = AerialDerivative(p, x, u, p.rotor.nominal_voltage_v);
  EXPECT_NEAR(dx[AI::kVelocity + 2], p.gravity_mps2, 1e-9);  // NOTES.md item 2: up, not down
  x[AI::kThrust] = x[AI::kThrust + 1] = p.mass_kg * p.gravity_mps2 / 2;
  x[AI::kTilt] = x[AI::kTilt + 1] = 0.2;
  dx = AerialDerivative(p, x, u, p.rotor.nominal_voltage_v);
  EXPECT_GT(dx[AI::kVelocity], 1.0);  // body-x force (NOTES.md item 4)
  // Equal forward tilt with the hub below the COM (H < 0) pitches the nose up (tau_y < 0).
  EXPECT_LT(dx[AI::kRate + 1], 0.0);
  // Differential thrust rolls towards the weaker rotor: rotor 1 (left) stronger -> tau_x > 0.
  x[AI::kTilt] = x[AI::kTilt + 1] = 0;
  x[AI::kThrust] += 1;
  dx = AerialDerivative(p, x, u, p.rotor.nominal_voltage_v);
  EXPECT_GT(dx[AI::kRate], 0.0);
}

// NOTES.md item 3: the paper calls R = Rz Ry Rx inertial-to-body but uses it body to
// inertial. A body pitched +0.3 rad (top forward) under thrust along z_B alone must
// accelerate towards +x_W, by R_WB F z_B / m - g z_W, and its accelerometer must read the
// specific force R_WB^T (a_W + g z_W). `rotation` is the matrix the check takes for body
// to world: R_WB passes, the printed reading R_WB^T fails both checks.
bool PitchedThrustChecksPass(const Mat3<double>& body_to_world) {
  AerialParams<double> p = AerialParamsFromRobot(Robot());
  p.linear_drag_n_s_m = 0;
  AerialState<double> x = HoverState(p, Vec3<double>::Zero());
  const double pitch = 0.3;
  x.segment<4>(AI::kQuaternion) = QuaternionFromYawPitchRoll(0, pitch, 0);
  const AerialInput<double> u(0.5, 0.5, 0, 0);
  const AerialState<double> dx = AerialDerivative(p, x, u, p.rotor.nominal_voltage_v);
  const Vec3<double> a_W = dx.segment<3>(AI::kVelocity);
  const double thrust = x[AI::kThrust] + x[AI::kThrust + 1];
  const Vec3<double> g_W(0, 0, p.gravity_mps2);
  const Vec3<double> expected_a_W = body_to_world * Vec3<double>(0, 0, thrust / p.mass_kg) - g_W;
  const bool accelerates_forward = a_W[0] > 0.1 && (a_W - expected_a_W).norm() < 1e-12;
  const Vec3<double> f_B = AerialSpecificForce_B(p, x);
  const bool accelerometer_reads_specific_force = (f_B - body_to_world.transpose() * (a_W + g_W)).norm() < 1e-12;
  return accelerates_forward && accelerometer_reads_specific_force;
}

TEST(AerialModel, PitchedForwardUnderBodyThrustAcceleratesTowardsPlusXErratum3) {
  const Mat3<double> R_WB = RotationFromQuaternion<double>(QuaternionFromYawPitchRoll(0, 0.3, 0));
  EXPECT_NEAR(R_WB(0, 2), std::sin(0.3), 1e-15);  // z_B leans towards +x_W
  EXPECT_TRUE(PitchedThrustChecksPass(R_WB));
  // Deliberate-bug check: the paper's printed reading (R maps inertial to body, so body to
  // world would be its transpose) fails the same checks.
  EXPECT_FALSE(PitchedThrustChecksPass(R_WB.transpose()));
}

TEST(AerialModel, UnforcedUndampedBodyConservesEnergy) {
  AerialParams<double> p = AerialParamsFromRobot(Robot());
  p.linear_drag_n_s_m = 0;
  AerialState<double> x = AerialState<double>::Zero();
  x.segment<3>(AI::kVelocity) = Vec3<double>(1.0, -0.5, 2.0);
  x.segment<4>(AI::kQuaternion) = QuaternionFromYawPitchRoll(0.3, -0.2, 0.5);
  x.segment<3>(AI::kRate) = Vec3<double>(3.0, -2.0, 1.0);  // tumbling: exercises w x J w
  const AerialInput<double> u = AerialInput<double>::Zero();
  p.rotor.max_thrust_n = 0;  // rotors off
  const double e0 = AerialMechanicalEnergy(p, x);
  for (int k = 0; k < 4000; ++k) {
    x = Rk4Step(x, 0.0025, [&](const AerialState<double>& s) { return AerialDerivative(p, s, u, 22.8); });
  }
  EXPECT_NEAR(AerialMechanicalEnergy(p, x), e0, 1e-6 * std::abs(e0) + 1e-9);
  EXPECT_NEAR(x.segment<4>(AI::kQuaternion).norm(), 1.0, 1e-6);
}

// With no gravity and the rotors off, a step of both tilt commands turns the assemblies
// one way and the body the other: the angular momentum about y stays zero, so the body
// pitches by -I_a (theta_1 + theta_2) / J_yy (the inertia ratio). The step (0.12 rad,
// 6 rad/s at first) stays inside the servo's rate limit: there the servo law is linear
// and h_y a linear invariant of RK4, kept to rounding (a step that reaches the rate limit
// keeps it to RK4's error at the clamp's kink, 2e-5 N m s for 0.3 rad at 2.5 ms).
TEST(AerialModel, TiltStepKeepsTheAngularMomentumTheBodyCounterRotates) {
  AerialParams<double> p = AerialParamsFromRobot(Robot());
  p.gravity_mps2 = 0;
  AerialState<double> x = AerialState<double>::Zero();
  x[AI::kQuaternion] = 1;
  const AerialInput<double> u(0, 0, 0.12, 0.12);  // rotors off, both tilts to 0.12 rad
  const double dt = 0.0025;
  auto h_y = [&](const AerialState<double>& s) {
    const Vec2<double> rate(ServoTiltRate(p, s[AI::kTilt], u[2]), ServoTiltRate(p, s[AI::kTilt + 1], u[3]));
    return AngularMomentum_B(p, s, rate)[1];
  };
  x = TiltRateImpulse(p, x, Vec2<double>::Zero(), u.segment<2>(AI::kTiltCommand));
  double max_h = std::abs(h_y(x));
  for (int k = 0; k < 400; ++k) {
    x = Rk4Step(x, dt, [&](const AerialState<double>& s) { return AerialDerivative(p, s, u, 22.8); });
    max_h = std::max(max_h, std::abs(h_y(x)));
  }
  const double tilt_sum = x[AI::kTilt] + x[AI::kTilt + 1];
  const double pitch = YawPitchRollFromQuaternion(x.segment<4>(AI::kQuaternion))[1];
  const double ratio = p.assembly_inertia_kg_m2 / p.inertia_kg_m2[1];
  std::cout << "tilt step 0.12 rad: body pitch " << pitch << " rad, -I_a sum(theta) / J_yy " << -ratio * tilt_sum
            << " rad, largest |h_y| " << max_h << " N m s\n";
  EXPECT_NEAR(tilt_sum, 0.24, 1e-9);                 // the assemblies got there
  EXPECT_LT(max_h, 1e-15);                           // of 7e-4 N m s in each assembly at first
  EXPECT_NEAR(pitch, -ratio * tilt_sum, 1e-10);      // counter-rotated by the inertia ratio
  EXPECT_LT(std::abs(x[AI::kRate + 1]), 1e-14);      // and at rest again
  EXPECT_GT(std::abs(pitch), 0.01);                  // 0.0006 x 0.24 / 0.0107 = 0.0135 rad
  // Deliberate-bug check: without the servo's impulse at the command step the body keeps
  // turning (the momentum the step gave the assemblies is never taken from it).
  AerialState<double> y = AerialState<double>::Zero();
  y[AI::kQuaternion] = 1;
  for (int k = 0; k < 400; ++k) {
    y = Rk4Step(y, dt, [&](const AerialState<double>& s) { return AerialDerivative(p, s, u, 22.8); });
  }
  EXPECT_GT(std::abs(y[AI::kRate + 1]), 0.1);
}

// With the thrust through the COM (D = H = c_x = 0) and no drag torque the rotors exert
// no torque, so through thrust and tilt changes that spin the propellers up and tilt them
// apart, the angular momentum in W, R_WB h_B, is kept: the gyroscopic and spin-up terms.
// Returns the largest |h_W(t) - h_W(0)| over 1.5 s at step dt; `model` is integrated, `p`
// measures the momentum.
double WorldMomentumDrift(const AerialParams<double>& p, const AerialParams<double>& model, double dt,
                          double* spin_momentum = nullptr) {
  AerialState<double> x = HoverState(p, Vec3<double>::Zero());
  x.segment<3>(AI::kRate) = Vec3<double>(0.4, -0.3, 0.8);
  x.segment<2>(AI::kThrust) = Vec2<double>(8.0, 9.0);
  x[AI::kTilt + 1] = -0.3;  // where its command starts: the servos stay inside their rate limit
  Vec2<double> rate = Vec2<double>::Zero();
  auto h_W = [&](const AerialState<double>& s, const Vec2<double>& r) {
    return Vec3<double>(RotationFromQuaternion<double>(s.segment<4>(AI::kQuaternion)) * AngularMomentum_B(p, s, r));
  };
  const Vec3<double> h0 = h_W(x, rate);
  double max_error = 0;
  if (spin_momentum) *spin_momentum = 0;
  const int steps = static_cast<int>(std::lround(1.5 / dt));
  for (int k = 0; k < steps; ++k) {
    const double t = k * dt;
    const AerialInput<double> u(t < 0.5 ? 0.6 : 0.3, t < 0.5 ? 0.3 : 0.7, 0.2 * std::sin(7 * t), -0.3 * std::cos(5 * t));
    x = TiltRateImpulse(model, x, rate, u.segment<2>(AI::kTiltCommand));
    x = Rk4Step(x, dt, [&](const AerialState<double>& s) { return AerialDerivative(model, s, u, 22.8); });
    for (int i = 0; i < 2; ++i) rate[i] = ServoTiltRate(p, x[AI::kTilt + i], u[AI::kTiltCommand + i]);
    max_error = std::max(max_error, (h_W(x, rate) - h0).norm());
    if (spin_momentum) {
      const Vec2<double> spin(RotorSpeed(p.rotor, x[AI::kThrust]), RotorSpeed(p.rotor, x[AI::kThrust + 1]));
      *spin_momentum = std::max(*spin_momentum, p.rotor.spin_inertia_kg_m2 * spin.maxCoeff());
    }
  }
  return max_error;
}

TEST(AerialModel, GyroscopicTermsKeepTheAngularMomentumInTheWorld) {
  AerialParams<double> p = AerialParamsFromRobot(Robot());
  p.gravity_mps2 = 0;
  p.rotor_spacing_m = p.rotor_height_m = p.com_offset_x_m = 0;
  p.rotor.drag_torque_coeff_m = 0;
  p.linear_drag_n_s_m = 0;
  double spin = 0;
  const double coarse = WorldMomentumDrift(p, p, 0.002, &spin), fine = WorldMomentumDrift(p, p, 0.001);
  std::cout << "spin momentum up to " << spin << " N m s; |h_W - h_W(0)| at most " << coarse << " (2 ms), " << fine
            << " N m s (1 ms)\n";
  EXPECT_GT(spin, 0.03);
  EXPECT_LT(fine, 1e-8);
  EXPECT_GT(coarse / fine, 12.0);  // the integrator's error: RK4, fourth order (16)
  // Deliberate-bug check: a model without the propellers' spin (I_p = 0) loses it.
  AerialParams<double> no_spin = p;
  no_spin.rotor.spin_inertia_kg_m2 = 0;
  const double wrong = WorldMomentumDrift(p, no_spin, 0.001);
  std::cout << "integrated without the spin terms: " << wrong << " N m s\n";
  EXPECT_GT(wrong, 1e-3);
}

// With the servos free (zero gain) and no friction the pendulum and the wheels exchange
// energy and conserve it, on flat ground and on a slope.
void ExpectWheelEnergyConserved(double slope_rad, double yaw_rate) {
  WheelParams<double> p = WheelParamsFromRobot(Robot());
  p.servo_gain_n_m_s = 0;
  p.servo_speed_limit_rad_s = 1e6;  // free servos: no back-EMF braking from the torque-speed curve
  p.rolling_resistance = 0;
  p.yaw_damping_n_m_s = 0;
  WheelEnvironment<double> env;
  env.slope_rad = slope_rad;
  WheelState<double> x = WheelAt(0.3, 0.4, yaw_rate, -1.0);
  const WheelInput<double> u = WheelInput<double>::Zero();
  const double r = p.wheel_radius_m;
  auto height = [&](const WheelState<double>& s) {
    return std::hypot(s[WI::kX], s[WI::kY]) * (s[WI::kX] >= 0 ? 1 : -1) * std::tan(slope_rad) +
           r / std::cos(slope_rad);
  };
  const double e0 = WheelMechanicalEnergy(p, x, slope_rad, height(x));
  double max_error = 0;
  for (int k = 0; k < 2000; ++k) {  // 1 s: the pendulum falls and swings through the floor
    x = Rk4Step(x, 0.0005, [&](const WheelState<double>& s) { return WheelDerivative(p, s, u, env); });
    max_error = std::max(max_error, std::abs(WheelMechanicalEnergy(p, x, slope_rad, height(x)) - e0));
  }
  EXPECT_LT(max_error, 1e-7) << "slope " << slope_rad;
  EXPECT_GT(std::abs(x[WI::kPitch] - 0.3), 0.3);  // it really moved
}

TEST(WheelModel, UnforcedUndampedConservesEnergyOnFlatGroundWithYaw) {
  ExpectWheelEnergyConserved(0.0, 0.8);
}

TEST(WheelModel, UnforcedUndampedConservesEnergyOnSlope) {
  ExpectWheelEnergyConserved(10 * M_PI / 180, 0.0);
}

TEST(WheelModel, HoldsASlopeAtTheLeanTheHeaderPredicts) {
  const WheelParams<double> p = WheelParamsFromRobot(Robot());
  const double beta = 10 * M_PI / 180;
  // At rest: tau_sum = M g r sin(beta) and sin(delta) = tau_sum / (M_b g l).
  const double tau = p.total_mass_kg * p.gravity_mps2 * p.wheel_radius_m * std::sin(beta);
  const double lean = std::asin(tau / (p.body_mass_kg * p.gravity_mps2 * p.body_com_distance_m));
  EXPECT_GT(lean, 0.0);
  WheelState<double> x = WheelAt(lean, 0, 0, 0);
  WheelEnvironment<double> env;
  env.slope_rad = beta;
  WheelParams<double> no_friction = p;
  no_friction.rolling_resistance = 0;
  // Servo commands that produce tau / 2 each at zero relative speed.
  WheelInput<double> u;
  u.setConstant(tau / 2 / p.servo_gain_n_m_s);
  const WheelState<double> dx = WheelDerivative(no_friction, x, u, env);
  EXPECT_NEAR(dx[WI::kSpeed], 0, 1e-12);
  EXPECT_NEAR(dx[WI::kPitchRate], 0, 1e-12);
  EXPECT_NEAR(lean * 180 / M_PI, 24.0, 1.5);  // robot file: about 24 degrees on 10 degrees
}

TEST(WheelModel, BodyAndWheelsAddUpToTheRobot) {
  const WheelParams<double> p = WheelParamsFromRobot(Robot());
  const auto& r = Robot();
  EXPECT_NEAR(p.body_mass_kg + 2 * r.wheels.mass_kg, r.body.mass_kg, 1e-12);
  // Whole COM above the axle: M_b l = M h.
  EXPECT_NEAR(p.body_mass_kg * p.body_com_distance_m, r.body.mass_kg * -r.geometry.rotor_height_m, 1e-12);
  EXPECT_GT(p.body_pitch_inertia_kg_m2, 0.0);
}

TEST(Rotor, CommandForThrustInvertsTheCurve) {
  const RotorParams<double> p = RotorParamsFromRobot(Robot());
  for (double u = 0; u <= 1.0; u += 0.05) {
    for (double v : {21.0, 22.8, 25.2}) {
      const double f = SteadyThrust(p, u, v);
      EXPECT_NEAR(CommandForThrust(p, f, v), u, 1e-9);
    }
  }
  EXPECT_DOUBLE_EQ(CommandForThrust(p, 1e6, 22.8), 1.0);
  EXPECT_DOUBLE_EQ(CommandForThrust(p, -1, 22.8), 0.0);
}

TEST(Rotor, MomentumTheoryPower) {
  const RotorParams<double> p = RotorParamsFromRobot(Robot());
  const double f = 8.0;
  const double v_h = std::sqrt(f / (2 * p.air_density_kg_m3 * p.disc_area_m2));
  const double hover = RotorElectricalPower(p, f, 0.0);
  EXPECT_NEAR(hover, f * v_h / (p.figure_of_merit * p.motor_esc_efficiency), 1e-9);
  // Climbing costs more, by at least the work against the thrust: dP >= F v_c / (FM eta) / 2.
  EXPECT_GT(RotorElectricalPower(p, f, 2.0), hover + f * 1.0 / (p.figure_of_merit * p.motor_esc_efficiency));
  EXPECT_LT(RotorElectricalPower(p, f, -1.0), hover);
  EXPECT_GT(RotorElectricalPower(p, f, -100.0), 0.5 * hover);  // vortex-ring floor
  EXPECT_DOUBLE_EQ(RotorElectricalPower(p, 0.0, 0.0), 0.0);
}

}  // namespace
}  // namespace capsule::dynamics
