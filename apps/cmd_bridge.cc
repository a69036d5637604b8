// capsule stream / upload / vehicle: the MAVLink bridge (docs/firmware_bridge.md).
// Wiring only: the protocol, the transports and the vehicle endpoint are in
// capsule::firmware_bridge.
#include <algorithm>
#include <atomic>
#include <cmath>
#include <csignal>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <memory>
#include <optional>
#include <sstream>

#include "capsule/firmware_bridge/kinematic_backend.h"
#include "capsule/formats/output_file.h"
#include "capsule/firmware_bridge/mission_client.h"
#include "capsule/firmware_bridge/streamer.h"
#include "capsule/firmware_bridge/transport.h"
#include "capsule/firmware_bridge/upload_and_fly.h"
#include "capsule/firmware_bridge/vehicle.h"
#include "command.h"
#include "tracking_json.h"

// The simulated vehicle (mission::SimulatedVehicle, capsule::control's closed-loop
// simulator), when this build links it (apps/CMakeLists.txt); without it only the
// kinematic backend exists.
#if __has_include("capsule/mission/simulated_vehicle.h")
#include "capsule/control/terrain.h"
#include "capsule/maps/map_models.h"
#include "capsule/mission/sim_adapters.h"
#include "capsule/mission/simulated_vehicle.h"
#define CAPSULE_BRIDGE_HAS_SIMULATOR 1
#else
#define CAPSULE_BRIDGE_HAS_SIMULATOR 0
#endif

namespace capsule::apps {
namespace {

namespace fb = capsule::firmware_bridge;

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

// A flag that replaces a robot-file value when it is given.
struct Override {
  double value = 0;
  CLI::Option* option = nullptr;

  void Add(CLI::App* c, const std::string& name, const std::string& help, const std::string& key,
           double lo, double hi) {
    option = c->add_option(name, value, help + " (default: robot file " + key + ")")->check(FiniteRange(lo, hi));
  }
  void ApplyTo(double& target) const {
    if (option != nullptr && option->count() > 0) target = value;
  }
};

fb::SetpointSequence LoadTrajectory(const std::string& path) {
  try {
    return fb::SequenceFrom(formats::ReadTrajectoryFile(path));
  } catch (const formats::TrajectoryFileError& e) {
    throw CommandError(kExitBadInput, e.what());
  }
}

struct StreamCli {
  RobotOptions robot;
  LinkOptions link;
  std::string trajectory;
  Override prestream, link_timeout, max_jump, max_air_speed, heartbeat_wait, command_timeout;
  int target_system = 1;
  std::string telemetry_csv;
  bool json = false;
};

// The telemetry CSV of a stream that started; written atomically (exit 1 when it cannot).
void WriteTelemetryCsv(const fb::StreamResult& res, const fb::SetpointSequence& seq, const std::string& path) {
  std::ostringstream out;
  out << "t_s,mode,x_m,y_m,z_m,vx_mps,vy_mps,vz_mps,setpoint_x_m,setpoint_y_m,setpoint_z_m\n";
  for (const fb::TelemetrySample& t : res.telemetry) {
    const fb::Vec3& p = seq.items[t.setpoint_index].p_WA;
    out << t.t_s << "," << fb::VehicleModeName(t.mode) << "," << t.p_WA[0] << "," << t.p_WA[1] << "," << t.p_WA[2]
        << "," << t.v_WB_W[0] << "," << t.v_WB_W[1] << "," << t.v_WB_W[2] << "," << p[0] << "," << p[1] << ","
        << p[2] << "\n";
  }
  formats::WriteFileAtomically(path, out.str());
}

void RunStream(const StreamCli& cli) {
  RefuseOutputsOverInputs({{"--telemetry-csv", cli.telemetry_csv}},
                          {{"--trajectory", cli.trajectory}, cli.robot.Input(), {"--signing-key", cli.link.signing_key}});
  const robot::Robot r = cli.robot.Load();
  const fb::SetpointSequence seq = LoadTrajectory(cli.trajectory);
  fb::StreamOptions o = fb::StreamOptionsFrom(r);
  o.target_system = static_cast<uint8_t>(cli.target_system);
  cli.prestream.ApplyTo(o.config.prestream_s);
  cli.link_timeout.ApplyTo(o.config.link_timeout_s);
  cli.max_jump.ApplyTo(o.config.max_setpoint_jump_m);
  cli.max_air_speed.ApplyTo(o.config.max_air_speed_mps);
  cli.heartbeat_wait.ApplyTo(o.config.heartbeat_wait_s);
  cli.command_timeout.ApplyTo(o.config.command_timeout_s);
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
  // A stream that never started (no heartbeat, mode refused before the first setpoint)
  // leaves the file as it was.
  if (!cli.telemetry_csv.empty() && res.sent > 0) WriteTelemetryCsv(res, seq, cli.telemetry_csv);
  if (cli.json) {
    nlohmann::json j = {{"status", fb::ToString(res.status)}, {"message", res.message},
                        {"sent", res.sent}, {"acknowledged", res.acknowledged}, {"late", res.late},
                        {"jitter_p50_s", res.jitter_p50_s}, {"jitter_p99_s", res.jitter_p99_s},
                        {"jitter_max_s", res.jitter_max_s}, {"rtt_mean_s", res.rtt_mean_s},
                        {"rtt_max_s", res.rtt_max_s}, {"commands_sent", res.commands_sent},
                        {"commands_acknowledged", res.commands_acknowledged},
                        {"frames_lost", res.frames_lost}, {"frames_received", res.frames_received},
                        {"telemetry_samples", res.telemetry.size()}, {"mode_wait_s", res.mode_wait_s},
                        {"duration_s", res.duration_s}};
    AddTrackingJson(res.tracking, j);
    PrintJson(j);
  } else {
    std::cout << res.Summary() << "\n";
  }
  if (res.status != fb::StreamStatus::kCompleted) throw CommandError(kExitFailed, fb::ToString(res.status));
}

struct UploadCli {
  RobotOptions robot;
  LinkOptions link;
  std::string trajectory;
  Override timeout, max_jump, max_air_speed;
  int retries = 20;
  int target_system = 1;
  bool start = false;
  bool json = false;
};

void RunUpload(const UploadCli& cli) {
  const robot::Robot r = cli.robot.Load();
  const fb::SetpointSequence seq = LoadTrajectory(cli.trajectory);
  fb::BridgeConfig config = fb::BridgeConfigFrom(r);
  cli.max_jump.ApplyTo(config.max_setpoint_jump_m);
  cli.max_air_speed.ApplyTo(config.max_air_speed_mps);
  fb::MissionOptions options = fb::MissionOptionsFrom(r);
  cli.timeout.ApplyTo(options.timeout_s);
  options.retries = cli.retries;
  options.target_system = static_cast<uint8_t>(cli.target_system);
  std::vector<fb::MissionItemInt> items;
  try {
    items = fb::MissionItemsWithin(seq, fb::LimitsFrom(r, config), options);
  } catch (const fb::SequenceRefused& e) {
    throw CommandError(kExitBadInput, cli.trajectory + ": " + e.what());
  }
  auto transport = cli.link.Open(false);
  fb::Link link(*transport, 255, 190);
  if (auto key = cli.link.Key()) link.UseSigningKey(*key, 1);
  std::cerr << "uploading " << seq.items.size() << " setpoints as " << items.size() << " mission items over "
            << transport->Describe() << "\n";
  const fb::FlightStage last = cli.start ? fb::FlightStage::kStart : fb::FlightStage::kUpload;
  CatchSignals();
  const fb::UploadFlight f = fb::UploadAndFly(link, seq, items, options, fb::StreamOptionsFrom(r), last,
                                              g_interrupted, {});
  const std::string started = f.start ? fb::ToString(f.start->status) : "not asked";
  if (cli.json) {
    PrintJson({{"status", fb::ToString(f.upload.status)}, {"setpoints", seq.items.size()}, {"items", f.upload.items},
               {"retransmissions", f.upload.retransmissions}, {"mismatches", f.upload.mismatches},
               {"duration_s", f.upload.duration_s}, {"mission_start", started}});
  } else {
    std::cout << f.upload.Summary() << (cli.start ? "; mission start: " + started : "") << "\n";
  }
  if (f.upload.status != fb::MissionStatus::kVerified) throw CommandError(kExitFailed, f.upload.Summary());
  if (!f.ok(last)) throw CommandError(kExitFailed, f.start ? "mission start " + f.start->Summary() : f.status());
}

struct VehicleCli {
  RobotOptions robot;
  LinkOptions link;
  Override telemetry_rate, heartbeat_rate, setpoint_timeout;
  double duration_s = 0;
  std::vector<double> start_m{0, 0, 0};
  double yaw_rad = 0;
  std::string map_path;
  std::string backend = CAPSULE_BRIDGE_HAS_SIMULATOR ? "simulator" : "kinematic";
  bool json = false;
};

void RunVehicle(const VehicleCli& cli) {
  const robot::Robot r = cli.robot.Load();
  fb::VehicleOptions o = fb::VehicleOptionsFrom(r);
  cli.telemetry_rate.ApplyTo(o.bridge.telemetry_rate_hz);
  cli.heartbeat_rate.ApplyTo(o.bridge.heartbeat_rate_hz);
  cli.setpoint_timeout.ApplyTo(o.bridge.setpoint_timeout_s);
  o.signing_key = cli.link.Key();
  if (cli.start_m.size() != 3) throw CommandError(kExitBadInput, "--start needs x,y,z in metres");
  const fb::Vec3 p0{cli.start_m[0], cli.start_m[1],
                    cli.start_m[2] == 0 ? r.geometry.wheel_radius_m : cli.start_m[2]};
  std::unique_ptr<fb::VehicleBackend> owned;
#if CAPSULE_BRIDGE_HAS_SIMULATOR
  const control::ProfileTerrain flat = control::FlatTerrain(0.0);
  std::optional<maps::LoadedMapModels> map;
  std::optional<mission::MapTerrain> map_terrain;
#endif
  if (cli.backend == "kinematic") {
    if (!cli.map_path.empty()) throw CommandError(kExitBadInput, "--map: only the simulator backend has ground");
    owned = std::make_unique<fb::KinematicBackend>(p0, cli.yaw_rad, r.control.mode.landing_descent_mps);
  } else {
#if CAPSULE_BRIDGE_HAS_SIMULATOR
    const control::Terrain* terrain = &flat;
    if (!cli.map_path.empty()) {
      map.emplace(LoadMapModelsOrFail(cli.map_path, r, maps::MapModelOptions::GroundOnly()));
      map_terrain.emplace(map->models.ground);
      terrain = &*map_terrain;
    }
    owned = std::make_unique<mission::SimulatedVehicle>(r, *terrain, p0, cli.yaw_rad);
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
    PrintJson({{"backend", backend.Name()}, {"mode", fb::VehicleModeName(s.mode)},
               {"x_m", s.p_WA[0]}, {"y_m", s.p_WA[1]}, {"z_m", s.p_WA[2]},
               {"setpoints", st.setpoints}, {"commands", st.commands},
               {"missions_received", st.missions_received}, {"missions_flown", st.missions_flown},
               {"mission_items", endpoint.mission().size()},
               {"failsafes", st.failsafes}, {"frames_received", st.link.frames},
               {"unsigned_rejected", st.link.unsigned_rejected},
               {"bad_signatures", st.link.bad_signatures}, {"replays", st.link.replays},
               {"frames_lost", st.link.lost}});
  } else {
    std::cout << std::fixed << std::setprecision(3) << "vehicle stopped in mode " << fb::VehicleModeName(s.mode) << " at (" << s.p_WA[0] << ", "
              << s.p_WA[1] << ", " << s.p_WA[2] << ") m; " << st.setpoints << " setpoints, "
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
  stream->add_option("--target-system", sc->target_system, "Vehicle's MAVLink system id")->capture_default_str()->check(FiniteRange(1, 255));
  sc->prestream.Add(stream, "--prestream", "Seconds of the first setpoint before the mode switch",
                    "bridge.prestream_s", 0.0, 60.0);
  sc->link_timeout.Add(stream, "--link-timeout", "Seconds without heartbeat that count as link loss",
                       "bridge.link_timeout_s", 0.1, 600.0);
  sc->max_jump.Add(stream, "--max-jump", "Largest position step between setpoints, m",
                   "bridge.max_setpoint_jump_m", 1e-3, 100.0);
  sc->max_air_speed.Add(stream, "--max-air-speed", "Largest air speed in a setpoint, m/s",
                        "bridge.max_air_speed_mps", 0.01, 100.0);
  sc->heartbeat_wait.Add(stream, "--heartbeat-wait", "Seconds to wait for the vehicle's heartbeat",
                         "bridge.heartbeat_wait_s", 0.1, 3600.0);
  sc->command_timeout.Add(stream, "--command-timeout", "Seconds before a mode command is sent again",
                          "bridge.command_timeout_s", 0.01, 60.0);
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
  uc->timeout.Add(upload, "--timeout", "Seconds before a retransmission", "bridge.mission_timeout_s", 0.001, 60.0);
  upload->add_option("--retries", uc->retries, "Retransmissions in a row before giving up")
      ->capture_default_str()->check(FiniteRange(0, 10000));
  upload->add_option("--target-system", uc->target_system, "Vehicle's MAVLink system id")->capture_default_str()->check(FiniteRange(1, 255));
  uc->max_jump.Add(upload, "--max-jump", "Largest position step between setpoints, m",
                   "bridge.max_setpoint_jump_m", 1e-3, 100.0);
  uc->max_air_speed.Add(upload, "--max-air-speed", "Largest air speed in a setpoint, m/s",
                        "bridge.max_air_speed_mps", 0.01, 100.0);
  upload->add_flag("--start", uc->start, "Once verified, ask the vehicle to fly it (MAV_CMD_MISSION_START)");
  upload->add_flag("--json", uc->json, "Print the result as JSON");
  upload->callback([uc] { RunUpload(*uc); });

  auto* vehicle = app.add_subcommand("vehicle", "A simulated CapsuleBot behind a MAVLink endpoint");
  auto vc = std::make_shared<VehicleCli>();
  vc->robot.AddTo(vehicle);
  vc->link.AddTo(vehicle, "Address to listen on, HOST:PORT (UDP); answers the sender");
  vc->telemetry_rate.Add(vehicle, "--telemetry-rate", "ATTITUDE and LOCAL_POSITION_NED rate, Hz",
                         "bridge.telemetry_rate_hz", 0.1, 1000.0);
  vc->heartbeat_rate.Add(vehicle, "--heartbeat-rate", "HEARTBEAT rate, Hz", "bridge.heartbeat_rate_hz", 0.1, 100.0);
  vc->setpoint_timeout.Add(vehicle, "--setpoint-timeout",
                           "Seconds without setpoints before holding (wheels) or landing (air)",
                           "bridge.setpoint_timeout_s", 0.05, 600.0);
  vehicle->add_option("--duration", vc->duration_s, "Stop after this many seconds (default: until Ctrl-C)")
      ->check(FinitePositive());
  vehicle->add_option("--start", vc->start_m, "Start position x,y,z in W, m (z 0: on the wheels)")
      ->delimiter(',')->expected(3);
  vehicle->add_option("--yaw", vc->yaw_rad, "Start heading about z_W, rad")->check(FiniteRange(-10.0, 10.0));
  vehicle->add_option("--map", vc->map_path,
                      "Simulator backend: roll and land on this map's ground (else flat ground at z 0)")
      ->check(CLI::ExistingFile);
  vehicle->add_option("--backend", vc->backend,
                      "simulator: capsule::control's closed-loop simulator; kinematic: follows setpoints exactly")
      ->check(CLI::IsMember({"simulator", "kinematic"}))->capture_default_str();
  vehicle->add_flag("--json", vc->json, "Print the final state and statistics as JSON");
  vehicle->callback([vc] { RunVehicle(*vc); });
}

}  // namespace
CAPSULE_REGISTER_COMMAND(AddBridgeCommands, 70);
}  // namespace capsule::apps
