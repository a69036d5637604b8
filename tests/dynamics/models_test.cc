#include <gtest/gtest.h>

#include <cmath>

#include "capsule/dynamics/aerial_model.h"
#include "capsule/dynamics/integrator.h"
#include "capsule/dynamics/power.h"
#include "capsule/dynamics/rotor.h"
#include "capsule/dynamics/wheel_model.h"
#include "capsule/robot/robot_file.h"
#include "support/default_robot.h"

namespace capsule::dynamics {
namespace {

using AI = AerialIndex;
using WI = WheelIndex;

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

WheelState<double> WheelAt(double pitch, double speed, double yaw_rate, double pitch_rate) {
  WheelState<double> x = WheelState<double>::Zero();
  x[WI::kPitch] = pitch;
  x[WI::kSpeed] = speed;
  x[WI::kYawRate] = yaw_rate;
  x[WI::kPitchRate] = pitch_rate;
  return x;
}

// With the servos free (zero gain) and no friction the pendulum and the wheels exchange
// energy and conserve it, on flat ground and on a slope.
void ExpectWheelEnergyConserved(double slope_rad, double yaw_rate) {
  WheelParams<double> p = WheelParamsFromRobot(Robot());
  p.servo_gain_n_m_s = 0;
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
