// Checks shared by the sysid fit tests: a fit against the known truth of a simulated log
// (every identifiable truth inside the reported 3 sigma, named parameters within a stated
// relative tolerance) and a held-out log predicted better than by the prior.
#pragma once

#include <gtest/gtest.h>

#include <cmath>
#include <iostream>
#include <stdexcept>
#include <string>

#include "capsule/robot/robot_file.h"
#include "capsule/sysid/aerial_fit.h"

namespace capsule::sysid::testing {

inline const FitParameter& Param(const AerialFitResult& r, const std::string& key) {
  for (const auto& p : r.parameters) {
    if (p.key == key) return p;
  }
  throw std::out_of_range(key);
}

// Prints the summary and each parameter against the truth.
inline void PrintAgainstTruth(const AerialFitResult& fit, const robot::Robot& truth) {
  std::cout << fit.summary << "\n";
  for (const auto& p : fit.parameters) {
    std::cout << p.key << " prior " << p.prior << " estimate " << p.estimate << " sigma " << p.sigma << " true "
              << robot::GetParameter(truth, p.key) << (p.identifiable ? "" : " (not identifiable)") << "\n";
  }
}

// Prints as above; every identifiable parameter must have the truth inside its 3 sigma.
inline void ExpectTruthInside3Sigma(const AerialFitResult& fit, const robot::Robot& truth) {
  PrintAgainstTruth(fit, truth);
  for (const auto& p : fit.parameters) {
    if (p.identifiable) {
      EXPECT_LE(std::abs(p.estimate - robot::GetParameter(truth, p.key)), 3 * p.sigma + 1e-9) << p.key;
    }
  }
}

// `key` identifiable and within `relative` of the truth.
inline void ExpectWithin(const AerialFitResult& fit, const robot::Robot& truth, const std::string& key,
                         double relative) {
  const FitParameter& p = Param(fit, key);
  const double t = robot::GetParameter(truth, key);
  ASSERT_TRUE(p.identifiable) << key;
  EXPECT_NEAR(p.estimate, t, relative * std::abs(t)) << key;
}

// The rotor-drag acceptance shared by every airframe: the log fitted without the
// rotor-drag terms (printed for comparison) and with them, which must converge with every
// truth inside 3 sigma, the inertia within 5 %, both rotor-drag coefficients within 10 %
// and F_max within 2 %. Returns the fit with the terms.
inline AerialFitResult ExpectRotorDragRecovered(const LogSeries& log, const robot::Robot& prior,
                                                const robot::Robot& truth) {
  const AerialFitResult without = FitAerial(log, prior);
  std::cout << "without the rotor-drag terms:\n";
  PrintAgainstTruth(without, truth);
  AerialFitOptions options;
  options.fit_rotor_drag = true;
  AerialFitResult fit = FitAerial(log, prior, options);
  EXPECT_EQ(fit.status, FitStatus::kConverged) << fit.summary;
  if (fit.status != FitStatus::kConverged) return fit;
  std::cout << "with them:\n";
  ExpectTruthInside3Sigma(fit, truth);
  for (int a = 0; a < 3; ++a) ExpectWithin(fit, truth, "body.inertia_kg_m2[" + std::to_string(a) + "]", 0.05);
  ExpectWithin(fit, truth, "rotors.rotor_drag_n_s_m", 0.1);
  ExpectWithin(fit, truth, "rotors.rotor_drag_moment_n_s", 0.1);
  ExpectWithin(fit, truth, "rotors.max_thrust_n", 0.02);
  return fit;
}

// The fitted model predicts `held_out` better than the prior; the angular acceleration's
// RMS at most `angular_factor` of the prior's.
inline void ExpectHeldOutPredictedBetter(const LogSeries& held_out, const robot::Robot& prior,
                                         const robot::Robot& fitted, double angular_factor = 1.0) {
  const PredictionError before = EvaluateAerial(held_out, prior);
  const PredictionError after = EvaluateAerial(held_out, fitted);
  std::cout << "held-out: specific force " << before.specific_force_mps2 << " -> " << after.specific_force_mps2
            << " m/s^2, angular acceleration " << before.angular_accel_rad_s2 << " -> " << after.angular_accel_rad_s2
            << " rad/s^2\n";
  EXPECT_LT(after.angular_accel_rad_s2, angular_factor * before.angular_accel_rad_s2);
  EXPECT_LT(after.specific_force_mps2, before.specific_force_mps2);
}

}  // namespace capsule::sysid::testing
