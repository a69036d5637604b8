// The vehicle endpoint and the ground side together: streaming, upload, link loss,
// interrupts, the setpoint failsafe and faults on a simulated link (simulated_link.h:
// one thread, a simulated clock, seeded faults, so that no figure depends on how the
// machine schedules threads); a serial pseudo-terminal and signing on real transports.
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <thread>

#include "capsule/firmware_bridge/crc.h"
#include "capsule/firmware_bridge/kinematic_backend.h"
#include "capsule/firmware_bridge/mission_client.h"
#include "capsule/firmware_bridge/setpoint_messages.h"
#include "capsule/firmware_bridge/streamer.h"
#include "capsule/firmware_bridge/vehicle.h"
#include "capsule/robot/robot_file.h"
#include "simulated_link.h"

namespace capsule::firmware_bridge {
namespace {

using formats::Setpoint;

constexpr double kPi = 3.14159265358979323846;

// A vehicle on 127.0.0.1 (OS-chosen port), served by a thread for at most max_s.
class VehicleThread {
 public:
  explicit VehicleThread(VehicleOptions options, double max_s = 60)
      : transport_(UdpTransport::Listen("127.0.0.1", 0)),
        backend_({0, 0, 0.14}, 0.0, 0.4),
        endpoint_(*transport_, backend_, options) {
    thread_ = std::thread([this, max_s] { endpoint_.Run(stop_, max_s); });
  }
  ~VehicleThread() { Stop(); }
  void Stop() {
    stop_ = true;
    if (thread_.joinable()) thread_.join();
  }
  uint16_t port() const { return transport_->local_port(); }
  const UdpTransport& transport() const { return *transport_; }
  VehicleEndpoint& endpoint() { return endpoint_; }
  VehicleState state() const { return backend_.State(); }

 private:
  std::unique_ptr<UdpTransport> transport_;
  KinematicBackend backend_;
  VehicleEndpoint endpoint_;
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

// A kinematic vehicle behind an endpoint on a simulated link: the ground's waits run it.
class LinkedVehicle {
 public:
  explicit LinkedVehicle(const VehicleOptions& options, const testing::LinkFaults& faults = {}, unsigned seed = 1)
      : link_(0.001, faults, seed), backend_({0, 0, 0.14}, 0.0, 0.4), endpoint_(link_.vehicle(), backend_, options) {
    link_.ServeVehicle([this] { endpoint_.Service(); });
  }
  Transport& ground() { return link_.ground(); }
  testing::SimulatedLink& link() { return link_; }
  // The vehicle goes silent: no frame is answered, nothing is sent.
  void Silence() { link_.ServeVehicle({}); }
  VehicleEndpoint& endpoint() { return endpoint_; }
  VehicleState state() const { return backend_.State(); }

 private:
  testing::SimulatedLink link_;
  KinematicBackend backend_;
  VehicleEndpoint endpoint_;
};

// Hand-written sequence at rate_hz: 1 s rolling forward at 0.4 m/s while turning at
// 0.2 rad/s, 0.4 s of transition (stopped), then 1 s of flight climbing to 0.64 m.
SetpointSequence HandWrittenSequence(double rate_hz) {
  SetpointSequence s;
  s.rate_hz = rate_hz;
  const double dt = 1 / rate_hz;
  double x = 0, y = 0, yaw = 0, t = 0;
  const double v = 0.4, r = 0.2;
  for (; t < 1.0 - 1e-9; t += dt) {
    Setpoint p;
    p.t_s = t;
    p.mode = formats::Mode::kWheel;
    p.p_WA = {x, y, 0.14};
    p.v_W = {v * std::cos(yaw), v * std::sin(yaw), 0};
    p.yaw_rad = yaw;
    p.forward_speed_mps = v;
    p.yaw_rate_rad_s = r;
    s.items.push_back(p);
    x += v / r * (std::sin(yaw + r * dt) - std::sin(yaw));
    y += v / r * (std::cos(yaw) - std::cos(yaw + r * dt));
    yaw += r * dt;
  }
  for (const double t_end = t + 0.4; t < t_end - 1e-9; t += dt) {
    Setpoint p;
    p.t_s = t;
    p.mode = formats::Mode::kTransition;
    p.p_WA = {x, y, 0.14};
    p.yaw_rad = yaw;
    s.items.push_back(p);
  }
  const double t_air = t;
  for (const double t_end = t + 1.0; t < t_end - 1e-9; t += dt) {
    Setpoint p;
    p.t_s = t;
    p.mode = formats::Mode::kAir;
    p.p_WA = {x, y, 0.14 + 0.5 * (t - t_air)};
    p.v_W = {0, 0, 0.5};
    p.yaw_rad = yaw;
    p.q_WB = {std::cos(yaw / 2), 0, 0, std::sin(yaw / 2)};
    p.thrust_n = 1.8 * 9.80665;
    s.items.push_back(p);
  }
  return s;
}

const robot::Robot& DefaultRobot() {
  static const robot::Robot robot = robot::LoadRobot("");
  return robot;
}

StreamOptions FastOptions() {
  StreamOptions o = StreamOptionsFrom(DefaultRobot());
  o.config.prestream_s = 0.2;
  o.config.heartbeat_wait_s = 5;
  o.config.command_timeout_s = 0.1;
  o.command_retries = 10;
  return o;
}

VehicleOptions FastVehicle() {
  VehicleOptions v = VehicleOptionsFrom(DefaultRobot());
  v.bridge.heartbeat_rate_hz = 10;
  v.bridge.telemetry_rate_hz = 50;
  v.bridge.mission_timeout_s = 0.01;
  v.mission_retries = 400;
  return v;
}

// The signing tests' shared key, and FastVehicle() signing with it.
const SigningKey& VehicleKey() {
  static const SigningKey key = KeyFromPassphrase("capsule vehicle key");
  return key;
}
VehicleOptions SignedFastVehicle() {
  VehicleOptions v = FastVehicle();
  v.signing_key = VehicleKey();
  return v;
}

SetpointLimits DefaultLimits() { return LimitsFrom(DefaultRobot(), BridgeConfigFrom(DefaultRobot())); }

MissionOptions FastMission() {
  MissionOptions o = MissionOptionsFrom(DefaultRobot());
  o.timeout_s = 0.05;
  return o;
}

// Frames from the vehicle until `done` says so or wait_s has passed on the link's
// clock; true when done.
template <class Done>
bool WaitFor(Link& link, double wait_s, Done done) {
  Frame f;
  const double end = link.Now() + wait_s;
  while (link.Now() < end) {
    if (link.Poll(&f, 0.01) && done(f)) return true;
  }
  return false;
}

TEST(EndToEndTest, StreamsAHandWrittenSequenceAndTheVehicleTracksIt) {
  LinkedVehicle vehicle(FastVehicle());
  Link link(vehicle.ground(), 255, 190);
  const SetpointSequence seq = HandWrittenSequence(50);
  std::atomic<bool> interrupt{false};
  std::vector<std::string> progress;
  const StreamResult r = StreamSetpoints(link, seq, DefaultLimits(), FastOptions(), interrupt,
                                         [&](const std::string& l) { progress.push_back(l); });
  ASSERT_EQ(r.status, StreamStatus::kCompleted) << r.Summary();
  EXPECT_EQ(r.sent, seq.items.size());
  EXPECT_EQ(r.acknowledged, r.sent) << r.Summary();
  EXPECT_EQ(r.commands_acknowledged, 3u) << "wheel, transition, air";
  EXPECT_EQ(r.late, 0u) << r.Summary();
  // The vehicle answers at the link's next step (1 ms).
  EXPECT_GT(r.rtt_mean_s, 0.0);
  EXPECT_LE(r.rtt_mean_s, 0.0011);
  EXPECT_GE(progress.size(), 1u);
  // The kinematic vehicle is where its setpoints say: every telemetry position lies on
  // the setpoint path, within a setpoint spacing (0.5 m/s x 20 ms = 1 cm: telemetry and
  // setpoints are not in phase) plus what the vehicle rolls on its 400 Hz steps between
  // the last wheel setpoint and the mode switch (0.4 m/s x 2.5 ms = 1 mm).
  ASSERT_GT(r.telemetry.size(), 80u);
  double worst = 0;
  for (const TelemetrySample& t : r.telemetry) {
    double nearest = 1e9;
    for (const Setpoint& sp : seq.items) {
      nearest = std::min(nearest, std::hypot(t.p_WA[0] - sp.p_WA[0], t.p_WA[1] - sp.p_WA[1], t.p_WA[2] - sp.p_WA[2]));
    }
    worst = std::max(worst, nearest);
  }
  EXPECT_LT(worst, 0.011) << "largest distance of a telemetry position from the setpoint path";
  std::cout << "[ stream ] largest distance from the setpoint path " << worst << " m\n";
  // The streamer's tracking figures are TrackingOf its telemetry.
  const Tracking tr = TrackingOf(seq, r.telemetry);
  EXPECT_EQ(r.tracking.max_m, tr.max_m);
  EXPECT_EQ(r.tracking.rms_m, tr.rms_m);
  EXPECT_EQ(r.tracking.wheel_samples, tr.wheel_samples);
  EXPECT_LE(r.tracking.rms_m, r.tracking.max_m);
  const VehicleState final_state = vehicle.state();
  EXPECT_NEAR(final_state.p_WA[2], seq.items.back().p_WA[2], 1e-6);
  EXPECT_EQ(vehicle.endpoint().stats().failsafes, 0u);
}

TEST(EndToEndTest, StreamsOverASerialPseudoTerminal) {
  PseudoTerminal pty;
  KinematicBackend backend({0, 0, 0.14}, 0.0, 0.4);
  VehicleEndpoint vehicle(pty.master(), backend, FastVehicle());
  std::atomic<bool> stop{false};
  std::thread th([&] { vehicle.Run(stop, 30); });
  auto serial = SerialTransport::Open(pty.slave_path(), 115200);
  Link link(*serial, 255, 190);
  const SetpointSequence seq = HandWrittenSequence(50);
  std::atomic<bool> interrupt{false};
  const StreamResult r = StreamSetpoints(link, seq, DefaultLimits(), FastOptions(), interrupt, {});
  stop = true;
  th.join();
  ASSERT_EQ(r.status, StreamStatus::kCompleted) << r.Summary();
  EXPECT_EQ(r.acknowledged, r.sent);
  EXPECT_EQ(r.frames_lost, 0u);
  EXPECT_NEAR(backend.State().p_WA[2], seq.items.back().p_WA[2], 0.02);
}

TEST(EndToEndTest, RefusesASequenceBreakingTheLimitsAndNamesTheSetpoint) {
  LinkedVehicle vehicle(FastVehicle());
  Link link(vehicle.ground(), 255, 190);
  SetpointSequence seq = HandWrittenSequence(50);
  seq.items[70].thrust_n = 80;
  std::atomic<bool> interrupt{false};
  const StreamResult r = StreamSetpoints(link, seq, DefaultLimits(), FastOptions(), interrupt, {});
  EXPECT_EQ(r.status, StreamStatus::kLimitsViolated);
  EXPECT_NE(r.message.find("setpoint 70"), std::string::npos) << r.message;
  EXPECT_EQ(link.frames_sent(), 0u);
}

TEST(EndToEndTest, ReportsLinkLossWhenTheVehicleGoesSilent) {
  LinkedVehicle vehicle(FastVehicle());
  Link link(vehicle.ground(), 255, 190);
  SetpointSequence seq = HandWrittenSequence(50);
  StreamOptions o = FastOptions();
  o.config.link_timeout_s = 0.3;
  o.progress_period_s = 0.5;
  std::atomic<bool> interrupt{false};
  // The vehicle goes silent once the timed stream runs (its first progress line, 0.5 s in).
  const StreamResult r = StreamSetpoints(link, seq, DefaultLimits(), o, interrupt,
                                         [&](const std::string&) { vehicle.Silence(); });
  EXPECT_EQ(r.status, StreamStatus::kLinkLost) << r.Summary();
  EXPECT_LT(r.sent, seq.items.size());
}

TEST(EndToEndTest, InterruptRequestsHoldFirst) {
  LinkedVehicle vehicle(FastVehicle());
  Link link(vehicle.ground(), 255, 190);
  std::atomic<bool> interrupt{false};
  StreamOptions o = FastOptions();
  o.progress_period_s = 0.5;
  // Ctrl-C while the timed stream runs (at its first progress line).
  const StreamResult r = StreamSetpoints(link, HandWrittenSequence(50), DefaultLimits(), o, interrupt,
                                         [&](const std::string&) { interrupt = true; });
  EXPECT_EQ(r.status, StreamStatus::kInterrupted);
  EXPECT_EQ(r.message, "hold acknowledged");
  EXPECT_EQ(vehicle.state().mode, formats::Mode::kHold);
}

TEST(EndToEndTest, VehicleLandsWhenSetpointsStopInTheAir) {
  VehicleOptions vo = FastVehicle();
  vo.bridge.setpoint_timeout_s = 0.2;
  LinkedVehicle vehicle(vo);
  Link link(vehicle.ground(), 255, 190);
  std::atomic<bool> interrupt{false};
  const StreamResult r = StreamSetpoints(link, HandWrittenSequence(50), DefaultLimits(),
                                         FastOptions(), interrupt, {});
  ASSERT_EQ(r.status, StreamStatus::kCompleted) << r.Summary();
  // After the stream ends at 0.64 m: the vehicle says it lands and descends (telemetry
  // below 0.64 - 0.1 m, 0.25 s at 0.4 m/s after the 0.2 s timeout).
  bool landing = false;
  const bool descended = WaitFor(link, 2.0, [&](const Frame& f) {
    if (auto hb = Decode<Heartbeat>(f)) landing = hb->custom_mode == CustomModeOf(formats::Mode::kLanding);
    const auto lp = Decode<LocalPositionNed>(f);
    return landing && lp && -lp->z < 0.64 - 0.1;
  });
  EXPECT_TRUE(descended);
  EXPECT_EQ(vehicle.state().mode, formats::Mode::kLanding);
  EXPECT_EQ(vehicle.endpoint().stats().failsafes, 1u);
}

// The hand-written sequence's roll alone (1 s at 0.4 m/s), and with `stop_s` at rest
// where it ends.
SetpointSequence RollSequence(double rate_hz, double stop_s) {
  SetpointSequence s = HandWrittenSequence(rate_hz);
  s.items.erase(std::remove_if(s.items.begin(), s.items.end(),
                               [](const Setpoint& p) { return p.mode != formats::Mode::kWheel; }),
                s.items.end());
  const Setpoint last = s.items.back();
  for (double t = 1 / rate_hz; t <= stop_s + 1e-9; t += 1 / rate_hz) {
    Setpoint p = last;
    p.t_s = last.t_s + t;
    p.v_W.setZero();
    p.forward_speed_mps = 0;
    p.yaw_rate_rad_s = 0;
    s.items.push_back(p);
  }
  return s;
}

// Streams `seq` and serves the vehicle 1 s past its setpoint timeout (0.2 s).
VehicleStats StreamAndWait(const SetpointSequence& seq, formats::Mode* mode) {
  VehicleOptions vo = FastVehicle();
  vo.bridge.setpoint_timeout_s = 0.2;
  LinkedVehicle vehicle(vo);
  Link link(vehicle.ground(), 255, 190);
  std::atomic<bool> interrupt{false};
  const StreamResult r = StreamSetpoints(link, seq, DefaultLimits(), FastOptions(), interrupt, {});
  EXPECT_EQ(r.status, StreamStatus::kCompleted) << r.Summary();
  WaitFor(link, 1.0, [](const Frame&) { return false; });
  *mode = vehicle.state().mode;
  return vehicle.endpoint().stats();
}

// A stream that ends on the wheels at rest has ended as commanded: the vehicle holds
// there and counts no failsafe.
TEST(EndToEndTest, VehicleHoldsWithoutAFailsafeWhenTheStreamEndsAtRestOnTheWheels) {
  formats::Mode mode = formats::Mode::kWheel;
  const VehicleStats st = StreamAndWait(RollSequence(50, 0.3), &mode);
  EXPECT_EQ(mode, formats::Mode::kHold);
  EXPECT_EQ(st.failsafes, 0u);
}

// Setpoints that stop while the vehicle rolls (a lost link): it holds, a failsafe.
TEST(EndToEndTest, VehicleHoldsAsAFailsafeWhenSetpointsStopWhileRolling) {
  formats::Mode mode = formats::Mode::kWheel;
  const VehicleStats st = StreamAndWait(RollSequence(50, 0), &mode);
  EXPECT_EQ(mode, formats::Mode::kHold);
  EXPECT_EQ(st.failsafes, 1u);
}

std::vector<MissionItemInt> Items(size_t n) {
  std::vector<MissionItemInt> items;
  for (size_t i = 0; i < n; ++i) {
    Setpoint s;
    s.t_s = 0.02 * static_cast<double>(i);
    s.mode = i % 3 == 0 ? formats::Mode::kAir : formats::Mode::kWheel;
    s.p_WA = {0.01 * static_cast<double>(i), std::sin(0.01 * static_cast<double>(i)), 1.0};
    s.thrust_n = 17.0 + 0.001 * static_cast<double>(i);
    s.forward_speed_mps = 0.5;
    s.yaw_rad = 0.001 * static_cast<double>(i);
    items.push_back(MissionItemFor(s, static_cast<uint16_t>(i), 1, 1));
  }
  return items;
}

TEST(EndToEndTest, UploadReadsBackIdentical) {
  LinkedVehicle vehicle(FastVehicle());
  Link link(vehicle.ground(), 255, 190);
  const auto items = Items(100);
  const MissionOptions o = FastMission();
  const MissionResult r = UploadAndVerify(link, items, o);
  EXPECT_EQ(r.status, MissionStatus::kVerified) << r.Summary();
  EXPECT_EQ(r.items, 100u);
  ASSERT_EQ(vehicle.endpoint().mission().size(), 100u);
  EXPECT_TRUE(SameMissionItem(vehicle.endpoint().mission()[57], items[57]));
}

TEST(EndToEndTest, VehicleFliesAnUploadedSequenceOnMissionStart) {
  LinkedVehicle vehicle(FastVehicle());
  Link link(vehicle.ground(), 255, 190);
  const SetpointSequence seq = HandWrittenSequence(50);
  const std::vector<MissionItemInt> items = MissionItemsFor(seq, 1, 1);
  const MissionOptions o = FastMission();
  ASSERT_EQ(UploadAndVerify(link, items, o).status, MissionStatus::kVerified);
  // What the vehicle holds decodes to the sequence sent (velocities, attitudes and body
  // rates included, to float resolution).
  const MissionDecode held = DecodeMission(vehicle.endpoint().mission());
  ASSERT_EQ(held.status, MissionDecodeStatus::kOk) << held.message;
  ASSERT_EQ(held.sequence.items.size(), seq.items.size());
  for (size_t k = 0; k < seq.items.size(); ++k) {
    const Setpoint& a = seq.items[k];
    const Setpoint& b = held.sequence.items[k];
    ASSERT_EQ(b.mode, a.mode) << k;
    for (int j = 0; j < 3; ++j) {
      EXPECT_NEAR(b.p_WA[j], a.p_WA[j], 5e-5) << k;
      EXPECT_NEAR(b.v_W[j], a.v_W[j], 1e-6) << k;
      EXPECT_NEAR(b.w_WB_B[j], a.w_WB_B[j], 1e-6) << k;
    }
    if (formats::IsFlight(a.mode)) {
      for (int j = 0; j < 4; ++j) EXPECT_NEAR(b.q_WB[j], a.q_WB[j], 1e-6) << k;
    }
    EXPECT_NEAR(b.yaw_rate_rad_s, a.yaw_rate_rad_s, 1e-6) << k;
    EXPECT_NEAR(formats::IsFlight(a.mode) ? b.thrust_n : b.forward_speed_mps,
                formats::IsFlight(a.mode) ? a.thrust_n : a.forward_speed_mps, 1e-5) << k;
  }
  const MissionResult start = StartMission(link, o);
  ASSERT_EQ(start.status, MissionStatus::kStarted) << start.Summary();
  // The sequence lasts 2.38 s; the vehicle then holds where it ended and says so.
  const bool flown = WaitFor(link, 5.0, [](const Frame& f) {
    const auto st = Decode<StatusText>(f);
    return st && st->Text().rfind("mission flown", 0) == 0;
  });
  EXPECT_TRUE(flown);
  const VehicleState s = vehicle.state();
  EXPECT_EQ(s.mode, formats::Mode::kHold);
  EXPECT_EQ(vehicle.endpoint().stats().missions_flown, 1u);
  // Wheel motion integrated from the uploaded speeds and yaw rates: the end point within 2 cm.
  const Vec3& end = seq.items.back().p_WA;
  EXPECT_NEAR(s.p_WA[0], end[0], 0.02);
  EXPECT_NEAR(s.p_WA[1], end[1], 0.02);
  EXPECT_NEAR(s.p_WA[2], end[2], 1e-3);
}

// The same sequence 2 m away from where the vehicle stands (0, 0, 0.14): the start is
// refused, the vehicle says why and does not move.
TEST(EndToEndTest, VehicleRefusesAMissionStartFarFromTheFirstSetpoint) {
  LinkedVehicle vehicle(FastVehicle());
  Link link(vehicle.ground(), 255, 190);
  SetpointSequence seq = HandWrittenSequence(50);
  for (Setpoint& s : seq.items) s.p_WA[0] += 2.0;
  const MissionOptions o = FastMission();
  ASSERT_EQ(UploadAndVerify(link, MissionItemsFor(seq, 1, 1), o).status, MissionStatus::kVerified);
  const MissionResult start = StartMission(link, o);
  EXPECT_EQ(start.status, MissionStatus::kRejected) << start.Summary();
  EXPECT_EQ(start.vehicle_text, "start refused: 2.00 m from setpoint 0 (max 0.50)");
  EXPECT_NE(start.Summary().find("start refused: 2.00 m"), std::string::npos) << start.Summary();
  EXPECT_EQ(vehicle.endpoint().stats().missions_flown, 0u);
  EXPECT_NEAR(vehicle.state().p_WA[0], 0.0, 1e-9);
}

TEST(FaultTest, UploadOf1000ItemsAt20PercentLossCompletesAndReadsBackIdentical) {
  LinkedVehicle vehicle(FastVehicle(), {0.2, 0.05, 0.05}, 42);
  Link link(vehicle.ground(), 255, 190);
  const auto items = Items(1000);
  MissionOptions o = FastMission();
  o.timeout_s = 0.005;
  o.retries = 400;
  const MissionResult r = UploadAndVerify(link, items, o);
  EXPECT_EQ(r.status, MissionStatus::kVerified) << r.Summary();
  // Each item's exchange crosses the link twice: about 1 - 0.8^2 = 36 % need a retry.
  EXPECT_GT(r.retransmissions, 400u) << r.Summary();
  EXPECT_GT(vehicle.link().dropped(), 500u);
  ASSERT_EQ(vehicle.endpoint().mission().size(), 1000u);
  EXPECT_TRUE(SameMissionItem(vehicle.endpoint().mission()[999], items[999]));
  std::cout << "[ upload ] " << r.Summary() << ", link dropped " << vehicle.link().dropped() << " of "
            << vehicle.link().relayed() << "\n";
}

TEST(FaultTest, StreamingAt10PercentLossKeepsGoingAndReportsTheLoss) {
  LinkedVehicle vehicle(FastVehicle(), {0.1, 0.02, 0.02}, 7);
  Link link(vehicle.ground(), 255, 190);
  const SetpointSequence seq = HandWrittenSequence(100);
  std::atomic<bool> interrupt{false};
  const StreamResult r = StreamSetpoints(link, seq, DefaultLimits(), FastOptions(), interrupt, {});
  ASSERT_EQ(r.status, StreamStatus::kCompleted) << r.Summary();
  EXPECT_EQ(r.sent, seq.items.size());
  // An echo crosses the link twice: about 81 % come back; the vehicle's sequence
  // numbers show about 10 % of its frames lost on the way.
  const double acked = static_cast<double>(r.acknowledged) / static_cast<double>(r.sent);
  EXPECT_GT(acked, 0.7);
  EXPECT_LT(acked, 0.9);
  const double lost = static_cast<double>(r.frames_lost) /
                      static_cast<double>(r.frames_lost + r.frames_received);
  EXPECT_GT(lost, 0.06);
  EXPECT_LT(lost, 0.14);
  std::cout << "[ stream ] " << r.Summary() << "\n";
}

TEST(SigningTest, SignedVehicleRefusesForgedAndReplayedCommands) {
  const SigningKey& key = VehicleKey();
  VehicleThread vehicle(SignedFastVehicle());
  auto udp = UdpTransport::Connect("127.0.0.1", vehicle.port());

  auto set_mode = [](formats::Mode m) { return SetModeCommand(m, 1, 1); };
  auto acked = [](Link& link, double wait_s) {
    return WaitFor(link, wait_s, [](const Frame& f) { return Decode<CommandAck>(f).has_value(); });
  };
  // Unsigned, and signed with another key: no answer, no effect.
  {
    Link plain(*udp, 255, 190);
    plain.Send(set_mode(formats::Mode::kTransition));
    EXPECT_FALSE(acked(plain, 0.3));
  }
  {
    Link forged(*udp, 255, 190);
    forged.UseSigningKey(KeyFromPassphrase("guess"), 0);
    forged.Send(set_mode(formats::Mode::kTransition));
    EXPECT_FALSE(acked(forged, 0.3));
  }
  EXPECT_EQ(vehicle.state().mode, formats::Mode::kWheel);
  // Signed with the key: accepted. Keep the bytes for a replay.
  Encoder enc(255, 190);
  enc.EnableSigning(key, 3);
  const auto to_transition = enc.Encode(set_mode(formats::Mode::kTransition));
  const auto to_hold = enc.Encode(set_mode(formats::Mode::kHold));
  Link listener(*udp, 255, 190);
  listener.UseSigningKey(key, 4);
  udp->Send(to_transition.data(), to_transition.size());
  EXPECT_TRUE(acked(listener, 10.0));
  udp->Send(to_hold.data(), to_hold.size());
  EXPECT_TRUE(acked(listener, 10.0));
  EXPECT_EQ(vehicle.state().mode, formats::Mode::kHold);
  // Replaying the earlier command: refused, the vehicle stays in hold.
  udp->Send(to_transition.data(), to_transition.size());
  EXPECT_FALSE(acked(listener, 0.3));
  // A frame whose payload was altered after signing, its checksum made valid again:
  // only the signature can tell, and it refuses it. (Without the new checksum the frame
  // would fail its CRC and the parser would resynchronise inside the signature's
  // random bytes, which can count a spurious frame.)
  auto altered = enc.Encode(set_mode(formats::Mode::kTransition));
  const size_t payload_length = altered[1];
  altered[kHeaderLengthV2 + 4] ^= 0x01;
  const uint16_t crc = CrcAccumulate(InfoOf<CommandLong>().crc_extra,
                                     CrcAccumulate(altered.data() + 1,
                                                   kHeaderLengthV2 - 1 + payload_length,
                                                   kCrcInit));
  altered[kHeaderLengthV2 + payload_length] = static_cast<uint8_t>(crc & 0xFF);
  altered[kHeaderLengthV2 + payload_length + 1] = static_cast<uint8_t>(crc >> 8);
  udp->Send(altered.data(), altered.size());
  EXPECT_FALSE(acked(listener, 0.3));
  vehicle.Stop();
  EXPECT_EQ(vehicle.state().mode, formats::Mode::kHold);
  const VehicleStats st = vehicle.endpoint().stats();
  EXPECT_EQ(st.link.crc_errors, 0u);
  EXPECT_EQ(st.link.unsigned_rejected, 1u);
  EXPECT_EQ(st.link.bad_signatures, 2u);
  EXPECT_EQ(st.link.replays, 1u);
  EXPECT_EQ(st.commands, 2u);
  (void)kPi;
}

// A hostile sender beside a signed stream, on real UDP: it floods the signed vehicle
// with unsigned HEARTBEATs and mode commands under the ground's own ids. The vehicle
// answers only the peer whose frames verify, so the hostile address receives nothing,
// and the per-source rate limit drops the flood unparsed, so the signed stream completes.
TEST(SigningTest, HostileSenderBesideASignedStreamGetsNothingAndCannotStarveIt) {
  const SigningKey& key = VehicleKey();
  VehicleThread vehicle(SignedFastVehicle());
  auto ground_udp = UdpTransport::Connect("127.0.0.1", vehicle.port());
  Link ground(*ground_udp, 255, 190);
  ground.UseSigningKey(key, 1);

  auto hostile_udp = UdpTransport::Connect("127.0.0.1", vehicle.port());
  std::atomic<bool> stop{false};
  uint64_t hostile_sent = 0, hostile_received_bytes = 0;
  std::thread hostile([&] {
    Encoder enc(255, 190);  // unsigned, the ground's system and component ids
    Heartbeat hb;
    const auto hold_bytes = enc.Encode(SetModeCommand(formats::Mode::kHold, 1, 1));
    const auto hb_bytes = enc.Encode(hb);
    uint8_t buffer[2048];
    while (!stop) {
      for (int i = 0; i < 50; ++i, hostile_sent += 2) {  // 50 pairs a burst, a burst every 5 ms
        hostile_udp->Send(hb_bytes.data(), hb_bytes.size());
        hostile_udp->Send(hold_bytes.data(), hold_bytes.size());
      }
      hostile_received_bytes += hostile_udp->Receive(buffer, sizeof(buffer), 0.005);
    }
  });
  std::atomic<bool> interrupt{false};
  const SetpointSequence seq = HandWrittenSequence(50);
  const StreamResult r = StreamSetpoints(ground, seq, DefaultLimits(), FastOptions(), interrupt, {});
  stop = true;
  hostile.join();
  vehicle.Stop();
  std::cout << "[ hostile ] " << hostile_sent << " unsigned datagrams sent, "
            << vehicle.transport().rate_limited() << " dropped by the rate limit; stream: " << r.Summary() << "\n";
  EXPECT_EQ(r.status, StreamStatus::kCompleted) << r.Summary();
  EXPECT_EQ(r.commands_acknowledged, 3u) << "wheel, transition, air";
  EXPECT_EQ(hostile_received_bytes, 0u);
  EXPECT_GT(vehicle.transport().rate_limited(), 0u);
  EXPECT_NE(vehicle.state().mode, formats::Mode::kHold);
}

}  // namespace
}  // namespace capsule::firmware_bridge
