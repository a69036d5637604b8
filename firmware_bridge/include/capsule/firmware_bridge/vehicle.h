// The vehicle side of the bridge: a MAVLink endpoint in front of a vehicle backend
// (vehicle_backend.h).
//
// The endpoint speaks for one vehicle (system id, component id): it sends HEARTBEAT
// (custom_mode = CustomModeOf(mode), vehicle_modes.h; at once when the mode changes)
// and SYSTEM_TIME at heartbeat_rate_hz, ATTITUDE and LOCAL_POSITION_NED at
// telemetry_rate_hz; answers TIMESYNC; accepts SET_POSITION_TARGET_LOCAL_NED
// (LOCAL_NED: position/velocity/yaw; BODY_NED: forward speed and yaw rate on wheels)
// and SET_ATTITUDE_TARGET (attitude, body rates, thrust normalised by
// max_total_thrust_n), echoing each as POSITION_TARGET_LOCAL_NED / ATTITUDE_TARGET
// with the same time_boot_ms; acknowledges COMMAND_LONG (MAV_CMD_DO_SET_MODE with a
// custom mode; as in offboard control, setpoints are echoed but not followed until a
// mode command was accepted, so that a pre-stream does not move the vehicle); serves
// the mission protocol (mission_server.h); flies an uploaded sequence on
// MAV_CMD_MISSION_START (decoded as setpoint_messages.h says, refused when it does not
// decode or the vehicle stands more than max_start_offset_m from its first setpoint,
// with a STATUSTEXT saying why; a backend that flies it by itself does, else
// sequence_player.h plays it; a mode command or a streamed setpoint ends it); and when
// streamed setpoints stop for setpoint_timeout_s it holds (on wheels) or lands (in the
// air). That is a failsafe (VehicleStats::failsafes) unless the last setpoint stood on
// the ground at rest (at most kAtRestMps): then the stream has ended where it told the
// vehicle to stop, and the hold is what it commanded.
// With a signing key it signs what it sends and drops every frame that is unsigned,
// signed with another key or replayed (signing.h).
#pragma once

#include <atomic>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "capsule/firmware_bridge/link.h"
#include "capsule/firmware_bridge/mission_server.h"
#include "capsule/firmware_bridge/sequence_player.h"
#include "capsule/firmware_bridge/setpoints.h"
#include "capsule/firmware_bridge/vehicle_backend.h"
#include "capsule/firmware_bridge/vehicle_modes.h"

namespace capsule::firmware_bridge {

// The endpoint's settings: rates and timeouts from the robot file (VehicleOptionsFrom,
// the only way to make them), the rest the endpoint's own.
struct VehicleOptions {
  uint8_t system_id = 1;
  uint8_t component_id = 1;
  // The robot file's bridge section: heartbeat_rate_hz, telemetry_rate_hz,
  // setpoint_timeout_s, mission_timeout_s (a mission item is re-requested after it).
  BridgeConfig bridge;
  double max_total_thrust_n;   // 2 rotors.max_thrust_n: thrust 1.0 in SET_ATTITUDE_TARGET
  // MAV_CMD_MISSION_START is refused when the vehicle stands farther than this from the
  // sequence's first setpoint (as PX4's MIS_DIST_1WP refuses a distant first waypoint):
  // the controllers would otherwise meet one setpoint jump of that size
  // (bridge.max_setpoint_jump_m).
  double max_start_offset_m;
  double step_rate_hz = 400;        // backend steps
  int mission_retries = 20;
  size_t max_mission_items = 65535;
  std::optional<SigningKey> signing_key;

 private:
  explicit VehicleOptions(const BridgeConfig& b) : bridge(b) {}
  friend VehicleOptions VehicleOptionsFrom(const robot::Robot& robot);
};

VehicleOptions VehicleOptionsFrom(const robot::Robot& robot);

// A ground setpoint this slow (forward speed, m/s) stands at rest: a
// refined trajectory's last setpoint lies within one setpoint period (20 ms at 50 Hz) of
// its stop, where the speed is a few mm/s.
constexpr double kAtRestMps = 0.05;

struct VehicleStats {
  uint64_t setpoints = 0;        // setpoint messages accepted
  uint64_t setpoints_refused = 0;  // setpoint messages with a value that is not finite
  uint64_t commands = 0;         // COMMAND_LONG answered
  uint64_t missions_received = 0;
  uint64_t missions_flown = 0;   // uploaded sequences flown to their end
  uint64_t failsafes = 0;        // holds or landings after setpoints stopped in the air or while moving
  ParserStats link;              // what the parser saw (rejected frames included)
};

class VehicleEndpoint {
 public:
  VehicleEndpoint(Transport& transport, VehicleBackend& backend, const VehicleOptions& options);
  // Serves until `stop` becomes true or duration_s has passed on the transport's clock.
  void Run(const std::atomic<bool>& stop, double duration_s);
  // Serves once without waiting: the frames received so far, then the backend's steps
  // and the messages due up to the transport's clock now (a caller that keeps the time
  // itself, as a simulated link does).
  void Service();
  const std::vector<MissionItemInt>& mission() const { return missions_.mission(); }
  VehicleStats stats() const;

 private:
  // Who drives the backend.
  enum class Control {
    kIdle,          // setpoints are echoed, not followed
    kEngaged,       // a mode command was accepted: setpoints are followed when they come
    kStreaming,     // following streamed setpoints (the setpoint timeout watches them)
    kPlaying,       // player_ plays an uploaded sequence
    kBackendFlies,  // the backend flies an uploaded sequence itself
  };

  void Handle(const Frame& frame, double now_s);
  void HandlePositionTarget(const SetPositionTargetLocalNed& m, double now_s);
  void HandleAttitudeTarget(const SetAttitudeTarget& m, double now_s);
  void HandleTimesync(const Timesync& t, const Frame& frame, double now_s);
  void HandleCommand(const CommandLong& c, const Frame& frame);
  uint8_t StartMission();
  uint8_t SetMode(const CommandLong& c);
  bool RefusedNonFinite(const std::string& field);
  void FollowSetpoint(double now_s);
  void Periodic(double now_s);
  void StepBackend(double now_s);
  void PlayStep(double step_s);
  void WatchBackendFlight();
  void SendHeartbeat(double now_s, const VehicleState& state);
  void SendTelemetry(double now_s, const VehicleState& state);
  void CheckSetpointTimeout(double now_s, const VehicleState& state);
  void Status(uint8_t severity, const std::string& text);

  Link link_;
  VehicleBackend& backend_;
  VehicleOptions options_;
  MissionServer missions_;
  VehicleStats stats_;
  double boot_s_;
  double next_heartbeat_s_ = 0, next_telemetry_s_ = 0, last_step_s_ = 0;
  double last_setpoint_s_ = 0;
  Control control_ = Control::kIdle;
  formats::Mode commanded_ = formats::Mode::kWheel;       // the last mode given to the backend
  formats::Mode announced_mode_ = formats::Mode::kWheel;  // in the last HEARTBEAT
  formats::Setpoint setpoint_;                  // what the setpoint messages have said so far
  std::optional<SequencePlayer> player_;        // while control_ is kPlaying
};

}  // namespace capsule::firmware_bridge
