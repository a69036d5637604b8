// The aerial fit on flight logs written by the project's own closed-loop simulator
// (control::Simulator and its CsvLogWriter, read back with ReadFlightCsv): a perturbed
// robot with ICM20608-like gyro/accelerometer noise and bias at 400 Hz and a 2.5 ms
// sensor delay, flown by the onboard controllers along a wandering position reference.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>

#include "capsule/robot/robot_file.h"
#include "capsule/sysid/aerial_fit.h"
#include "capsule/sysid/flight_csv.h"
#include "fit_check.h"
#include "simulated_log.h"
#include "simulator_logs.h"

namespace capsule::sysid {
namespace {

robot::Robot Truth() {
  robot::Robot r = robot::LoadRobot("");
  r.rotors.max_thrust_n *= 1.06;
  r.rotors.drag_torque_coeff_m *= 1.2;
  r.body.inertia_kg_m2 = {r.body.inertia_kg_m2[0] * 1.1, r.body.inertia_kg_m2[1] * 0.93, r.body.inertia_kg_m2[2] * 1.08};
  r.geometry.rotor_height_m *= 0.85;
  r.rotors.time_constant_s *= 1.25;
  testing::SetIcm20608(&r);
  return r;
}

// The rigid body (testing::RigidBody, the fit told so): flown with the propellers' spin
// and the assemblies' inertia, this wandering flight's J_y comes out 3.6 % high
// (docs/sysid.md, Not done).
TEST(SimulatorLog, FitRecoversTheTruthFromTheSimulatorsOwnLog) {
  const robot::Robot prior = testing::RigidBody(robot::LoadRobot(""));
  const robot::Robot truth = testing::RigidBody(Truth());
  const std::string path = testing::FlyAndLog(truth, 40.0, 1, "simulator_log_test_fit.csv");
  const FlightCsv csv = ReadFlightCsv(path);
  const AerialFitResult fit = FitAerial(csv.series, prior);
  ASSERT_EQ(fit.status, FitStatus::kConverged) << fit.summary;
  testing::ExpectTruthInside3Sigma(fit, truth);
  // Both IMU signals are sampled at the step's start and delayed by the simulator's
  // sensor delay; the commands of a row act over the step it ends: one sample.
  EXPECT_NEAR(fit.gyro_delay_s, 0.0025, 1e-9);
  EXPECT_NEAR(fit.accel_delay_s, 0.0025, 1e-9);
  testing::ExpectWithin(fit, truth, "rotors.max_thrust_n", 0.02);
  for (int a = 0; a < 3; ++a) testing::ExpectWithin(fit, truth, "body.inertia_kg_m2[" + std::to_string(a) + "]", 0.05);
  testing::ExpectWithin(fit, truth, "geometry.rotor_height_m", 0.1);
  testing::ExpectWithin(fit, truth, "rotors.time_constant_s", 0.01);
  // The fitted model predicts a held-out log (another seed and path) better than the prior.
  const std::string other = testing::FlyAndLog(truth, 20.0, 5, "simulator_log_test_heldout.csv");
  testing::ExpectHeldOutPredictedBetter(ReadFlightCsv(other).series, prior, fit.fitted);
  std::remove(path.c_str());
  std::remove(other.c_str());
}

}  // namespace
}  // namespace capsule::sysid
