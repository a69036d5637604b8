// The aerial fit on logs simulated here with the dynamics model (known parameters, ICM20608-
// like gyro/accelerometer noise and bias at 400 Hz, one sample of sensor delay), flown by a
// small attitude/altitude controller with excitation.
#include "capsule/sysid/aerial_fit.h"

#include <gtest/gtest.h>

#include <cmath>
#include <iostream>

#include "capsule/robot/robot_file.h"
#include "fit_check.h"
#include "simulated_log.h"

namespace capsule::sysid {
namespace {

using testing::SimOptions;
using testing::Simulate;
using testing::RigidBody;
using testing::Truth;

using testing::Param;

TEST(AerialFit, RecoversThrustInertiaAndDragTorqueFromASimulatedLog) {
  const robot::Robot prior = RigidBody(robot::LoadRobot(""));
  const robot::Robot truth = Truth();
  const LogSeries log = Simulate(truth, {});
  const AerialFitResult fit = FitAerial(log, prior);
  ASSERT_EQ(fit.status, FitStatus::kConverged) << fit.summary;
  testing::ExpectTruthInside3Sigma(fit, truth);
  EXPECT_NEAR(fit.gyro_delay_s, 1 / 400.0, 1e-9);
  EXPECT_NEAR(fit.accel_delay_s, 1 / 400.0, 1e-9);
  const auto& fmax = Param(fit, "rotors.max_thrust_n");
  testing::ExpectWithin(fit, truth, "rotors.max_thrust_n", 0.02);
  for (int a : {0, 2}) testing::ExpectWithin(fit, truth, "body.inertia_kg_m2[" + std::to_string(a) + "]", 0.05);
  testing::ExpectWithin(fit, truth, "geometry.rotor_height_m", 0.1);
  testing::ExpectWithin(fit, truth, "rotors.drag_torque_coeff_m", 0.05);
  testing::ExpectWithin(fit, truth, "rotors.time_constant_s", 0.05);
  // The fitted robot file carries the estimates.
  EXPECT_NEAR(fit.fitted.rotors.max_thrust_n, fmax.estimate, 1e-12);
  EXPECT_NO_THROW(robot::Validate(fit.fitted, "fitted"));
  // The fitted model predicts a second, held-out log better than the prior.
  SimOptions other;
  other.seed = 7;
  other.duration_s = 20.0;
  testing::ExpectHeldOutPredictedBetter(Simulate(truth, other), prior, fit.fitted);
}

// The bi-copter with rotor drag (dynamics/aerial_model.h, the model the fit's
// RotorDragWrench_B has; c_rd 0.2 N s/m and c_rm 0.01 N m s/m per rotor at full speed) and
// the ICM20608-like IMU, the attitude and velocity logged with the IMU's sample: with
// fit_rotor_drag the inertia comes out within 5 % and both rotor-drag coefficients within
// 10 %, every truth inside 3 sigma. The fit without the terms is printed for comparison.
TEST(AerialFit, FitsRotorDragOfASimulatedBicopter) {
  const robot::Robot prior = RigidBody(robot::LoadRobot(""));
  robot::Robot truth = Truth();
  truth.rotors.rotor_drag_n_s_m = 0.2;
  truth.rotors.rotor_drag_moment_n_s = 0.01;
  SimOptions o;
  o.duration_s = 30.0;
  o.navigation_with_imu = true;
  const LogSeries log = Simulate(truth, o);
  const AerialFitResult fit = testing::ExpectRotorDragRecovered(log, prior, truth);
  if (fit.status != FitStatus::kConverged) return;
  EXPECT_NO_THROW(robot::Validate(fit.fitted, "fitted"));
}

// Hovering without excitation: one operating point cannot separate F_max from the curve's
// shape k, and the parameters it does not excite are reported as such, not as numbers.
TEST(AerialFit, ReportsUnexcitedParametersAsNotIdentifiable) {
  const robot::Robot prior = RigidBody(robot::LoadRobot(""));
  SimOptions hover;
  hover.excitation = 0.0;
  hover.duration_s = 15.0;
  const AerialFitResult fit = FitAerial(Simulate(Truth(), hover), prior);
  std::size_t not_identifiable = 0;
  for (const auto& p : fit.parameters) {
    if (!p.identifiable) {
      ++not_identifiable;
      EXPECT_EQ(p.estimate, p.prior) << p.key;
      EXPECT_EQ(p.sigma, 0.0) << p.key;
      EXPECT_EQ(robot::GetParameter(fit.fitted, p.key), p.prior) << p.key;
    }
  }
  EXPECT_GE(not_identifiable, 1u) << fit.summary;
  EXPECT_FALSE(Param(fit, "rotors.max_thrust_n").identifiable && Param(fit, "rotors.thrust_curve_quadratic").identifiable);
}

// A known payload change (0.3 kg picked up half way) makes the mass identifiable: the same
// thrust accelerates 1.8 kg, then 2.1 kg. The prior mass is 11 % low.
TEST(AerialFit, EstimatesTheMassFromAKnownPayloadChange) {
  robot::Robot prior = RigidBody(robot::LoadRobot(""));
  prior.body.mass_kg = 1.6;
  const robot::Robot truth = Truth();
  SimOptions o;
  o.duration_s = 30.0;
  o.payload_t_s = 15.0;
  o.payload_kg = 0.3;
  AerialFitOptions fo;
  fo.payload_changes = {{15.0, 0.3}};
  const AerialFitResult fit = FitAerial(Simulate(truth, o), prior, fo);
  ASSERT_EQ(fit.status, FitStatus::kConverged) << fit.summary;
  testing::ExpectTruthInside3Sigma(fit, truth);
  testing::ExpectWithin(fit, truth, "body.mass_kg", 0.02);
  testing::ExpectWithin(fit, truth, "rotors.max_thrust_n", 0.02);
  EXPECT_NEAR(fit.fitted.body.mass_kg, Param(fit, "body.mass_kg").estimate, 1e-12);
  // Without the change the mass is given, and not in the list.
  const AerialFitResult given = FitAerial(Simulate(truth, {5.0}), prior);
  ASSERT_EQ(given.status, FitStatus::kConverged) << given.summary;
  EXPECT_THROW(Param(given, "body.mass_kg"), std::out_of_range);
  // A change that leaves no mass is refused.
  fo.payload_changes = {{1.0, -2.0}};
  EXPECT_THROW(FitAerial(Simulate(truth, {2.0}), prior, fo), std::invalid_argument);
}

// The land detector is one vote among the data's: a flight whose mode column says wheel
// throughout is still found in the air (the thrust carries it, the accelerometer agrees);
// with the rotors idle it is not.
TEST(AerialFit, NeedsTimeInTheAirAsTheDataShowIt) {
  SimOptions o;
  o.duration_s = 4.0;
  LogSeries log = Simulate(Truth(), o);
  log.mode.values.setConstant(static_cast<double>(formats::Mode::kWheel));
  const AerialFitResult flown = FitAerial(log, RigidBody(robot::LoadRobot("")));
  EXPECT_NE(flown.status, FitStatus::kNotEnoughData) << flown.summary;
  EXPECT_GT(flown.phases.seconds[static_cast<int>(FlightPhase::kAir)], 3.9) << flown.phases.Summary();
  log.motor_cmd.values.setZero();
  const AerialFitResult idle = FitAerial(log, RigidBody(robot::LoadRobot("")));
  EXPECT_EQ(idle.status, FitStatus::kNotEnoughData);
  EXPECT_NEAR(idle.phases.seconds[static_cast<int>(FlightPhase::kGround)], 4.0, 0.01) << idle.phases.Summary();
}

TEST(AerialFit, SaysWhatIsMissing) {
  LogSeries log;
  log.source = "empty.csv";
  EXPECT_THROW(FitAerial(log, RigidBody(robot::LoadRobot(""))), std::invalid_argument);
}

}  // namespace
}  // namespace capsule::sysid
