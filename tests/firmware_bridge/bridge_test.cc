// Frames, setpoint files and limits, message mapping, transports.
#include <gtest/gtest.h>

#include <cmath>
#include <thread>

#include "capsule/firmware_bridge/link.h"
#include "capsule/firmware_bridge/setpoint_messages.h"
#include "capsule/firmware_bridge/setpoints.h"
#include "capsule/firmware_bridge/transport.h"
#include "capsule/robot/robot_file.h"

namespace capsule::firmware_bridge {
namespace {

using formats::Setpoint;

Vec3 Rotate(const Quat& q, const Vec3& v) {
  const double w = q[0], x = q[1], y = q[2], z = q[3];
  const double R[3][3] = {{1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)},
                          {2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)},
                          {2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)}};
  return {R[0][0] * v[0] + R[0][1] * v[1] + R[0][2] * v[2],
          R[1][0] * v[0] + R[1][1] * v[1] + R[1][2] * v[2],
          R[2][0] * v[0] + R[2][1] * v[1] + R[2][2] * v[2]};
}

TEST(FramesTest, MapAndBodyVectorsMapToNedAndFrd) {
  const Vec3 up_W{0, 0, 1};
  EXPECT_EQ(WorldToNed(up_W), (Vec3{0, 0, -1}));
  const Vec3 left_B{0, 1, 0};
  EXPECT_EQ(BodyFluToFrd(left_B), (Vec3{0, -1, 0}));
  EXPECT_EQ(NedToWorld(WorldToNed({1, 2, 3})), (Vec3{1, 2, 3}));
  // A yaw of +30 deg about z_W (towards +y_W, west) is -30 deg in NED.
  EXPECT_DOUBLE_EQ(WorldYawToNed(0.5), -0.5);
}

TEST(FramesTest, AttitudeConversionCommutesWithRotation) {
  // R_NED_FRD (S v_B) must equal S (R_WB v_B) for any v_B: the quaternion map is right.
  const Quat q_WB = EulerZyxToQuat({0.3, -0.4, 1.1});
  const Quat q_NF = WorldBodyToNedFrd(q_WB);
  for (const Vec3& v_B : {Vec3{1, 0, 0}, Vec3{0, 1, 0}, Vec3{0.2, -0.7, 0.5}}) {
    const Vec3 a = Rotate(q_NF, BodyFluToFrd(v_B));
    const Vec3 b = WorldToNed(Rotate(q_WB, v_B));
    for (int i = 0; i < 3; ++i) EXPECT_NEAR(a[i], b[i], 1e-12);
  }
  const Vec3 rpy = QuatToEulerZyx(EulerZyxToQuat({0.1, 0.2, -2.5}));
  EXPECT_NEAR(rpy[0], 0.1, 1e-12);
  EXPECT_NEAR(rpy[1], 0.2, 1e-12);
  EXPECT_NEAR(rpy[2], -2.5, 1e-12);
  EXPECT_NEAR(TiltAngle(EulerZyxToQuat({0.0, 0.5, 1.0})), 0.5, 1e-12);
}

const char* kTrajectory = R"({
  "format": "capsule-trajectory", "version": 1, "robot": "capsulebot", "status": "solved",
  "setpoints": {"rate_hz": 50, "items": [
    {"t_s": 0.0, "mode": "wheel", "position_m": [0, 0, 0.14], "velocity_mps": [0, 0, 0],
     "yaw_rad": 0.0, "forward_speed_mps": 0.0, "yaw_rate_rad_s": 0.0},
    {"t_s": 0.02, "mode": "air", "position_m": [0, 0, 0.2], "velocity_mps": [1, 0, 0],
     "yaw_rad": 0.1, "attitude_wxyz": [1, 0, 0, 0], "thrust_n": 17.7,
     "body_rates_rad_s": [0, 0, 0.1]}]}})";

SetpointSequence SequenceOfText(const std::string& text, const std::string& origin) {
  return SequenceFrom(formats::TrajectoryFromJsonText(text, origin));
}

bool SameSetpoint(const formats::Setpoint& a, const formats::Setpoint& b) {
  return a.t_s == b.t_s && a.mode == b.mode && a.p_WA == b.p_WA && a.v_W == b.v_W && a.yaw_rad == b.yaw_rad &&
         a.forward_speed_mps == b.forward_speed_mps && a.yaw_rate_rad_s == b.yaw_rate_rad_s &&
         a.forward_accel_mps2 == b.forward_accel_mps2 && a.q_WB == b.q_WB && a.thrust_n == b.thrust_n &&
         a.w_WB_B == b.w_WB_B;
}

TEST(SetpointsTest, ReadsTrajectoryJson) {
  const formats::Trajectory t = formats::TrajectoryFromJsonText(kTrajectory, "t.json");
  const SetpointSequence s = SequenceFrom(t);
  EXPECT_EQ(s.rate_hz, 50);
  ASSERT_EQ(s.items.size(), 2u);
  EXPECT_EQ(s.items[1].mode, formats::Mode::kAir);
  EXPECT_EQ(s.items[1].thrust_n, 17.7);
  EXPECT_EQ(s.items[1].w_WB_B[2], 0.1);
  EXPECT_EQ(s.items[0].p_WA[2], 0.14);
  const SetpointSequence back = SequenceOfText(formats::TrajectoryToJsonText(t), "again");
  EXPECT_TRUE(SameSetpoint(back.items[0], s.items[0]) && SameSetpoint(back.items[1], s.items[1]));
}

// trajectory.json has no acceleration: a wheel item's forward acceleration is the
// difference to the next wheel item; the last of a wheel run, and air items, get 0.
TEST(SetpointsTest, DerivesTheForwardAccelerationFromTheNextWheelItem) {
  const char* text = R"({
  "format": "capsule-trajectory", "version": 1,
  "setpoints": {"rate_hz": 50, "items": [
    {"t_s": 0.0, "mode": "wheel", "position_m": [0, 0, 0.14], "velocity_mps": [0, 0, 0],
     "yaw_rad": 0.0, "forward_speed_mps": 0.0, "yaw_rate_rad_s": 0.0},
    {"t_s": 0.02, "mode": "wheel", "position_m": [0, 0, 0.14], "velocity_mps": [0.01, 0, 0],
     "yaw_rad": 0.0, "forward_speed_mps": 0.01, "yaw_rate_rad_s": 0.0},
    {"t_s": 0.06, "mode": "transition", "position_m": [0, 0, 0.14], "velocity_mps": [0.03, 0, 0],
     "yaw_rad": 0.0, "forward_speed_mps": 0.03, "yaw_rate_rad_s": 0.0},
    {"t_s": 0.08, "mode": "takeoff", "position_m": [0, 0, 0.2], "velocity_mps": [0, 0, 0.1],
     "yaw_rad": 0.0, "attitude_wxyz": [1, 0, 0, 0], "thrust_n": 17.7,
     "body_rates_rad_s": [0, 0, 0]}]}})";
  const SetpointSequence s = SequenceOfText(text, "t.json");
  ASSERT_EQ(s.items.size(), 4u);
  EXPECT_NEAR(s.items[0].forward_accel_mps2, 0.5, 1e-12);
  EXPECT_NEAR(s.items[1].forward_accel_mps2, 0.5, 1e-12);  // over 0.04 s
  EXPECT_EQ(s.items[2].forward_accel_mps2, 0.0);           // the next one flies
  EXPECT_EQ(s.items[3].forward_accel_mps2, 0.0);
}

TEST(SetpointsTest, ErrorsNameTheItemAndKey) {
  std::string bad = kTrajectory;
  bad.replace(bad.find("17.7"), 4, "\"x\"");
  try {
    SequenceOfText(bad, "t.json");
    FAIL() << "no error";
  } catch (const formats::TrajectoryFileError& e) {
    EXPECT_NE(std::string(e.what()).find("t.json: setpoints.items[1].thrust_n"), std::string::npos)
        << e.what();
  }
  std::string no_mode = kTrajectory;
  no_mode.replace(no_mode.find("\"air\""), 5, "\"swim\"");
  EXPECT_THROW(SequenceOfText(no_mode, "t.json"), formats::TrajectoryFileError);
  EXPECT_THROW(SequenceOfText("{", "t.json"), formats::TrajectoryFileError);
  EXPECT_THROW(formats::ReadTrajectoryFile("/nonexistent/t.json"), formats::TrajectoryFileError);
}

TEST(SetpointsTest, LimitsNameTheSetpoint) {
  const robot::Robot robot = robot::LoadRobot("");
  const SetpointLimits limits = LimitsFrom(robot, BridgeConfigFrom(robot));
  EXPECT_DOUBLE_EQ(limits.max_thrust_n, 2 * robot.rotors.max_thrust_n);
  EXPECT_DOUBLE_EQ(limits.max_wheel_speed_mps, robot.servos.speed_limit_rad_s * robot.geometry.wheel_radius_m);
  SetpointSequence s = SequenceOfText(kTrajectory, "t.json");
  EXPECT_EQ(CheckLimits(s, limits).status, LimitStatus::kWithinLimits);
  s.items[1].thrust_n = 60;                                   // above 54 N
  s.items[1].q_WB = EulerZyxToQuat({0.0, 0.7, 0.0});          // 40 deg > 30 deg
  s.items[0].forward_speed_mps = 1.5;                         // above 0.98 m/s
  const LimitReport r = CheckLimits(s, limits);
  ASSERT_EQ(r.status, LimitStatus::kViolated);
  ASSERT_EQ(r.violations.size(), 3u);
  EXPECT_EQ(r.violations[0].index, 0u);
  EXPECT_EQ(r.violations[1].index, 1u);
  EXPECT_NE(r.Summary().find("setpoint 1 (t = 0.02 s): thrust_n 60 outside [0, 54]"), std::string::npos)
      << r.Summary();
  s = SequenceOfText(kTrajectory, "t.json");
  s.items[1].p_WA = {1, 0, 0.2};  // a 1 m jump in 20 ms
  EXPECT_NE(CheckLimits(s, limits).Summary().find("jump of"), std::string::npos);
}

TEST(SetpointMessagesTest, AirAndWheelSetpointsSurviveTheMapping) {
  Setpoint air;
  air.mode = formats::Mode::kAir;
  air.p_WA = {1.5, 2.0, 1.2};
  air.v_W = {0.5, -0.25, 0.1};
  air.yaw_rad = 0.75;
  air.q_WB = EulerZyxToQuat({0.1, -0.2, 0.75});
  air.thrust_n = 17.7;
  air.w_WB_B = {0.1, 0.2, 0.3};
  const auto pos = PositionTargetFor(air, 10, 1, 1);
  EXPECT_EQ(pos.coordinate_frame, mav::kFrameLocalNed);
  EXPECT_FLOAT_EQ(pos.y, -2.0f);
  EXPECT_FLOAT_EQ(pos.z, -1.2f);
  const auto att = AttitudeTargetFor(air, 54.0, 10, 1, 1);
  EXPECT_NEAR(att.thrust, 17.7 / 54.0, 1e-7);
  Setpoint back;
  back.mode = formats::Mode::kAir;
  ApplyPositionTarget(pos, &back);
  ApplyAttitudeTarget(att, 54.0, &back);
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(back.p_WA[i], air.p_WA[i], 1e-6);
    EXPECT_NEAR(back.v_W[i], air.v_W[i], 1e-6);
    EXPECT_NEAR(back.w_WB_B[i], air.w_WB_B[i], 1e-6);
  }
  for (int i = 0; i < 4; ++i) EXPECT_NEAR(back.q_WB[i], air.q_WB[i], 1e-6);
  EXPECT_NEAR(back.yaw_rad, 0.75, 1e-6);
  EXPECT_NEAR(back.thrust_n, 17.7, 1e-5);

  Setpoint wheel;
  wheel.forward_speed_mps = 0.5;
  wheel.yaw_rate_rad_s = 0.3;
  wheel.forward_accel_mps2 = -0.25;
  const auto w = PositionTargetFor(wheel, 11, 1, 1);
  EXPECT_EQ(w.coordinate_frame, mav::kFrameBodyNed);
  EXPECT_FLOAT_EQ(w.yaw_rate, -0.3f);
  EXPECT_EQ(w.type_mask & kIgnoreAcceleration, 0);
  EXPECT_FLOAT_EQ(w.afx, -0.25f);
  Setpoint wb;
  ApplyPositionTarget(w, &wb);
  EXPECT_NEAR(wb.forward_speed_mps, 0.5, 1e-7);
  EXPECT_NEAR(wb.yaw_rate_rad_s, 0.3, 1e-7);
  EXPECT_NEAR(wb.forward_accel_mps2, -0.25, 1e-7);
  // A ground station that sends no acceleration gives no speed preview.
  auto without = w;
  without.type_mask |= kIgnoreAcceleration;
  ApplyPositionTarget(without, &wb);
  EXPECT_EQ(wb.forward_accel_mps2, 0.0);

  const MissionItemInt item = MissionItemFor(air, 4, 1, 1);
  EXPECT_EQ(item.x, 15000);
  EXPECT_EQ(item.y, -20000);
  const Setpoint from_item = SetpointFromMissionItem(item);
  EXPECT_EQ(from_item.mode, formats::Mode::kAir);
  EXPECT_NEAR(from_item.p_WA[1], 2.0, 1e-4);
  EXPECT_NEAR(from_item.thrust_n, 17.7, 1e-5);
}

// A sequence with every field set: wheel items turning, an air item tilted and rotating.
SetpointSequence FullSequence() {
  SetpointSequence seq;
  seq.rate_hz = 50;
  for (int i = 0; i < 6; ++i) {
    Setpoint s;
    s.t_s = 0.02 * i + 1.0 / 3;
    s.mode = i < 2 ? formats::Mode::kWheel : i == 2 ? formats::Mode::kTransition
             : i == 3 ? formats::Mode::kTakeoff : i == 4 ? formats::Mode::kAir : formats::Mode::kLanding;
    s.p_WA = {10.123456 + 0.01 * i, -2.345678, 1.14 + 0.1 * i};
    s.v_W = {0.4123, -0.0371 * i, 0.1234567};
    s.yaw_rad = 0.25 + 0.1 * i;
    if (formats::IsFlight(s.mode)) {
      s.q_WB = EulerZyxToQuat({0.1 * i, -0.2, 0.25 + 0.1 * i});
      s.thrust_n = 17.6543;
      s.w_WB_B = {0.0123456, -0.3456789, 1.2345678};
    } else {
      s.forward_speed_mps = 0.3456;
      s.yaw_rate_rad_s = -0.123456;
    }
    seq.items.push_back(s);
  }
  return seq;
}

TEST(MissionEncodingTest, EverySetpointFieldSurvivesTheRoundTrip) {
  const SetpointSequence seq = FullSequence();
  const std::vector<MissionItemInt> items = MissionItemsFor(seq, 1, 1);
  ASSERT_EQ(items.size(), 2u * 3 + 3u * 3);  // wheel, wheel, transition: 2; air items: 3
  for (size_t i = 0; i < items.size(); ++i) EXPECT_EQ(items[i].seq, i);
  EXPECT_EQ(items[0].command, mav::kCmdNavWaypoint);
  EXPECT_EQ(items[1].command, mav::kCmdUser1);
  EXPECT_EQ(items[8].command, mav::kCmdUser2);
  EXPECT_EQ(items[8].frame, mav::kFrameBodyFrd);
  const MissionDecode d = DecodeMission(items);
  ASSERT_EQ(d.status, MissionDecodeStatus::kOk) << d.message;
  ASSERT_EQ(d.sequence.items.size(), seq.items.size());
  EXPECT_NEAR(d.sequence.rate_hz, 50, 1e-3);
  // Resolution: float32 (relative 6e-8), positions 0.1 mm, roll/pitch rates 1e-6 rad/s.
  for (size_t k = 0; k < seq.items.size(); ++k) {
    const Setpoint& a = seq.items[k];
    const Setpoint& b = d.sequence.items[k];
    EXPECT_EQ(b.mode, a.mode) << k;
    EXPECT_NEAR(b.t_s, a.t_s, 1e-7) << k;
    EXPECT_NEAR(b.yaw_rad, a.yaw_rad, 1e-6) << k;
    for (int j = 0; j < 3; ++j) {
      EXPECT_NEAR(b.p_WA[j], a.p_WA[j], j < 2 ? 5e-5 : 1e-6) << k;
      EXPECT_NEAR(b.v_W[j], a.v_W[j], 1e-7) << k;
      EXPECT_NEAR(b.w_WB_B[j], a.w_WB_B[j], 1e-6) << k;
    }
    EXPECT_NEAR(b.forward_speed_mps, a.forward_speed_mps, 1e-7) << k;
    EXPECT_NEAR(b.yaw_rate_rad_s, a.yaw_rate_rad_s, 1e-7) << k;
    EXPECT_NEAR(b.thrust_n, a.thrust_n, 1e-5) << k;
    if (formats::IsFlight(a.mode)) {
      for (int j = 0; j < 4; ++j) EXPECT_NEAR(b.q_WB[j], a.q_WB[j], 1e-7) << k;
    }
  }
  // Encoding the decoded sequence gives the same items, bit for bit.
  const std::vector<MissionItemInt> again = MissionItemsFor(d.sequence, 1, 1);
  ASSERT_EQ(again.size(), items.size());
  for (size_t i = 0; i < items.size(); ++i) EXPECT_TRUE(SameMissionItem(again[i], items[i])) << i;
}

TEST(MissionEncodingTest, PlainWaypointsAndMalformedMissions) {
  // Waypoints only (another ground station's mission): velocity and yaw rate from the
  // differences, level attitude at the yaw.
  SetpointSequence seq;
  seq.rate_hz = 10;
  for (int i = 0; i < 3; ++i) {
    Setpoint s;
    s.t_s = 0.1 * i;
    s.mode = formats::Mode::kAir;
    s.p_WA = {0.05 * i, 0, 1};
    s.yaw_rad = 0.02 * i;
    seq.items.push_back(s);
  }
  std::vector<MissionItemInt> plain;
  for (size_t i = 0; i < seq.items.size(); ++i) plain.push_back(MissionItemFor(seq.items[i], static_cast<uint16_t>(i), 1, 1));
  const MissionDecode d = DecodeMission(plain);
  ASSERT_EQ(d.status, MissionDecodeStatus::kOk) << d.message;
  EXPECT_NEAR(d.sequence.items[0].v_W[0], 0.5, 1e-4);
  EXPECT_NEAR(d.sequence.items[0].yaw_rate_rad_s, 0.2, 1e-4);
  EXPECT_NEAR(TiltAngle(d.sequence.items[1].q_WB), 0, 1e-9);

  std::vector<MissionItemInt> bad = MissionItemsFor(seq, 1, 1);
  std::swap(bad[0], bad[1]);
  MissionDecode e = DecodeMission(bad);
  EXPECT_EQ(e.status, MissionDecodeStatus::kMalformed);
  EXPECT_NE(e.message.find("mission item 0: command 31010 before any waypoint"), std::string::npos) << e.message;
  bad = MissionItemsFor(seq, 1, 1);
  bad[3].command = 22;  // MAV_CMD_NAV_TAKEOFF
  e = DecodeMission(bad);
  EXPECT_NE(e.message.find("mission item 3: command 22 is not a setpoint item"), std::string::npos) << e.message;
  bad = MissionItemsFor(seq, 1, 1);
  bad[0].param2 = 7;
  e = DecodeMission(bad);
  EXPECT_NE(e.message.find("is not a mode index"), std::string::npos) << e.message;
  // 65535 items at most: 32768 wheel setpoints need 65536.
  SetpointSequence big;
  big.items.resize(32768);
  EXPECT_THROW(MissionItemsFor(big, 1, 1), std::length_error);
}

TEST(BridgeConfigTest, LimitsAndTimeoutsComeFromTheRobotFile) {
  const robot::Robot r = robot::LoadRobot("", {"bridge.max_setpoint_jump_m=0.2", "bridge.link_timeout_s=1.5",
                                               "servos.speed_limit_rad_s=5", "servos.rate_limit_deg_s=250",
                                               "rotors.max_thrust_n=30"});
  const BridgeConfig c = BridgeConfigFrom(r);
  EXPECT_DOUBLE_EQ(c.max_setpoint_jump_m, 0.2);
  EXPECT_DOUBLE_EQ(c.link_timeout_s, 1.5);
  EXPECT_DOUBLE_EQ(c.prestream_s, 1.0);
  const SetpointLimits l = LimitsFrom(r, c);
  EXPECT_DOUBLE_EQ(l.max_setpoint_jump_m, 0.2);
  EXPECT_DOUBLE_EQ(l.max_wheel_speed_mps, 5 * 0.14);
  EXPECT_DOUBLE_EQ(l.max_thrust_n, 60);
}

TEST(TransportTest, UdpListenerAnswersTheSender) {
  auto vehicle = UdpTransport::Listen("127.0.0.1", 0);
  auto ground = UdpTransport::Connect("127.0.0.1", vehicle->local_port());
  const uint8_t hello[] = {1, 2, 3};
  EXPECT_FALSE(vehicle->Send(hello, 3)) << "nobody to answer yet";
  ASSERT_TRUE(ground->Send(hello, 3));
  uint8_t buf[16];
  ASSERT_EQ(vehicle->Receive(buf, sizeof(buf), 2.0), 3u);
  const uint8_t answer[] = {9, 8};
  ASSERT_TRUE(vehicle->Send(answer, 2));
  ASSERT_EQ(ground->Receive(buf, sizeof(buf), 2.0), 2u);
  EXPECT_EQ(buf[0], 9);
  EXPECT_EQ(ground->Receive(buf, sizeof(buf), 0.01), 0u);
  EXPECT_THROW(ParseHostPort("localhost"), std::invalid_argument);
  EXPECT_THROW(ParseHostPort("h:99999"), std::invalid_argument);
  EXPECT_EQ(ParseHostPort("127.0.0.1:14550").second, 14550);
}

TEST(TransportTest, SerialOverPseudoTerminalCarriesFrames) {
  PseudoTerminal pty;
  auto serial = SerialTransport::Open(pty.slave_path(), 57600);
  EXPECT_NE(serial->Describe().find("57600 baud 8N1"), std::string::npos);
  Link ground(*serial, 255, 190);
  Link vehicle(pty.master(), 1, 1);
  for (int i = 0; i < 200; ++i) {
    Attitude a;
    a.time_boot_ms = static_cast<uint32_t>(i);
    ASSERT_TRUE(vehicle.Send(a));
  }
  Frame f;
  int got = 0;
  // Bounded: at most 200 frames or 2 s without one.
  while (got < 200 && ground.Poll(&f, 2.0)) {
    const auto a = Decode<Attitude>(f);
    ASSERT_TRUE(a.has_value());
    EXPECT_EQ(a->time_boot_ms, static_cast<uint32_t>(got));
    ++got;
  }
  EXPECT_EQ(got, 200);
  EXPECT_EQ(ground.received().lost, 0u);
  ASSERT_TRUE(ground.Send(Heartbeat{}));
  ASSERT_TRUE(vehicle.Poll(&f, 2.0));
  EXPECT_EQ(f.system_id, 255);
  EXPECT_THROW(SerialTransport::Open(pty.slave_path(), 12345), TransportError);
  EXPECT_THROW(SerialTransport::Open("/dev/nonexistent-tty", 57600), TransportError);
}

}  // namespace
}  // namespace capsule::firmware_bridge
