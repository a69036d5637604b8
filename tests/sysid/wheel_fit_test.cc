// The wheel-mode fit (COM height above the axle, rolling resistance) on logs written by the
// project's closed-loop simulator rolling on flat ground: the wheel model of
// capsule::dynamics is the truth, ICM20608-like IMU noise and bias, 2.5 ms sensor delay.
#include "capsule/sysid/wheel_fit.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <iostream>
#include <string>

#include "capsule/robot/robot_file.h"
#include "capsule/sysid/flight_csv.h"
#include "simulator_logs.h"

namespace capsule::sysid {
namespace {

robot::Robot WheelTruth() {
  robot::Robot r = robot::LoadRobot("");
  r.geometry.rotor_height_m = -0.072;   // COM 7.2 cm above the axle (prior 6 cm)
  r.wheels.rolling_resistance = 0.03;   // prior 0.02
  testing::SetIcm20608(&r);
  return r;
}

const FitParameter& Param(const WheelFitResult& r, const std::string& key) {
  for (const auto& p : r.parameters) {
    if (p.key == key) return p;
  }
  throw std::out_of_range(key);
}

TEST(WheelFit, RecoversComHeightAndRollingResistanceFromTheSimulatorsLog) {
  const robot::Robot prior = robot::LoadRobot("");
  const robot::Robot truth = WheelTruth();
  const std::string path = testing::RollAndLog(truth, 40.0, 1, "wheel_fit_test.csv");
  const WheelFitResult fit = FitWheel(ReadFlightCsv(path).series, prior);
  std::remove(path.c_str());
  ASSERT_EQ(fit.status, FitStatus::kConverged) << fit.summary;
  std::cout << fit.summary << "\n";
  for (const auto& p : fit.parameters) {
    const double t = robot::GetParameter(truth, p.key);
    std::cout << p.key << " prior " << p.prior << " estimate " << p.estimate << " sigma " << p.sigma << " true " << t
              << "\n";
    ASSERT_TRUE(p.identifiable) << p.key;
    EXPECT_LE(std::abs(p.estimate - t), 3 * p.sigma) << p.key;
  }
  EXPECT_NEAR(Param(fit, "geometry.rotor_height_m").estimate, truth.geometry.rotor_height_m, 0.05 * 0.072);
  EXPECT_NEAR(Param(fit, "wheels.rolling_resistance").estimate, 0.03, 0.1 * 0.03);
  EXPECT_GT(fit.wheel_time_s, 30.0);  // windows cover most of the 40 s
  EXPECT_LT(fit.fitted_rms_n_s, 0.5 * fit.prior_rms_n_s);
  EXPECT_DOUBLE_EQ(fit.fitted.geometry.rotor_height_m, Param(fit, "geometry.rotor_height_m").estimate);
  EXPECT_NO_THROW(robot::Validate(fit.fitted, "fitted"));
}

// On a 5.7 degree ramp: the slope's M g sin(beta) is 5 times the rolling resistance; the
// fit takes each window's slope from the axle's rise over the distance rolled.
TEST(WheelFit, TakesTheSlopeFromTheLogOnARamp) {
  const robot::Robot truth = WheelTruth();
  const std::string path = testing::RollOnRampAndLog(truth, 0.1, 30.0, 2, "wheel_fit_ramp_test.csv");
  const WheelFitResult fit = FitWheel(ReadFlightCsv(path).series, robot::LoadRobot(""));
  std::remove(path.c_str());
  ASSERT_EQ(fit.status, FitStatus::kConverged) << fit.summary;
  std::cout << fit.summary << "\n";
  for (const auto& p : fit.parameters) {
    const double t = robot::GetParameter(truth, p.key);
    std::cout << p.key << " estimate " << p.estimate << " sigma " << p.sigma << " true " << t << "\n";
    ASSERT_TRUE(p.identifiable) << p.key;
    EXPECT_LE(std::abs(p.estimate - t), 3 * p.sigma) << p.key;
  }
  EXPECT_NEAR(Param(fit, "geometry.rotor_height_m").estimate, -0.072, 0.03 * 0.072);
  EXPECT_NEAR(Param(fit, "wheels.rolling_resistance").estimate, 0.03, 0.1 * 0.03);
  // The steepest window's slope is the ramp's atan(0.1) = 5.71 degrees, give or take the
  // axle's bobbing within a window.
  const size_t at = fit.summary.find("slopes from the axle's rise, up to ");
  ASSERT_NE(at, std::string::npos) << fit.summary;
  EXPECT_NEAR(std::stod(fit.summary.substr(at + 35)), std::atan(0.1) * 180 / M_PI, 0.2) << fit.summary;
}

TEST(WheelFit, AnAerialLogHasNoWheelWindows) {
  LogSeries log;
  log.source = "air.csv";
  const std::vector<double> t = {0.0, 0.0025, 0.005, 0.0075};
  log.mode = TimeSeries{t, Eigen::MatrixXd::Constant(4, 1, static_cast<double>(formats::Mode::kAir))};
  log.gyro_rad_s = TimeSeries{t, Eigen::MatrixXd::Zero(4, 3)};
  Eigen::MatrixXd q = Eigen::MatrixXd::Zero(4, 4);
  q.col(0).setOnes();
  log.attitude_wxyz = TimeSeries{t, q};
  log.servo_rate_rad_s = TimeSeries{t, Eigen::MatrixXd::Zero(4, 2)};
  const WheelFitResult fit = FitWheel(log, robot::LoadRobot(""));
  EXPECT_EQ(fit.status, FitStatus::kNotEnoughData);
  EXPECT_NE(fit.summary.find("wheel-mode windows"), std::string::npos) << fit.summary;
  for (const auto& p : fit.parameters) EXPECT_FALSE(p.identifiable);
  // Without the servos' speed readings it says what is missing.
  log.servo_rate_rad_s = TimeSeries{};
  try {
    FitWheel(log, robot::LoadRobot(""));
    FAIL() << "accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("servo_rate_rad_s"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace capsule::sysid
