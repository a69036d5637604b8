// The aerial fit on logs simulated here with the dynamics model (known parameters, ICM20608-
// like gyro/accelerometer noise and bias at 400 Hz, one sample of sensor delay), flown by a
// small attitude/altitude controller with excitation.
#include "capsule/sysid/aerial_fit.h"

#include <gtest/gtest.h>

#include <cmath>

#include "capsule/robot/robot_file.h"
#include "simulated_log.h"

namespace capsule::sysid {
namespace {

using testing::SimOptions;
using testing::Simulate;
using testing::Truth;

const FitParameter& Param(const AerialFitResult& r, const std::string& key) {
  for (const auto& p : r.parameters) {
    if (p.key == key) return p;
  }
  throw std::out_of_range(key);
}

TEST(AerialFit, RecoversThrustInertiaAndDragTorqueFromASimulatedLog) {
  const robot::Robot prior = robot::LoadRobot("");
  const robot::Robot truth = Truth();
  const LogSeries log = Simulate(truth, {});
  const AerialFitResult fit = FitAerial(log, prior);
  ASSERT_EQ(fit.status, FitStatus::kConverged) << fit.summary;
  std::cout << fit.summary << "\n";
  // Every identifiable parameter: the true value inside the reported 3-sigma.
  for (const auto& p : fit.parameters) {
    const double truth_value = robot::GetParameter(truth, p.key);
    std::cout << p.key << " prior " << p.prior << " estimate " << p.estimate << " sigma " << p.sigma << " true "
              << truth_value << (p.identifiable ? "" : " (not identifiable)") << "\n";
    if (p.identifiable) {
      EXPECT_LE(std::abs(p.estimate - truth_value), 3 * p.sigma + 1e-9) << p.key;
    }
  }
  EXPECT_NEAR(fit.gyro_delay_s, 1 / 400.0, 1e-9);
  EXPECT_NEAR(fit.accel_delay_s, 1 / 400.0, 1e-9);
  const auto& fmax = Param(fit, "rotors.max_thrust_n");
  ASSERT_TRUE(fmax.identifiable);
  EXPECT_NEAR(fmax.estimate, truth.rotors.max_thrust_n, 0.02 * truth.rotors.max_thrust_n);
  EXPECT_NEAR(fmax.estimate, truth.rotors.max_thrust_n, 3 * fmax.sigma);
  for (int a : {0, 2}) {
    const auto& j = Param(fit, "body.inertia_kg_m2[" + std::to_string(a) + "]");
    ASSERT_TRUE(j.identifiable) << j.key;
    EXPECT_NEAR(j.estimate, truth.body.inertia_kg_m2[a], 0.05 * truth.body.inertia_kg_m2[a]) << j.key;
    EXPECT_NEAR(j.estimate, truth.body.inertia_kg_m2[a], 3 * j.sigma) << j.key;
  }
  const auto& h = Param(fit, "geometry.rotor_height_m");
  ASSERT_TRUE(h.identifiable);
  EXPECT_NEAR(h.estimate, truth.geometry.rotor_height_m, 0.1 * std::abs(truth.geometry.rotor_height_m));
  EXPECT_NEAR(Param(fit, "rotors.drag_torque_coeff_m").estimate, truth.rotors.drag_torque_coeff_m,
              0.05 * truth.rotors.drag_torque_coeff_m);
  EXPECT_NEAR(Param(fit, "rotors.time_constant_s").estimate, truth.rotors.time_constant_s,
              0.05 * truth.rotors.time_constant_s);
  // The fitted robot file carries the estimates.
  EXPECT_NEAR(fit.fitted.rotors.max_thrust_n, fmax.estimate, 1e-12);
  EXPECT_NO_THROW(robot::Validate(fit.fitted, "fitted"));
  // The fitted model predicts a second, held-out log better than the prior.
  SimOptions other;
  other.seed = 7;
  other.duration_s = 20.0;
  const LogSeries held_out = Simulate(truth, other);
  const PredictionError before = EvaluateAerial(held_out, prior);
  const PredictionError after = EvaluateAerial(held_out, fit.fitted);
  EXPECT_LT(after.angular_accel_rad_s2, before.angular_accel_rad_s2);
  EXPECT_LT(after.specific_force_mps2, before.specific_force_mps2);
}

// Hovering without excitation: one operating point cannot separate F_max from the curve's
// shape k, and the parameters it does not excite are reported as such, not as numbers.
TEST(AerialFit, ReportsUnexcitedParametersAsNotIdentifiable) {
  const robot::Robot prior = robot::LoadRobot("");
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

TEST(AerialFit, NeedsTimeInTheAir) {
  SimOptions o;
  o.duration_s = 3.0;
  LogSeries log = Simulate(Truth(), o);
  log.mode.values.setConstant(static_cast<double>(LogMode::kWheel));
  EXPECT_EQ(FitAerial(log, robot::LoadRobot("")).status, FitStatus::kNotEnoughData);
}

TEST(AerialFit, SaysWhatIsMissing) {
  LogSeries log;
  log.source = "empty.csv";
  EXPECT_THROW(FitAerial(log, robot::LoadRobot("")), std::invalid_argument);
}

}  // namespace
}  // namespace capsule::sysid
