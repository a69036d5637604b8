// The servo time constant and the combined fit (FitRobot) on logs of the project's
// simulator: a flight gives the aerial parameters and the tilt servo's lag, a roll on the
// ground the wheel parameters, and a log holding both gives H from both, combined.
#include "capsule/sysid/robot_fit.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <iostream>
#include <string>

#include "capsule/robot/robot_file.h"
#include "capsule/sysid/flight_csv.h"
#include "capsule/sysid/aerial_fit.h"
#include "capsule/sysid/servo_fit.h"
#include "simulator_logs.h"

namespace capsule::sysid {
namespace {

robot::Robot Truth() {
  robot::Robot r = robot::LoadRobot("");
  r.rotors.max_thrust_n *= 1.06;
  r.geometry.rotor_height_m *= 0.85;   // -0.051
  r.wheels.rolling_resistance = 0.03;  // prior 0.02
  r.servos.time_constant_s = 0.026;    // prior 0.02
  testing::SetIcm20608(&r);
  return r;
}

LogSeries ReadAndRemove(const std::string& path) {
  LogSeries s = ReadFlightCsv(path).series;
  std::remove(path.c_str());
  return s;
}

TEST(ServoFit, RecoversTheTiltServoTimeConstantFromAFlight) {
  const robot::Robot truth = Truth();
  const LogSeries log = ReadAndRemove(testing::FlyAndLog(truth, 15.0, 2, "servo_fit_test.csv"));
  const ServoFitResult fit = FitServo(log, robot::LoadRobot(""));
  std::cout << fit.summary << "\n";
  ASSERT_EQ(fit.status, FitStatus::kConverged) << fit.summary;
  const FitParameter& p = fit.time_constant;
  std::cout << p.key << " estimate " << p.estimate << " sigma " << p.sigma << " true 0.026\n";
  ASSERT_TRUE(p.identifiable);
  // The simulator's servo reading has no noise: the residual is at most the CSV's 9
  // significant digits (1e-9 rad), so sigma is at most 1e-9 s and the estimate exact to 1e-6 s.
  EXPECT_NEAR(p.estimate, 0.026, 1e-6);
  EXPECT_GE(p.sigma, 0.0);
  EXPECT_LT(p.sigma, 1e-9);
  EXPECT_NEAR(fit.delay_s, 0.0025, 1e-9);  // the servo reading is sampled with the IMU
  // A wheel-only log has no tilt commands in the air.
  LogSeries no_servo = log;
  no_servo.servo_cmd_rad = TimeSeries{};
  EXPECT_EQ(FitServo(no_servo, robot::LoadRobot("")).status, FitStatus::kNotEnoughData);
}

// A small battery discharges in the flight (25.2 V to about 22 V): the thrust's voltage
// exponent (true 1.6, prior 2) becomes identifiable.
TEST(VoltageExponent, IdentifiedFromAFlightOnADischargingBattery) {
  robot::Robot truth = robot::LoadRobot("");
  testing::SetIcm20608(&truth);
  truth.rotors.thrust_voltage_exponent = 1.6;
  truth.battery.capacity_ah = 0.25;
  robot::Robot prior = robot::LoadRobot("");
  prior.battery.capacity_ah = 0.25;
  const LogSeries log = ReadAndRemove(testing::FlyAndLog(truth, 30.0, 1, "voltage_exponent_test.csv"));
  const AerialFitResult fit = FitAerial(log, prior);
  ASSERT_EQ(fit.status, FitStatus::kConverged) << fit.summary;
  std::cout << fit.summary << "\n";
  for (const auto& p : fit.parameters) {
    std::cout << p.key << " estimate " << p.estimate << " sigma " << p.sigma << " true "
              << robot::GetParameter(truth, p.key) << (p.identifiable ? "" : " (not identifiable)") << "\n";
  }
  const FitParameter* e = nullptr;
  for (const auto& p : fit.parameters) {
    if (p.key == "rotors.thrust_voltage_exponent") e = &p;
  }
  ASSERT_NE(e, nullptr);
  ASSERT_TRUE(e->identifiable) << fit.summary;
  EXPECT_NEAR(e->estimate, 1.6, 0.05 * 1.6);
  EXPECT_LE(std::abs(e->estimate - 1.6), 3 * e->sigma);
  EXPECT_DOUBLE_EQ(fit.fitted.rotors.thrust_voltage_exponent, e->estimate);
}

// Appends `b` to `a`, b's times shifted to start gap_s after a's end (a gap: no sample
// across the junction is valid).
LogSeries Concatenate(const LogSeries& a, const LogSeries& b, double gap_s) {
  LogSeries out = a;
  const double shift = a.gyro_rad_s.end_s() + gap_s - b.gyro_rad_s.begin_s();
  for (const auto& signal : LogSignals()) {
    const TimeSeries& x = a.*signal.member;
    const TimeSeries& y = b.*signal.member;
    if (x.empty() || y.empty()) continue;
    TimeSeries& z = out.*signal.member;
    for (double t : y.t_s) z.t_s.push_back(t + shift);
    z.values.resize(x.values.rows() + y.values.rows(), x.values.cols());
    z.values << x.values, y.values;
  }
  return out;
}

TEST(RobotFit, OneLogWithFlightAndRollingGivesEveryPart) {
  const robot::Robot prior = robot::LoadRobot("");
  const robot::Robot truth = Truth();
  const LogSeries air = ReadAndRemove(testing::FlyAndLog(truth, 20.0, 3, "robot_fit_air.csv"));
  const LogSeries wheel = ReadAndRemove(testing::RollAndLog(truth, 20.0, 4, "robot_fit_wheel.csv"));
  const RobotFitResult fit = FitRobot(Concatenate(air, wheel, 1.0), prior);
  std::cout << fit.summary << "\n";
  ASSERT_EQ(fit.status, FitStatus::kConverged) << fit.summary;
  EXPECT_TRUE(fit.aerial_ran && fit.wheel_ran && fit.servo_ran);
  auto find = [&](const std::string& key) -> const SourcedParameter& {
    for (const auto& p : fit.parameters) {
      if (p.parameter.key == key) return p;
    }
    throw std::out_of_range(key);
  };
  for (const auto& sp : fit.parameters) {
    const FitParameter& p = sp.parameter;
    std::cout << p.key << " (" << sp.source << ") estimate " << p.estimate << " sigma " << p.sigma << " true "
              << robot::GetParameter(truth, p.key) << "\n";
  }
  const SourcedParameter& h = find("geometry.rotor_height_m");
  EXPECT_EQ(h.source, "air+wheel");
  // The combined sigma is below either fit's.
  double sigma_air = 0, sigma_wheel = 0;
  for (const auto& p : fit.aerial.parameters) {
    if (p.key == h.parameter.key) sigma_air = p.sigma;
  }
  for (const auto& p : fit.wheel.parameters) {
    if (p.key == h.parameter.key) sigma_wheel = p.sigma;
  }
  EXPECT_LT(h.parameter.sigma, std::min(sigma_air, sigma_wheel));
  EXPECT_NEAR(h.parameter.estimate, -0.051, 0.05 * 0.051);
  EXPECT_LE(std::abs(h.parameter.estimate + 0.051), 3 * h.parameter.sigma);
  const SourcedParameter& crr = find("wheels.rolling_resistance");
  EXPECT_EQ(crr.source, "wheel");
  EXPECT_NEAR(crr.parameter.estimate, 0.03, 0.1 * 0.03);
  const SourcedParameter& servo = find("servos.time_constant_s");
  EXPECT_EQ(servo.source, "servo");
  EXPECT_NEAR(servo.parameter.estimate, 0.026, 0.02 * 0.026);
  EXPECT_EQ(find("rotors.max_thrust_n").source, "air");
  // The fitted robot file carries every part.
  EXPECT_DOUBLE_EQ(fit.fitted.geometry.rotor_height_m, h.parameter.estimate);
  EXPECT_DOUBLE_EQ(fit.fitted.wheels.rolling_resistance, crr.parameter.estimate);
  EXPECT_DOUBLE_EQ(fit.fitted.servos.time_constant_s, servo.parameter.estimate);
  EXPECT_NO_THROW(robot::Validate(fit.fitted, "fitted"));
}

TEST(RobotFit, AWheelOnlyLogFitsTheWheelPartAlone) {
  const LogSeries wheel = ReadAndRemove(testing::RollAndLog(Truth(), 10.0, 6, "robot_fit_wheel_only.csv"));
  const RobotFitResult fit = FitRobot(wheel, robot::LoadRobot(""));
  ASSERT_EQ(fit.status, FitStatus::kConverged) << fit.summary;
  EXPECT_FALSE(fit.aerial_ran);
  EXPECT_TRUE(fit.wheel_ran);
  ASSERT_EQ(fit.parameters.size(), 2u);
  for (const auto& p : fit.parameters) EXPECT_EQ(p.source, "wheel");
  EXPECT_NE(fit.summary.find("the fit needs at least 1 s"), std::string::npos) << fit.summary;
}

}  // namespace
}  // namespace capsule::sysid
