// `capsule log info` and `capsule log export` as a user runs them: exit codes, the --json
// contract, and the exported CSV read back.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <sys/wait.h>

#include "capsule/robot/robot_file.h"
#include "simulated_log.h"
#include "support/shared_data.h"

namespace {

struct RunResult {
  int code;
  std::string out;
};

RunResult Capsule(const std::string& args) {
  const std::string cmd = std::string(CAPSULE_BINARY_DIR) + "/capsule " + args + " 2>/dev/null";
  FILE* pipe = popen(cmd.c_str(), "r");
  if (pipe == nullptr) return {-1, ""};
  std::string out;
  char buf[4096];
  std::size_t n;
  while ((n = fread(buf, 1, sizeof(buf), pipe)) > 0) out.append(buf, n);
  const int status = pclose(pipe);
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, out};
}

// The entry of `info`'s "topics" named `name` (null when there is none).
nlohmann::json TopicNamed(const nlohmann::json& info, const std::string& name) {
  for (const auto& t : info["topics"]) {
    if (t["name"] == name) return t;
  }
  return nullptr;
}

const std::string kCorpus = std::string(CAPSULE_SOURCE_DIR) + "/tests/sysid/fuzz_corpus/";

TEST(CapsuleLog, InfoJsonOnAULog) {
  const RunResult r = Capsule("log info --json " + kCorpus + "all_messages.ulg");
  ASSERT_EQ(r.code, 0);
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_NEAR(j["duration_s"].get<double>(), 1.002, 1e-9);
  ASSERT_EQ(j["topics"].size(), 2u);
  EXPECT_EQ(j["topics"][0]["name"], "imu");
  EXPECT_EQ(j["topics"][0]["instance"], 0);
  EXPECT_EQ(j["topics"][0]["count"], 3);
  EXPECT_NEAR(j["topics"][0]["rate_hz"].get<double>(), 1000.0, 1e-6);  // 3 samples over 2 ms
  EXPECT_EQ(j["topics"][1]["instance"], 1);
  EXPECT_EQ(j["parameter_count"], 2);
  EXPECT_NEAR(j["parameters"]["MPC_THR_HOVER"].get<double>(), 0.5, 1e-7);
  ASSERT_EQ(j["parameter_changes"].size(), 1u);
  EXPECT_NEAR(j["dropout_total_s"].get<double>(), 0.062, 1e-12);
  EXPECT_EQ(j["log_messages"].size(), 2u);
  EXPECT_EQ(j["log_messages"][1]["tag"], 42);
}

TEST(CapsuleLog, InfoOnAFlightCsv) {
  const std::string path = std::string(CAPSULE_BINARY_DIR) + "/cmd_log_test.csv";
  {
    std::ofstream out(path);
    out << "t_s,mode,battery_v,battery_a\n";
    for (int i = 0; i <= 800; ++i) out << i / 400.0 << "," << (i < 400 ? "wheel" : "air") << ",16,2\n";
  }
  const RunResult r = Capsule("log info --json " + path);
  ASSERT_EQ(r.code, 0);
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["format"], "csv");
  EXPECT_EQ(j["rows"], 801);
  EXPECT_NEAR(j["duration_s"].get<double>(), 2.0, 1e-12);
  EXPECT_NEAR(j["mode_durations_s"]["wheel"].get<double>(), 1.0, 1e-9);
  EXPECT_NEAR(j["mode_durations_s"]["air"].get<double>(), 1.0, 1e-9);
  const nlohmann::json battery = TopicNamed(j, "battery_v");
  ASSERT_TRUE(battery.is_object());
  EXPECT_EQ(battery["count"], 801);
  EXPECT_NEAR(battery["rate_hz"].get<double>(), 400.0, 1e-6);
  std::remove(path.c_str());
}

// Another tool's CSV read through the shipped column mapping; a mapping that names a
// column the CSV lacks, or --columns on a ULog, is bad input.
TEST(CapsuleLog, InfoReadsAnotherToolsCsvThroughAColumnMapping) {
  const std::string path = std::string(CAPSULE_BINARY_DIR) + "/cmd_log_test_other_tool.csv";
  {
    std::ofstream out(path);
    out << "timestamp,gx,gy,gz,ax,ay,az,q0,q1,q2,q3,vn,ve,vd,u0,u1,u2,u3,vbat\n";
    for (int i = 0; i <= 400; ++i) {
      out << 1000000 + 5000 * i << ",1,2,3,0,0,-9.81,1,0,0,0,0,0,0,1500,1510,1520,1530,16.2\n";
    }
  }
  const std::string map = std::string(CAPSULE_SOURCE_DIR) + "/sysid/examples/other_tool_columns.yaml";
  const RunResult r = Capsule("log info --json --columns " + map + " " + path);
  ASSERT_EQ(r.code, 0);
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["rows"], 401);
  EXPECT_NEAR(j["duration_s"].get<double>(), 2.0, 1e-9);
  EXPECT_TRUE(j["warnings"].empty());
  const nlohmann::json motors = TopicNamed(j, "motor_cmd");
  ASSERT_TRUE(motors.is_object());
  EXPECT_EQ(motors["components"], 4);
  EXPECT_NEAR(motors["rate_hz"].get<double>(), 200.0, 1e-6);
  const std::string bad_map = std::string(CAPSULE_BINARY_DIR) + "/cmd_log_test_bad_map.yaml";
  {
    std::ofstream out(bad_map);
    out << "time: {column: timestamp, unit: us}\nbattery_a: {column: ibat, unit: A}\n";
  }
  EXPECT_EQ(Capsule("log info --columns " + bad_map + " " + path).code, 2);
  const RunResult fit = Capsule("fit --json --log " + path + " --columns " + bad_map + " --out /dev/null");
  EXPECT_EQ(fit.code, 2);
  const auto fj = nlohmann::json::parse(fit.out);
  EXPECT_EQ(fj["status"], "bad_input");
  EXPECT_NE(fj["failure"].get<std::string>().find("line 2: unknown column 'ibat'"), std::string::npos) << fj["failure"];
  EXPECT_EQ(Capsule("log info --columns " + map + " " + kCorpus + "all_messages.ulg").code, 2);
  std::remove(path.c_str());
  std::remove(bad_map.c_str());
}

TEST(CapsuleLog, ExportWritesEveryFieldOfATopic) {
  const std::string out = std::string(CAPSULE_BINARY_DIR) + "/cmd_log_test_imu.csv";
  const RunResult r = Capsule("log export " + kCorpus + "all_messages.ulg --topic imu --instance 1 --out " + out + " --json");
  ASSERT_EQ(r.code, 0);
  EXPECT_EQ(nlohmann::json::parse(r.out)["rows"], 1);
  std::ifstream in(out);
  std::string header, row;
  std::getline(in, header);
  std::getline(in, row);
  EXPECT_EQ(header, "timestamp,gyro[0],gyro[1],gyro[2],acc.x,acc.y,acc.z,arr[0].x,arr[0].y,arr[0].z,"
                    "arr[1].x,arr[1].y,arr[1].z,flag");
  EXPECT_EQ(row, "2000500,100,101,102,103,104,105,106,107,108,109,110,111,7");
  std::remove(out.c_str());
}

TEST(CapsuleLog, BadInputExitsWithTwo) {
  EXPECT_EQ(Capsule("log info " + kCorpus + "unknown_incompat.ulg").code, 2);
  EXPECT_EQ(Capsule("log info /nonexistent.ulg").code, 2);
  EXPECT_EQ(Capsule("log export " + kCorpus + "all_messages.ulg --topic nope --out /tmp/x.csv").code, 2);
  EXPECT_EQ(Capsule("log export " + kCorpus + "all_messages.ulg --topic imu --instance 3 --out /tmp/x.csv").code, 2);
}

// The default mission (the incline_cliff map: a 3 s hop over the cliff between two rolls)
// logged by `capsule mission`, then fitted: its flight hardly turns (no yaw), and the fit
// says which parameters it cannot identify and why (c_q: the normalised Fisher
// information singular) instead of failing; the inertia is identified with the rotors'
// and assemblies' momentum in the model (the shipped robot flies it: each within 3 sigma
// of the robot file's), the angular acceleration's residual is under 2 rad/s^2 RMS, the
// force side and the wheel and servo parts stand, and the fitted file passes robot check.
TEST(CapsuleFit, TheCliffMissionLogSaysWhatItCannotIdentifyAndWhy) {
  const std::string dir = std::string(CAPSULE_BINARY_DIR) + "/cmd_fit_cliff_mission";
  const std::string out = std::string(CAPSULE_BINARY_DIR) + "/cmd_fit_cliff.yaml";
  ASSERT_EQ(Capsule("mission --out " + dir).code, 0);
  const RunResult r = Capsule("fit --json --log " + dir + "/simulation.csv --out " + out);
  ASSERT_EQ(r.code, 0) << r.out;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["status"], "converged");
  const capsule::robot::Robot shipped = capsule::robot::LoadRobot("");
  int torque_side = 0;
  for (const auto& p : j["parameters"]) {
    const std::string name = p["name"];
    if (p["identifiable"].get<bool>()) {
      EXPECT_TRUE(p["reason"].is_null()) << name;
    } else {
      ASSERT_TRUE(p["reason"].is_string()) << name;
      EXPECT_FALSE(p["reason"].get<std::string>().empty()) << name;
    }
    if (name.rfind("body.inertia_kg_m2", 0) == 0) {
      ++torque_side;
      ASSERT_TRUE(p["identifiable"].get<bool>()) << name << ": " << p["reason"];
      const double error = std::abs(p["estimate"].get<double>() - capsule::robot::GetParameter(shipped, name));
      EXPECT_LE(error, 3 * p["sigma"].get<double>()) << name;
    }
    if (name == "rotors.drag_torque_coeff_m") {
      ++torque_side;
      EXPECT_FALSE(p["identifiable"].get<bool>()) << name;
      // And which part of capsule excite's flight would identify it.
      const std::string reason = p["reason"].is_string() ? p["reason"].get<std::string>() : "";
      EXPECT_NE(reason.find("the yaw sweep ("), std::string::npos) << name << ": " << reason;
      EXPECT_NE(reason.find("of capsule excite's flight would identify it"), std::string::npos) << name << ": " << reason;
    }
    if (name == "rotors.max_thrust_n") {
      EXPECT_TRUE(p["identifiable"].get<bool>());
    }
  }
  EXPECT_EQ(torque_side, 4);
  EXPECT_LT(j["prediction_error"]["fitted"]["angular_accel_rad_s2"].get<double>(), 2.0);
  EXPECT_EQ(Capsule("robot check --robot " + out).code, 0);
  std::remove(out.c_str());
  std::filesystem::remove_all(dir);
}

// capsule fit on a simulated flight-log CSV: the table as JSON, the fitted robot file.
TEST(CapsuleFit, FitsASimulatedCsvAndWritesARobotFile) {
  const std::string csv = std::string(CAPSULE_BINARY_DIR) + "/cmd_fit_test.csv";
  const std::string out = std::string(CAPSULE_BINARY_DIR) + "/cmd_fit_test.yaml";
  capsule::sysid::testing::SimOptions o;
  o.duration_s = 30.0;
  const capsule::robot::Robot truth = capsule::sysid::testing::Truth();
  capsule::sysid::testing::WriteCsv(capsule::sysid::testing::Simulate(truth, o), csv);
  // The prior as this test sees it, so that `capsule` and the test agree on it.
  const std::string prior = std::string(CAPSULE_BINARY_DIR) + "/cmd_fit_test_prior.yaml";
  {
    std::ofstream f(prior);
    f << capsule::robot::EmitRobotYaml(capsule::sysid::testing::RigidBody(capsule::robot::LoadRobot("")));
  }
  const std::string png = std::string(CAPSULE_BINARY_DIR) + "/cmd_fit_test.png";
  std::remove(png.c_str());
  const RunResult r =
      Capsule("fit --log " + csv + " --robot " + prior + " --out " + out + " --png " + png + " --json");
  ASSERT_EQ(r.code, 0) << r.out;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["status"], "converged");
  EXPECT_EQ(j["model"], "bi-copter");
  EXPECT_EQ(j["png"], png);
  {
    // A PNG: the signature's bytes 1-3 are "PNG".
    std::ifstream f(png, std::ios::binary);
    char magic[4] = {};
    f.read(magic, 4);
    EXPECT_EQ(std::string(magic + 1, 3), "PNG");
  }
  std::remove(png.c_str());
  bool found = false;
  for (const auto& p : j["parameters"]) {
    EXPECT_TRUE(p.contains("name") && p.contains("prior") && p.contains("estimate") && p.contains("sigma") &&
                p.contains("identifiable") && p.contains("source"));
    if (p["name"] == "rotors.max_thrust_n") {
      found = true;
      ASSERT_TRUE(p["identifiable"].get<bool>());
      EXPECT_NEAR(p["estimate"].get<double>(), truth.rotors.max_thrust_n, 0.02 * truth.rotors.max_thrust_n);
    }
  }
  EXPECT_TRUE(found);
  EXPECT_LT(j["prediction_error"]["fitted"]["angular_accel_rad_s2"].get<double>(),
            j["prediction_error"]["prior"]["angular_accel_rad_s2"].get<double>());
  // Every other command accepts the fitted file.
  const RunResult check = Capsule("robot check --json --robot " + out);
  EXPECT_EQ(check.code, 0);
  const auto fitted = capsule::robot::LoadRobot(out);
  EXPECT_NEAR(fitted.rotors.max_thrust_n, truth.rotors.max_thrust_n, 0.02 * truth.rotors.max_thrust_n);
  std::remove(csv.c_str());
  std::remove(out.c_str());
  std::remove(prior.c_str());
}

// The real F450 log with the shipped quadrotor file: the logged outputs never carry the
// weight (multirotor_test.cc), so there is no free flight to fit; capsule fit says so,
// exits 1 and writes no robot file.
TEST(CapsuleFit, TheRealF450LogHasNoFreeFlightToFit) {
  CAPSULE_SHARED_FILE_OR_SKIP(log, "logs/px4_f450_hops.ulg");
  const std::string quad = std::string(CAPSULE_SOURCE_DIR) + "/robot/examples/quad_f450.yaml";
  const std::string out = std::string(CAPSULE_BINARY_DIR) + "/cmd_fit_f450.yaml";
  std::remove(out.c_str());
  const RunResult r = Capsule("fit --log " + log + " --robot " + quad + " --out " + out + " 2>&1 #");
  EXPECT_EQ(r.code, 1) << r.out;
  EXPECT_NE(r.out.find("of free flight usable"), std::string::npos) << r.out;
  EXPECT_FALSE(std::ifstream(out).good());
  // --json prints the verdict as one object, with the segmentation along the log.
  const RunResult j = Capsule("fit --json --log " + log + " --robot " + quad + " --out " + out);
  EXPECT_EQ(j.code, 1) << j.out;
  const auto o = nlohmann::json::parse(j.out);
  EXPECT_EQ(o["status"], "not_enough_data");
  EXPECT_TRUE(o["out"].is_null());
  EXPECT_EQ(o["phases"]["seconds"]["air_s"].get<double>(), 0.0);
  EXPECT_GT(o["phases"]["seconds"]["ground_s"].get<double>(), 1.0);
  EXPECT_FALSE(o["phases"]["spans"].empty());
  EXPECT_FALSE(std::ifstream(out).good());
}

// A flight whose accelerometer reads 3 m/s^2 more along x than the body feels (a force the
// model lacks): the fitted bias is far beyond a sensor's offset, so the fit fails with its
// reason, exits 1 and writes neither the robot file nor a picture. Only the first 8 s of
// the 10 s log are fitted (--window), and the JSON says so.
TEST(CapsuleFit, AnImpossibleBiasIsAFailedFitWithItsReason) {
  const std::string csv = std::string(CAPSULE_BINARY_DIR) + "/cmd_fit_bias.csv";
  const std::string out = std::string(CAPSULE_BINARY_DIR) + "/cmd_fit_bias.yaml";
  const std::string png = std::string(CAPSULE_BINARY_DIR) + "/cmd_fit_bias.png";
  std::remove(out.c_str());
  std::remove(png.c_str());
  capsule::sysid::testing::SimOptions o;
  o.duration_s = 10.0;
  capsule::sysid::LogSeries log = capsule::sysid::testing::Simulate(capsule::sysid::testing::Truth(), o);
  log.accel_mps2.values.col(0).array() += 3.0;
  capsule::sysid::testing::WriteCsv(log, csv);
  const RunResult r = Capsule("fit --json --window 0:8 --log " + csv + " --out " + out + " --png " + png);
  EXPECT_EQ(r.code, 1) << r.out;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["status"], "failed");
  EXPECT_NE(j["failure"].get<std::string>().find("accelerometer bias"), std::string::npos) << j["failure"];
  EXPECT_TRUE(j["out"].is_null());
  EXPECT_TRUE(j["png"].is_null());
  EXPECT_EQ(j["window_s"][1].get<double>(), 8.0);
  // The simulated flight is in the air from its first sample: the window is air, the
  // rest excluded (to a grid step of 2.5 ms).
  EXPECT_NEAR(j["phases"]["seconds"]["air_s"].get<double>(), 8.0, 0.01);
  EXPECT_NEAR(j["phases"]["seconds"]["excluded_s"].get<double>(), 2.0, 0.01);
  EXPECT_FALSE(std::ifstream(out).good());
  EXPECT_FALSE(std::ifstream(png).good());
  std::remove(csv.c_str());
}

TEST(CapsuleFit, AQuadrotorLogIsBadInputForTheBicopterModel) {
  const std::string path = std::string(CAPSULE_BINARY_DIR) + "/cmd_fit_quad.csv";
  {
    std::ofstream f(path);
    f << "t_s,mode,gyro_x_rad_s,gyro_y_rad_s,gyro_z_rad_s,accel_x_mps2,accel_y_mps2,accel_z_mps2\n0,air,0,0,0,0,0,9.8\n";
  }
  const RunResult r = Capsule("fit --log " + path + " --out /tmp/never.yaml");
  EXPECT_EQ(r.code, 2);
  // An unwritable picture is bad input, named before the fit.
  // (stderr into the captured output; the '#' comments out Capsule()'s own redirection.)
  const RunResult png = Capsule("fit --log " + path + " --out /tmp/never.yaml --png /nonexistent_dir/fit.png 2>&1 #");
  EXPECT_EQ(png.code, 2);
  EXPECT_NE(png.out.find("/nonexistent_dir/fit.png: cannot write the file"), std::string::npos) << png.out;
  // A payload change that is not T_S:KG is bad input, named.
  const RunResult payload = Capsule("fit --log " + path + " --out /tmp/never.yaml --payload-change 12kg 2>&1 #");
  EXPECT_EQ(payload.code, 2);
  EXPECT_NE(payload.out.find("--payload-change '12kg': expected T_S:KG"), std::string::npos) << payload.out;
  const RunResult window = Capsule("fit --log " + path + " --out /tmp/never.yaml --window 5:2 2>&1 #");
  EXPECT_EQ(window.code, 2);
  EXPECT_NE(window.out.find("--window '5:2': expected T0:T1"), std::string::npos) << window.out;
  // --json prints one object on bad input too.
  const RunResult bad_json = Capsule("fit --json --log " + path + " --out /tmp/never.yaml");
  EXPECT_EQ(bad_json.code, 2);
  const auto j = nlohmann::json::parse(bad_json.out);
  EXPECT_EQ(j["status"], "bad_input");
  EXPECT_EQ(j["exit_code"], 2);
  EXPECT_FALSE(j["failure"].get<std::string>().empty());
  // So does a robot file that cannot be read (the error names the file).
  const std::string bad_robot = std::string(CAPSULE_BINARY_DIR) + "/cmd_fit_bad_robot.yaml";
  {
    std::ofstream f(bad_robot);
    f << "rotors:\n  max_thrust_n: -1\n";
  }
  const RunResult robot_json = Capsule("fit --json --log " + path + " --robot " + bad_robot + " --out /tmp/never.yaml");
  EXPECT_EQ(robot_json.code, 2);
  const auto rj = nlohmann::json::parse(robot_json.out);
  EXPECT_EQ(rj["status"], "bad_input");
  EXPECT_NE(rj["failure"].get<std::string>().find("cmd_fit_bad_robot.yaml"), std::string::npos) << rj["failure"];
  std::remove(bad_robot.c_str());
  std::remove(path.c_str());
}

}  // namespace
