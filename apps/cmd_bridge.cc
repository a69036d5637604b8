// capsule stream / upload / vehicle: the MAVLink bridge (docs/firmware_bridge.md).
// Wiring only: the protocol, the transports and the vehicle endpoint are in
// capsule::firmware_bridge.
#include <atomic>
#include <csignal>
#include <fstream>
#include <iostream>
#include <memory>
#include <optional>

#include "capsule/firmware_bridge/mission_client.h"
#include "capsule/firmware_bridge/setpoint_messages.h"
#include "capsule/firmware_bridge/streamer.h"
#include "capsule/firmware_bridge/transport.h"
#include "capsule/firmware_bridge/vehicle.h"
#include "command.h"

// The closed-loop simulator of capsule::control, when this build links it (apps/
// CMakeLists.txt); without it only the kinematic backend exists.
#if __has_include("capsule/control/simulator.h")
#include "capsule/control/simulator.h"
#define CAPSULE_BRIDGE_HAS_SIMULATOR 1
#else
#define CAPSULE_BRIDGE_HAS_SIMULATOR 0
#endif

namespace capsule::apps {
namespace {

namespace fb = capsule::firmware_bridge;

#if CAPSULE_BRIDGE_HAS_SIMULATOR
// capsule::control's closed-loop simulator (the paper's controllers around the plant,
// on flat ground at z = 0) behind the bridge's backend interface. Bridge modes map to
// the onboard mode manager's references: wheel -> wheel reference (forward speed, yaw
// rate); transition and air -> air reference (the manager goes wheel -> transition ->
// takeoff -> air by itself; until the first air setpoint the reference is where the mode
// began, kClimbM higher while still on the ground: the take-off's climb target);
// hold -> zero speed on the ground, the hold point in the air; land -> wheel reference
// (the manager lands). The reported position is the robot's centre, the axle midpoint
// (on flat ground z = wheel radius, as trajectory.json's wheel positions); the hold
// point in the air is the centre of mass (the aerial controller's reference).
class SimulatorBackend : public fb::VehicleBackend {
 public:
  static constexpr double kClimbM = 0.5;  // take-off climb target above the hold point

  SimulatorBackend(const robot::Robot& robot, const fb::Vec3& p0)
      : terrain_(control::FlatTerrain(0.0)), sim_(robot, terrain_, Initial(p0)) {
    hold_ = sim_.ComPosition_W();
  }
  void Step(double dt_s) override {
    pending_s_ += dt_s;
    while (pending_s_ >= sim_.dt_s()) {
      sim_.Step(Ref());
      pending_s_ -= sim_.dt_s();
    }
  }
  void Track(const fb::Setpoint& s) override {
    setpoint_ = s;
    have_setpoint_ = true;
  }
  bool SetMode(fb::VehicleMode mode) override {
    if (sim_.crashed()) return false;
    mode_ = mode;
    hold_ = sim_.ComPosition_W();
    have_setpoint_ = false;
    return true;
  }
  fb::VehicleState State() const override {
    fb::VehicleState st;
    switch (sim_.mode()) {
      case control::Mode::kWheel: st.mode = fb::VehicleMode::kWheel; break;
      case control::Mode::kTransition: st.mode = fb::VehicleMode::kTransition; break;
      case control::Mode::kTakeoff:
      case control::Mode::kAir: st.mode = fb::VehicleMode::kAir; break;
      case control::Mode::kLanding: st.mode = fb::VehicleMode::kLand; break;
    }
    // Hold is a reference, not an onboard mode: report what was asked.
    if (mode_ == fb::VehicleMode::kHold) st.mode = fb::VehicleMode::kHold;
    const auto p = sim_.CentrePosition_W(), v = sim_.ComVelocity_W(), w = sim_.BodyRate_B();
    const auto q = sim_.Attitude_WB();
    st.p_WB = {p[0], p[1], p[2]};
    st.v_WB_W = {v[0], v[1], v[2]};
    st.q_WB = {q[0], q[1], q[2], q[3]};
    st.w_WB_B = {w[0], w[1], w[2]};
    st.airborne = sim_.airborne();
    return st;
  }
  std::string Name() const override { return "closed-loop simulator (capsule::control)"; }

 private:
  static control::InitialState Initial(const fb::Vec3& p0) {
    control::InitialState init;
    init.mode = control::Mode::kWheel;
    init.p_W = control::Vec3<double>(p0[0], p0[1], 0.0);
    return init;
  }
  control::Reference Ref() const {
    control::Reference ref;
    const bool air_setpoint = have_setpoint_ && mode_ == fb::VehicleMode::kAir;
    switch (mode_) {
      case fb::VehicleMode::kWheel:
        ref.locomotion = control::Locomotion::kWheel;
        if (have_setpoint_) {
          ref.forward_speed_mps = setpoint_.forward_speed_mps;
          ref.yaw_rate_rad_s = setpoint_.yaw_rate_rad_s;
        }
        break;
      case fb::VehicleMode::kTransition:
      case fb::VehicleMode::kAir:
        ref.locomotion = control::Locomotion::kAir;
        ref.air.p_W = air_setpoint ? control::Vec3<double>(setpoint_.p_WB[0], setpoint_.p_WB[1], setpoint_.p_WB[2])
                      : sim_.airborne() ? hold_
                                        : control::Vec3<double>(hold_[0], hold_[1], hold_[2] + kClimbM);
        if (air_setpoint) {
          ref.air.v_W = control::Vec3<double>(setpoint_.v_WB_W[0], setpoint_.v_WB_W[1], setpoint_.v_WB_W[2]);
          ref.air.yaw_rad = setpoint_.yaw_rad;
        }
        break;
      case fb::VehicleMode::kHold:
        ref.locomotion = sim_.airborne() ? control::Locomotion::kAir : control::Locomotion::kWheel;
        ref.air.p_W = hold_;
        break;
      case fb::VehicleMode::kLand:
        ref.locomotion = control::Locomotion::kWheel;
        break;
    }
    return ref;
  }

  control::ProfileTerrain terrain_;
  control::Simulator sim_;
  fb::VehicleMode mode_ = fb::VehicleMode::kWheel;
  fb::Setpoint setpoint_;
  bool have_setpoint_ = false;
  control::Vec3<double> hold_;
  double pending_s_ = 0;
};
#endif

std::atomic<bool> g_interrupted{false};
extern "C" void OnSignal(int) { g_interrupted = true; }

void CatchSignals() {
  g_interrupted = false;
  std::signal(SIGINT, OnSignal);
  std::signal(SIGTERM, OnSignal);
}

// --udp HOST:PORT | --serial DEV [--baud B], and --signing-key FILE.
struct LinkOptions {
  std::string udp;
  std::string serial;
  int baud = 57600;
  std::string signing_key;

  void AddTo(CLI::App* c, const std::string& udp_help) {
    auto* u = c->add_option("--udp", udp, udp_help);
    auto* s = c->add_option("--serial", serial, "Serial device (8N1), e.g. /dev/ttyUSB0");
    u->excludes(s);
    c->add_option("--baud", baud, "Serial baud rate (a standard rate)")->capture_default_str();
    c->add_option("--signing-key", signing_key,
                  "Key file: 64 hex digits, or a passphrase (SHA-256 of it, as ground stations do)")
        ->check(CLI::ExistingFile);
  }
  std::unique_ptr<fb::Transport> Open(bool listen) const {
    if (udp.empty() == serial.empty()) throw CommandError(kExitBadInput, "give --udp HOST:PORT or --serial DEV");
    try {
      if (!udp.empty()) {
        const auto [host, port] = fb::ParseHostPort(udp);
        if (listen) return fb::UdpTransport::Listen(host, port);
        return fb::UdpTransport::Connect(host, port);
      }
      if (!fb::IsStandardBaudRate(baud)) {
        throw CommandError(kExitBadInput, "--baud " + std::to_string(baud) + " is not a standard rate");
      }
      return fb::SerialTransport::Open(serial, baud);
    } catch (const std::invalid_argument& e) {
      throw CommandError(kExitBadInput, std::string("--udp: ") + e.what());
    } catch (const fb::TransportError& e) {
      throw CommandError(kExitBadInput, e.what());
    }
  }
  std::optional<fb::SigningKey> Key() const {
    if (signing_key.empty()) return std::nullopt;
    try {
      return fb::ReadSigningKeyFile(signing_key);
    } catch (const std::runtime_error& e) {
      throw CommandError(kExitBadInput, e.what());
    }
  }
};

fb::SetpointSequence LoadTrajectory(const std::string& path) {
  try {
    return fb::ReadTrajectoryFile(path);
  } catch (const fb::TrajectoryError& e) {
    throw CommandError(kExitBadInput, e.what());
  }
}

struct StreamCli {
  RobotOptions robot;
  LinkOptions link;
  std::string trajectory;
  fb::StreamOptions options;
  int target_system = 1;
  std::string telemetry_csv;
  bool json = false;
};

void RunStream(const StreamCli& cli) {
  const robot::Robot r = cli.robot.Load();
  const fb::SetpointSequence seq = LoadTrajectory(cli.trajectory);
  fb::StreamOptions o = cli.options;
  o.target_system = static_cast<uint8_t>(cli.target_system);
  o.max_total_thrust_n = 2 * r.rotors.max_thrust_n;
  const fb::SetpointLimits limits = fb::LimitsFrom(r, o.config);
  const fb::LimitReport report = fb::CheckLimits(seq, limits);
  if (report.status != fb::LimitStatus::kWithinLimits) {
    throw CommandError(kExitBadInput, cli.trajectory + ": " + report.Summary());
  }
  auto transport = cli.link.Open(false);
  fb::Link link(*transport, 255, 190);
  if (auto key = cli.link.Key()) link.UseSigningKey(*key, 1);
  std::cerr << "streaming " << seq.items.size() << " setpoints at " << seq.rate_hz << " Hz over "
            << transport->Describe() << "\n";
  CatchSignals();
  const fb::StreamResult res = fb::StreamSetpoints(
      link, seq, limits, o, g_interrupted, [](const std::string& line) { std::cerr << line << "\n"; });
  if (!cli.telemetry_csv.empty()) {
    std::ofstream out(cli.telemetry_csv);
    if (!out) throw CommandError(kExitBadInput, "--telemetry-csv: cannot write '" + cli.telemetry_csv + "'");
    out << "t_s,mode,x_m,y_m,z_m,vx_mps,vy_mps,vz_mps,setpoint_x_m,setpoint_y_m,setpoint_z_m\n";
    size_t k = 0;
    const double t0 = seq.items.front().t_s;
    for (const fb::TelemetrySample& t : res.telemetry) {
      while (k + 1 < seq.items.size() && seq.items[k + 1].t_s - t0 <= t.t_s) ++k;
      const fb::Vec3& p = seq.items[k].p_WB;
      out << t.t_s << "," << fb::ToString(t.mode) << "," << t.p_WB[0] << "," << t.p_WB[1] << ","
          << t.p_WB[2] << "," << t.v_WB_W[0] << "," << t.v_WB_W[1] << "," << t.v_WB_W[2] << ","
          << p[0] << "," << p[1] << "," << p[2] << "\n";
    }
  }
  if (cli.json) {
    PrintJson({{"status", fb::ToString(res.status)}, {"message", res.message},
               {"sent", res.sent}, {"acknowledged", res.acknowledged}, {"late", res.late},
               {"jitter_p50_s", res.jitter_p50_s}, {"jitter_p99_s", res.jitter_p99_s},
               {"jitter_max_s", res.jitter_max_s}, {"rtt_mean_s", res.rtt_mean_s},
               {"rtt_max_s", res.rtt_max_s}, {"commands_sent", res.commands_sent},
               {"commands_acknowledged", res.commands_acknowledged},
               {"frames_lost", res.frames_lost}, {"frames_received", res.frames_received},
               {"telemetry_samples", res.telemetry.size()}, {"tracking_rms_m", res.tracking_rms_m},
               {"tracking_max_m", res.tracking_max_m}, {"duration_s", res.duration_s}});
  } else {
    std::cout << res.Summary() << "\n";
  }
  if (res.status != fb::StreamStatus::kCompleted) throw CommandError(kExitFailed, fb::ToString(res.status));
}

struct UploadCli {
  RobotOptions robot;
  LinkOptions link;
  std::string trajectory;
  fb::MissionOptions options;
  bool start = false;
  bool json = false;
};

void RunUpload(const UploadCli& cli) {
  const robot::Robot r = cli.robot.Load();
  const fb::SetpointSequence seq = LoadTrajectory(cli.trajectory);
  const fb::LimitReport report = fb::CheckLimits(seq, fb::LimitsFrom(r, fb::BridgeConfig{}));
  if (report.status != fb::LimitStatus::kWithinLimits) {
    throw CommandError(kExitBadInput, cli.trajectory + ": " + report.Summary());
  }
  if (seq.items.size() > 65535) throw CommandError(kExitBadInput, "more than 65535 setpoints");
  std::vector<fb::MissionItemInt> items;
  for (size_t i = 0; i < seq.items.size(); ++i) {
    items.push_back(fb::MissionItemFor(seq.items[i], static_cast<uint16_t>(i),
                                       cli.options.target_system, cli.options.target_component));
  }
  auto transport = cli.link.Open(false);
  fb::Link link(*transport, 255, 190);
  if (auto key = cli.link.Key()) link.UseSigningKey(*key, 1);
  std::cerr << "uploading " << items.size() << " items over " << transport->Describe() << "\n";
  const fb::MissionResult res = fb::UploadAndVerify(link, items, cli.options);
  std::string started = "not asked";
  if (res.status == fb::MissionStatus::kVerified && cli.start) {
    started = fb::ToString(fb::StartMission(link, cli.options).status);
  }
  if (cli.json) {
    PrintJson({{"status", fb::ToString(res.status)}, {"items", res.items},
               {"retransmissions", res.retransmissions}, {"mismatches", res.mismatches},
               {"duration_s", res.duration_s}, {"mission_start", started}});
  } else {
    std::cout << res.Summary() << (cli.start ? "; mission start: " + started : "") << "\n";
  }
  if (res.status != fb::MissionStatus::kVerified) throw CommandError(kExitFailed, res.Summary());
  if (cli.start && started != fb::ToString(fb::MissionStatus::kStarted)) {
    throw CommandError(kExitFailed, "mission start " + started);
  }
}

struct VehicleCli {
  RobotOptions robot;
  LinkOptions link;
  fb::VehicleOptions options;
  double duration_s = 0;
  std::vector<double> start_m{0, 0, 0};
  std::string backend = CAPSULE_BRIDGE_HAS_SIMULATOR ? "simulator" : "kinematic";
  bool json = false;
};

void RunVehicle(const VehicleCli& cli) {
  const robot::Robot r = cli.robot.Load();
  fb::VehicleOptions o = cli.options;
  o.max_total_thrust_n = 2 * r.rotors.max_thrust_n;
  o.signing_key = cli.link.Key();
  if (cli.start_m.size() != 3) throw CommandError(kExitBadInput, "--start needs x,y,z in metres");
  const fb::Vec3 p0{cli.start_m[0], cli.start_m[1],
                    cli.start_m[2] == 0 ? r.geometry.wheel_radius_m : cli.start_m[2]};
  std::unique_ptr<fb::VehicleBackend> owned;
  if (cli.backend == "kinematic") {
    owned = std::make_unique<fb::KinematicBackend>(p0, 0.0, r.control.mode.landing_descent_mps);
  } else {
#if CAPSULE_BRIDGE_HAS_SIMULATOR
    owned = std::make_unique<SimulatorBackend>(r, p0);
#else
    throw CommandError(kExitBadInput, "--backend simulator: this build has no capsule::control simulator");
#endif
  }
  fb::VehicleBackend& backend = *owned;
  auto transport = cli.link.Open(true);
  fb::VehicleEndpoint endpoint(*transport, backend, o);
  std::cerr << "vehicle " << int(o.system_id) << " on " << transport->Describe()
            << (o.signing_key ? ", signed" : "") << "; backend: " << backend.Name() << "\n";
  CatchSignals();
  endpoint.Run(g_interrupted, cli.duration_s > 0 ? cli.duration_s : 1e9);
  const fb::VehicleStats st = endpoint.stats();
  const fb::VehicleState s = backend.State();
  if (cli.json) {
    PrintJson({{"backend", backend.Name()}, {"mode", fb::ToString(s.mode)},
               {"x_m", s.p_WB[0]}, {"y_m", s.p_WB[1]}, {"z_m", s.p_WB[2]},
               {"setpoints", st.setpoints}, {"commands", st.commands},
               {"missions_received", st.missions_received}, {"mission_items", endpoint.mission().size()},
               {"failsafes", st.failsafes}, {"frames_received", st.link.frames},
               {"unsigned_rejected", st.link.unsigned_rejected},
               {"bad_signatures", st.link.bad_signatures}, {"replays", st.link.replays},
               {"frames_lost", st.link.lost}});
  } else {
    std::cout << "vehicle stopped in mode " << fb::ToString(s.mode) << " at (" << s.p_WB[0] << ", "
              << s.p_WB[1] << ", " << s.p_WB[2] << ") m; " << st.setpoints << " setpoints, "
              << st.commands << " commands, " << endpoint.mission().size() << " mission items, "
              << st.failsafes << " failsafes; link: " << st.link.Summary() << "\n";
  }
}

void AddBridgeCommands(CLI::App& app) {
  auto* stream = app.add_subcommand("stream", "Stream trajectory.json's setpoints to a vehicle over MAVLink");
  auto sc = std::make_shared<StreamCli>();
  sc->robot.AddTo(stream);
  sc->link.AddTo(stream, "Vehicle address HOST:PORT (UDP)");
  stream->add_option("--trajectory", sc->trajectory, "trajectory.json (docs/formats.md)")
      ->required()->check(CLI::ExistingFile);
  stream->add_option("--target-system", sc->target_system, "Vehicle's MAVLink system id")->capture_default_str();
  stream->add_option("--prestream", sc->options.config.prestream_s, "Seconds of the first setpoint before the mode switch")
      ->capture_default_str()->check(CLI::Range(0.0, 60.0));
  stream->add_option("--link-timeout", sc->options.config.link_timeout_s, "Seconds without heartbeat that count as link loss")
      ->capture_default_str()->check(CLI::Range(0.1, 600.0));
  stream->add_option("--max-jump", sc->options.config.max_setpoint_jump_m, "Largest position step between setpoints, m")
      ->capture_default_str()->check(CLI::PositiveNumber);
  stream->add_option("--max-air-speed", sc->options.config.max_air_speed_mps, "Largest air speed in a setpoint, m/s")
      ->capture_default_str()->check(CLI::PositiveNumber);
  stream->add_option("--heartbeat-wait", sc->options.heartbeat_wait_s, "Seconds to wait for the vehicle's heartbeat")
      ->capture_default_str()->check(CLI::PositiveNumber);
  stream->add_option("--telemetry-csv", sc->telemetry_csv,
                     "Write the vehicle's telemetry beside the setpoint in force (CSV)");
  stream->add_flag("--json", sc->json, "Print the statistics as JSON");
  stream->callback([sc] { RunStream(*sc); });

  auto* upload = app.add_subcommand("upload", "Upload trajectory.json's setpoints as a mission and verify it");
  auto uc = std::make_shared<UploadCli>();
  uc->robot.AddTo(upload);
  uc->link.AddTo(upload, "Vehicle address HOST:PORT (UDP)");
  upload->add_option("--trajectory", uc->trajectory, "trajectory.json (docs/formats.md)")
      ->required()->check(CLI::ExistingFile);
  upload->add_option("--timeout", uc->options.timeout_s, "Seconds before a retransmission")
      ->capture_default_str()->check(CLI::Range(0.001, 60.0));
  upload->add_option("--retries", uc->options.retries, "Retransmissions in a row before giving up")
      ->capture_default_str()->check(CLI::Range(0, 10000));
  upload->add_flag("--start", uc->start, "Once verified, ask the vehicle to fly it (MAV_CMD_MISSION_START)");
  upload->add_flag("--json", uc->json, "Print the result as JSON");
  upload->callback([uc] { RunUpload(*uc); });

  auto* vehicle = app.add_subcommand("vehicle", "A simulated CapsuleBot behind a MAVLink endpoint");
  auto vc = std::make_shared<VehicleCli>();
  vc->robot.AddTo(vehicle);
  vc->link.AddTo(vehicle, "Address to listen on, HOST:PORT (UDP); answers the sender");
  vehicle->add_option("--telemetry-rate", vc->options.telemetry_rate_hz, "ATTITUDE and LOCAL_POSITION_NED rate, Hz")
      ->capture_default_str()->check(CLI::Range(0.1, 1000.0));
  vehicle->add_option("--heartbeat-rate", vc->options.heartbeat_rate_hz, "HEARTBEAT rate, Hz")
      ->capture_default_str()->check(CLI::Range(0.1, 100.0));
  vehicle->add_option("--setpoint-timeout", vc->options.setpoint_timeout_s,
                      "Seconds without setpoints before holding (wheels) or landing (air)")
      ->capture_default_str()->check(CLI::Range(0.01, 600.0));
  vehicle->add_option("--duration", vc->duration_s, "Stop after this many seconds (default: until Ctrl-C)")
      ->check(CLI::PositiveNumber);
  vehicle->add_option("--start", vc->start_m, "Start position x,y,z in W, m (z 0: on the wheels)")
      ->delimiter(',')->expected(3);
  vehicle->add_option("--backend", vc->backend,
                      "simulator: capsule::control's closed-loop simulator; kinematic: follows setpoints exactly")
      ->check(CLI::IsMember({"simulator", "kinematic"}))->capture_default_str();
  vehicle->add_flag("--json", vc->json, "Print the final state and statistics as JSON");
  vehicle->callback([vc] { RunVehicle(*vc); });
}

}  // namespace
CAPSULE_REGISTER_COMMAND(AddBridgeCommands, 70);
}  // namespace capsule::apps
