// trajectory.json: the writer and the reader give back every value, a setpoint-only
// file reads, and errors name the file and the key.
#include "capsule/formats/trajectory.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>

#include "support/test_text.h"

namespace capsule::formats {
namespace {

Trajectory Example() {
  Trajectory t;
  t.robot = "capsulebot";
  t.map = "x.bt";
  t.status = "solved";
  t.predicted_energy_j = 123.25;
  t.duration_s = 0.06;
  TrajectorySegment wheel;
  wheel.index = 0;
  wheel.mode = Mode::kWheel;
  wheel.duration_s = 0.02;
  wheel.predicted_energy_j = 0.5;
  wheel.solver = {"solved", 12, 0.125, 40, 30};
  WheelKnot w;
  w.p_WA_xy = {1, 2};
  w.speed_mps = 0.3;
  w.slope_rad = 0.1;
  w.wheel_cmd_rad_s = {2, 2.5};
  wheel.wheel_knots = {w, w};
  wheel.wheel_knots[1].t_s = 0.02;
  TrajectorySegment takeoff;
  takeoff.index = 1;
  takeoff.mode = Mode::kTakeoff;
  takeoff.t0_s = 0.04;
  takeoff.hold_s = 0.02;
  takeoff.duration_s = 0.02;
  takeoff.predicted_energy_j = 122.75;
  FlightKnot f;
  f.t_s = 0.04;
  f.p_WB = {1, 2, 0.3};
  f.q_WB = {0.5, 0.5, 0.5, 0.5};
  f.thrust_n = {9, 9.5};
  f.tilt_cmd_rad = {0.01, -0.01};
  takeoff.flight_knots = {f};
  t.segments = {wheel, takeoff};
  t.rate_hz = 50;
  for (int k = 0; k < 4; ++k) {
    Setpoint sp;
    sp.t_s = 0.02 * k;
    sp.mode = k < 2 ? Mode::kWheel : k == 2 ? Mode::kTransition : Mode::kTakeoff;
    sp.p_WA = {1 + 0.01 * k, 2, 0.14};
    sp.v_W = {0.3, 0, 0};
    sp.yaw_rad = 0.25;
    if (OnWheels(sp.mode)) sp.forward_speed_mps = 0.3, sp.yaw_rate_rad_s = -0.5;
    if (sp.mode != Mode::kWheel) sp.q_WB = {0.5, 0.5, 0.5, 0.5}, sp.thrust_n = 17.5, sp.w_WB_B = {0, 0, 0.1};
    t.setpoints.push_back(sp);
  }
  t.mode_switches = {{0, Mode::kWheel}, {0.02, Mode::kTransition}, {0.04, Mode::kTakeoff}};
  LabelSetpointSegments(&t);
  return t;
}

TEST(TrajectoryFile, WritingAndReadingGiveBackEveryValue) {
  const Trajectory t = Example();
  const std::string text = TrajectoryToJsonText(t);
  const Trajectory back = TrajectoryFromJsonText(text, "t.json");
  EXPECT_EQ(TrajectoryToJsonText(back), text);
  ASSERT_EQ(back.segments.size(), 2u);
  EXPECT_EQ(back.segments[0].solver.iterations, 12);
  EXPECT_EQ(back.segments[0].wheel_knots[1].wheel_cmd_rad_s, Eigen::Vector2d(2, 2.5));
  EXPECT_EQ(back.segments[1].flight_knots[0].thrust_n, Eigen::Vector2d(9, 9.5));
  EXPECT_EQ(back.segments[1].hold_s, 0.02);
  ASSERT_EQ(back.setpoints.size(), 4u);
  EXPECT_EQ(back.setpoints[2].mode, Mode::kTransition);
  EXPECT_EQ(back.setpoints[2].q_WB, Eigen::Vector4d(0.5, 0.5, 0.5, 0.5));
  EXPECT_EQ(back.setpoints[3].w_WB_B, Eigen::Vector3d(0, 0, 0.1));
  // Each setpoint belongs to the last segment that ended before it.
  EXPECT_EQ(back.setpoints[0].segment, 0);
  EXPECT_EQ(back.setpoints[1].segment, 1);
  EXPECT_EQ(back.setpoints[3].segment, 1);
  ASSERT_EQ(back.mode_switches.size(), 3u);
  EXPECT_EQ(back.mode_switches[1].to, Mode::kTransition);
  const std::string path = std::string(CAPSULE_BINARY_DIR) + "/formats_trajectory_test.json";
  WriteTrajectoryFile(t, path);
  EXPECT_EQ(TrajectoryToJsonText(ReadTrajectoryFile(path)), text);
  std::remove(path.c_str());
}

// A hand-written file: setpoints only; a transition item without an attitude stands
// level at its yaw.
TEST(TrajectoryFile, SetpointOnlyFilesRead) {
  const Trajectory t = TrajectoryFromJsonText(R"({"format": "capsule-trajectory", "version": 1,
    "setpoints": {"rate_hz": 50, "items": [
      {"t_s": 0, "mode": "wheel", "position_m": [0, 0, 0.14], "velocity_mps": [0, 0, 0], "yaw_rad": 0,
       "forward_speed_mps": 0, "yaw_rate_rad_s": 0},
      {"t_s": 0.5, "mode": "transition", "position_m": [0, 0, 0.14], "velocity_mps": [0, 0, 0], "yaw_rad": 1,
       "forward_speed_mps": 0, "yaw_rate_rad_s": 0}]}})",
                                              "h.json");
  EXPECT_TRUE(t.segments.empty());
  EXPECT_EQ(t.duration_s, 0.5);
  ASSERT_EQ(t.setpoints.size(), 2u);
  EXPECT_NEAR(t.setpoints[1].q_WB[0], std::cos(0.5), 1e-15);
  EXPECT_NEAR(t.setpoints[1].q_WB[3], std::sin(0.5), 1e-15);
  EXPECT_EQ(t.setpoints[1].segment, 0);
}

std::string ReadError(const std::string& text) {
  try {
    TrajectoryFromJsonText(text, "t.json");
  } catch (const TrajectoryFileError& e) {
    return e.what();
  }
  return "";
}

TEST(TrajectoryFile, ErrorsNameTheFileAndTheKey) {
  const std::string good = TrajectoryToJsonText(Example());
  auto replace = [&](const std::string& from, const std::string& to) {
    return test_support::ReplacedOnce(good, from, to);
  };
  EXPECT_NE(ReadError("{").find("t.json: not valid JSON"), std::string::npos);
  EXPECT_NE(ReadError(replace("\"capsule-trajectory\"", "\"other\"")).find("t.json: format"), std::string::npos);
  EXPECT_NE(ReadError(replace("\"thrust_n\": 17.5", "\"thrust_n\": \"x\"")).find("t.json: setpoints.items[2].thrust_n"),
            std::string::npos);
  EXPECT_NE(ReadError(replace("\"mode\": \"takeoff\"", "\"mode\": \"hold\"")).find("segments[1].mode: unknown mode 'hold'"),
            std::string::npos);
  EXPECT_NE(ReadError(replace("\"slope_rad\": 0.1", "\"slope\": 0.1")).find("segments[0].knots[0].state.slope_rad: missing"),
            std::string::npos);
  Trajectory late = Example();
  late.setpoints[1].t_s = 0;
  EXPECT_NE(ReadError(TrajectoryToJsonText(late)).find("t.json: setpoints.items[1].t_s: not after the previous"),
            std::string::npos);
  EXPECT_THROW(ReadTrajectoryFile("/nonexistent/t.json"), TrajectoryFileError);
}

}  // namespace
}  // namespace capsule::formats
