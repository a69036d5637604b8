// Streaming a setpoint sequence to a vehicle the way offboard control expects.
//
// 1. wait for the vehicle's HEARTBEAT (ours goes out at heartbeat_rate_hz throughout);
// 2. synchronise time with TIMESYNC (round trip and offset, several exchanges);
// 3. stream the first setpoint for prestream_s;
// 4. request the first setpoint's mode (COMMAND_LONG MAV_CMD_DO_SET_MODE, custom mode
//    of vehicle_modes.h) and wait for its COMMAND_ACK, retrying;
// 5. send each setpoint when the setpoint clock (formats/setpoint_clock.h) reaches its
//    t_s (setpoint_messages.h), the vehicle's mode from its HEARTBEAT; a change of mode
//    on the way is requested the same way; while the clock holds at the take-off's
//    first setpoint (until the vehicle reports air) or at the landing's last (until it
//    reports wheel), the setpoint in force is sent again every period: the onboard
//    times its lift-off and touch-down itself;
// 6. stop with kLinkLost when no heartbeat came for link_timeout_s, and on an
//    interrupt request kHold first.
// Statistics: setpoints sent and acknowledged (echoed back by the vehicle as
// POSITION_TARGET_LOCAL_NED with the same time_boot_ms), late ones (sent more than half
// a period after their time on the setpoint clock), send-time jitter (p50, p99, max of
// that lateness), TIMESYNC round trip, and the frames the vehicle's sequence numbers
// say were lost. Tracking (tracking.h): each LOCAL_POSITION_NED received during the
// stream against the setpoint in force on the setpoint clock at its arrival.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "capsule/firmware_bridge/link.h"
#include "capsule/firmware_bridge/setpoints.h"
#include "capsule/firmware_bridge/tracking.h"
#include "capsule/firmware_bridge/vehicle_modes.h"

namespace capsule::firmware_bridge {

// The ground's settings: link timing from the robot file (StreamOptionsFrom, the only
// way to make them), the rest the streamer's own.
struct StreamOptions {
  uint8_t target_system = 1;
  uint8_t target_component = 1;
  BridgeConfig config;         // the robot file's bridge section (heartbeat_wait_s, command_timeout_s, ...)
  double max_total_thrust_n;   // 2 rotors.max_thrust_n: thrust 1.0 in SET_ATTITUDE_TARGET
  int command_retries = 5;
  int timesync_exchanges = 5;
  double mode_switch_timeout_s = 30;    // the longest of those holds
  double progress_period_s = 1;

 private:
  explicit StreamOptions(const BridgeConfig& c) : config(c) {}
  friend StreamOptions StreamOptionsFrom(const robot::Robot& robot);
};

// Options from the robot file: BridgeConfigFrom and the thrust normalisation
// 2 rotors.max_thrust_n.
StreamOptions StreamOptionsFrom(const robot::Robot& robot);

enum class StreamStatus { kCompleted, kLimitsViolated, kNoHeartbeat, kModeRefused, kLinkLost, kInterrupted };
const char* ToString(StreamStatus status);

struct StreamResult {
  StreamStatus status = StreamStatus::kCompleted;
  std::string message;          // what stopped it, or the limit report
  size_t sent = 0;              // setpoints in the timed stream
  size_t acknowledged = 0;
  size_t late = 0;
  double jitter_p50_s = 0, jitter_p99_s = 0, jitter_max_s = 0;
  double rtt_mean_s = 0, rtt_max_s = 0;
  double clock_offset_s = 0;    // vehicle boot clock minus ours
  size_t commands_sent = 0, commands_acknowledged = 0;
  uint64_t frames_lost = 0;     // from the vehicle's sequence numbers
  uint64_t frames_received = 0;
  double duration_s = 0;
  double mode_wait_s = 0;       // the clock held for lift-off and touch-down
  Tracking tracking;  // TrackingOf(the sequence, telemetry)
  std::vector<TelemetrySample> telemetry;
  std::string Summary() const;
};

using ProgressFn = std::function<void(const std::string& line)>;

StreamResult StreamSetpoints(Link& link, const SetpointSequence& sequence,
                             const SetpointLimits& limits, const StreamOptions& options,
                             const std::atomic<bool>& interrupt, const ProgressFn& progress);

}  // namespace capsule::firmware_bridge
