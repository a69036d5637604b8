// The flight-log CSV reader (docs/formats.md) on small files written here.
#include "capsule/sysid/flight_csv.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>

#include "support/error_text.h"

namespace capsule::sysid {
namespace {

// A 400 Hz log of every column: hover with a slow yaw, thrust unknown on the first row.
std::string FullCsv(int rows) {
  std::ostringstream os;
  for (std::size_t i = 0; i < FlightCsvColumns().size(); ++i) os << (i ? "," : "") << FlightCsvColumns()[i];
  os << "\n";
  for (int r = 0; r < rows; ++r) {
    const double t = r / 400.0;
    const double yaw = 0.1 * t;
    os << t << "," << (r < 2 ? "wheel" : "air") << ",0.01,-0.02," << 0.1 << ",0.1,0.2,9.81,"
       << std::cos(yaw / 2) << ",0,0," << std::sin(yaw / 2) << ",1,2," << 1.2 + t << ",0,0,1,"
       << "0.45,0.46," << (r == 0 ? ",," : "8.8,8.9,") << "0.1,-0.1,0.1,-0.1,0,0,0,0,"
       << "15.9," << 30.0 + r << ",480\n";
  }
  return os.str();
}

TEST(FlightCsv, ReadsEveryColumnIntoTheLogSeries) {
  const FlightCsv log = ParseFlightCsv(FullCsv(10), "sim.csv");
  EXPECT_EQ(log.rows, 10u);
  EXPECT_EQ(log.columns.size(), FlightCsvColumns().size());
  EXPECT_TRUE(log.warnings.empty());
  const LogSeries& s = log.series;
  ASSERT_EQ(s.gyro_rad_s.size(), 10u);
  EXPECT_EQ(s.gyro_rad_s.dims(), 3);
  EXPECT_DOUBLE_EQ(s.gyro_rad_s.values(3, 1), -0.02);
  EXPECT_DOUBLE_EQ(s.accel_mps2.values(9, 2), 9.81);
  EXPECT_NEAR(s.attitude_wxyz.values(9, 3), std::sin(0.1 * 9 / 400.0 / 2), 1e-6);
  EXPECT_NEAR(s.position_m.values(4, 2), 1.2 + 4 / 400.0, 1e-9);
  EXPECT_DOUBLE_EQ(s.velocity_mps.values(0, 2), 1.0);
  EXPECT_DOUBLE_EQ(s.motor_cmd.values(5, 1), 0.46);
  // The first row's thrust is unknown: that row is left out of thrust_n only.
  ASSERT_EQ(s.thrust_n.size(), 9u);
  EXPECT_NEAR(s.thrust_n.t_s[0], 1 / 400.0, 1e-12);
  EXPECT_DOUBLE_EQ(s.thrust_n.values(0, 1), 8.9);
  EXPECT_DOUBLE_EQ(s.servo_cmd_rad.values(0, 1), -0.1);
  EXPECT_DOUBLE_EQ(s.battery_v.values(0, 0), 15.9);
  EXPECT_DOUBLE_EQ(s.battery_a.values(7, 0), 37.0);
  ASSERT_EQ(s.mode.size(), 10u);
  EXPECT_EQ(s.mode.values(1, 0), static_cast<double>(formats::Mode::kWheel));
  EXPECT_EQ(s.mode.values(2, 0), static_cast<double>(formats::Mode::kAir));
  EXPECT_NEAR(s.gyro_rad_s.MeanRateHz(), 400.0, 1e-6);
}

TEST(FlightCsv, MatchesColumnsByNameInAnyOrderAndAllowsMissingGroups) {
  const std::string text =
      "accel_x_mps2,t_s,accel_z_mps2,accel_y_mps2,extra\n"
      "0.5,0.0,9.8,0.25,7\n"
      "0.6,0.1,9.7,0.35,7\n";
  const FlightCsv log = ParseFlightCsv(text, "conv.csv");
  EXPECT_EQ(log.rows, 2u);
  ASSERT_EQ(log.series.accel_mps2.size(), 2u);
  EXPECT_DOUBLE_EQ(log.series.accel_mps2.values(1, 0), 0.6);
  EXPECT_DOUBLE_EQ(log.series.accel_mps2.values(1, 1), 0.35);
  EXPECT_DOUBLE_EQ(log.series.accel_mps2.values(1, 2), 9.7);
  EXPECT_TRUE(log.series.gyro_rad_s.empty());
  ASSERT_EQ(log.warnings.size(), 1u);
  EXPECT_NE(log.warnings[0].find("column 5: unknown column 'extra'"), std::string::npos) << log.warnings[0];
}

void ExpectError(const std::string& text, const std::string& where) {
  const std::string what = test_support::ErrorText<FlightCsvError>([&] { ParseFlightCsv(text, "bad.csv"); });
  EXPECT_NE(what.find(where), std::string::npos) << (what.empty() ? "no error; expected: " + where : what);
}

TEST(FlightCsv, ErrorsNameLineAndColumn) {
  ExpectError("t_s,gyro_x_rad_s,gyro_y_rad_s,gyro_z_rad_s\n0,0,0,nan\n",
              "bad.csv: line 2, column 4 (gyro_z_rad_s): 'nan' is not a finite number");
  ExpectError("t_s,gyro_x_rad_s,gyro_y_rad_s,gyro_z_rad_s\n0,0,0,0\n0.1,0,abc,0\n",
              "line 3, column 3 (gyro_y_rad_s): 'abc' is not a number");
  ExpectError("t_s,motor1_cmd,motor2_cmd\n0,0.5,1.5\n", "line 2, column 3 (motor2_cmd): value 1.5 outside [0, 1]");
  ExpectError("t_s,motor1_cmd\n0,0.5\n", "line 1: column group motor1_cmd... is incomplete: missing motor2_cmd");
  ExpectError("gyro_x_rad_s\n0\n", "line 1: missing column t_s");
  ExpectError("t_s,mode\n0,hover\n", "line 2, column 2 (mode): unknown mode 'hover'");
  ExpectError("t_s\n0\n0\n", "line 3, column 1 (t_s): time 0 does not increase");
  ExpectError("t_s,battery_v\n0,16\n0.1\n", "line 3: 1 cells, the header has 2");
  ExpectError("t_s,battery_v\n0,\n", "line 2, column 2 (battery_v): empty cell");
  ExpectError("t_s,q_w,q_x,q_y,q_z\n0,1,0,0,0.2\n", "line 2: quaternion q_w..q_z has norm");
  ExpectError("t_s,t_s\n0,0\n", "column 2 (t_s): column appears twice");
  ExpectError("t_s\n0\n\n1\n", "line 3: empty line inside the file");
  ExpectError("", "the file is empty");
  ExpectError("t_s,battery_v\n", "no data rows");
  EXPECT_THROW(ReadFlightCsv("/nonexistent/log.csv"), FlightCsvError);
}

TEST(FlightCsv, ReadsAnyNumberOfRotors) {
  const FlightCsv log = ParseFlightCsv(
      "t_s,motor1_cmd,motor2_cmd,motor3_cmd,motor4_cmd,motor5_cmd,motor6_cmd\n0,0.1,0.2,0.3,0.4,0.5,0.6\n"
      "0.0025,0.6,0.5,0.4,0.3,0.2,0.1\n",
      "hex.csv");
  ASSERT_EQ(log.series.motor_cmd.dims(), 6);
  EXPECT_DOUBLE_EQ(log.series.motor_cmd.values(0, 5), 0.6);
  EXPECT_DOUBLE_EQ(log.series.motor_cmd.values(1, 2), 0.4);
  EXPECT_EQ(log.series.motor_unit, robot::MotorCommandUnit::kNormalised);
  ExpectError("t_s,motor1_cmd,motor2_cmd,motor4_cmd\n0,0,0,0\n", "incomplete: missing motor3_cmd");
}

// Another tool's columns: renamed, scaled to SI, turned from FRD/NED into FLU/W.
TEST(FlightCsv, ReadsAnotherToolsColumnsThroughAMapping) {
  const CsvColumnMap map = ParseCsvColumnMap(
      "time: {column: stamp, unit: us, offset: -1000000}\n"
      "gyro: {columns: [gx, gy, gz], unit: deg/s, frame: FRD}\n"
      "accel: {columns: [ax, ay, az], unit: g, frame: FRD}\n"
      "attitude: {columns: [qw, qx, qy, qz], frame: NED/FRD}\n"
      "position: {columns: [n, e, d], unit: cm, frame: NED}\n"
      "motors: {columns: [pwm0, pwm1, pwm2, pwm3], unit: us}\n"
      "battery_v: {column: vbat_mv, unit: mV, scale: 1.01}\n"
      "mode: {column: state}\n",
      "map.yaml");
  const FlightCsv log = ParseFlightCsv(
      "stamp,gx,gy,gz,ax,ay,az,qw,qx,qy,qz,n,e,d,pwm0,pwm1,pwm2,pwm3,vbat_mv,state,rssi\n"
      "1000000,180,90,-45,0,0.5,-1,0.8,0.6,0,0,100,200,-150,1100,1200,1300,1400,16000,wheel,-60\n"
      "1002500,0,0,0,0,0,-1,1,0,0,0,0,0,0,1500,1500,1500,1500,15000,air,-61\n",
      "tool.csv", &map);
  const LogSeries& s = log.series;
  EXPECT_DOUBLE_EQ(s.gyro_rad_s.t_s[1], 0.0025);
  EXPECT_DOUBLE_EQ(s.gyro_rad_s.values(0, 0), M_PI);
  EXPECT_DOUBLE_EQ(s.gyro_rad_s.values(0, 1), -M_PI / 2);
  EXPECT_DOUBLE_EQ(s.gyro_rad_s.values(0, 2), M_PI / 4);
  EXPECT_DOUBLE_EQ(s.accel_mps2.values(0, 1), -0.5 * 9.80665);
  EXPECT_DOUBLE_EQ(s.accel_mps2.values(0, 2), 9.80665);
  EXPECT_DOUBLE_EQ(s.attitude_wxyz.values(0, 1), 0.6);
  EXPECT_DOUBLE_EQ(s.position_m.values(0, 1), -2.0);
  EXPECT_DOUBLE_EQ(s.position_m.values(0, 2), 1.5);
  EXPECT_EQ(s.motor_unit, robot::MotorCommandUnit::kPwmUs);
  ASSERT_EQ(s.motor_cmd.dims(), 4);
  EXPECT_DOUBLE_EQ(s.motor_cmd.values(0, 3), 1400.0);
  EXPECT_NEAR(s.battery_v.values(0, 0), 16.16, 1e-12);
  EXPECT_EQ(s.mode.values(1, 0), static_cast<double>(formats::Mode::kAir));
  ASSERT_EQ(log.warnings.size(), 1u);
  EXPECT_NE(log.warnings[0].find("unknown column 'rssi' ignored (not in map.yaml)"), std::string::npos);
}

void ExpectMapError(const std::string& yaml, const std::string& where) {
  const std::string what = test_support::ErrorText<CsvColumnMapError>([&] {
    const CsvColumnMap map = ParseCsvColumnMap(yaml, "map.yaml");
    ParseFlightCsv("stamp,gx,gy,gz\n0,0,0,0\n", "tool.csv", &map);
  });
  EXPECT_NE(what.find(where), std::string::npos) << (what.empty() ? "no error; expected: " + where : what);
}

TEST(FlightCsv, BadMappingsNameTheLine) {
  const std::string time = "time: {column: stamp, unit: us}\n";
  ExpectMapError(time + "gyro: {columns: [gx, gy, gz], unit: deg/s}\nbattery_v: {column: vbat}\n",
                 "map.yaml: line 3: unknown column 'vbat': tool.csv's header has stamp, gx, gy, gz");
  ExpectMapError(time + "gyro: {columns: [gx, gy, gz], unit: degrees}\n",
                 "map.yaml: line 2: gyro: unknown unit 'degrees' (rad/s, deg/s, rpm)");
  ExpectMapError(time + "\ngyro: {columns: [gx, gy], unit: deg/s}\n", "map.yaml: line 3: gyro: 2 columns, it has 3");
  ExpectMapError(time + "gyro: {columns: [gx, gy, gz], frame: NED}\n", "line 2: gyro: unknown frame 'NED' (FLU, FRD)");
  ExpectMapError(time + "gyros: {columns: [gx, gy, gz]}\n", "map.yaml: line 2: unknown signal 'gyros'");
  ExpectMapError(time + "gyro: {columns: [gx, gy, gz], gain: 2}\n", "line 2: gyro: unknown key 'gain'");
  ExpectMapError(time + "gyro: {columns: [gx, gy, gz], scale: big}\n", "line 2: 'scale' must be a finite number");
  ExpectMapError(time + "battery_v: {column: stamp}\n", "line 2: column 'stamp' is mapped twice (also on line 1)");
  ExpectMapError("gyro: {columns: [gx, gy, gz]}\n", "no `time` entry");
  ExpectMapError("time: [stamp\n", "map.yaml: line 2: not valid YAML");
  EXPECT_THROW(LoadCsvColumnMap("/nonexistent/map.yaml"), CsvColumnMapError);
}

TEST(FlightCsv, ReadsAFileWithWindowsLineEnds) {
  const std::string path = std::string(CAPSULE_BINARY_DIR) + "/flight_csv_test_crlf.csv";
  {
    std::ofstream out(path, std::ios::binary);
    out << "t_s,battery_v,battery_a\r\n0,16.0,1\r\n0.0025,15.9,2\r\n";
  }
  const FlightCsv log = ReadFlightCsv(path);
  EXPECT_EQ(log.rows, 2u);
  EXPECT_DOUBLE_EQ(log.series.battery_a.values(1, 0), 2.0);
  std::remove(path.c_str());
}

}  // namespace
}  // namespace capsule::sysid
