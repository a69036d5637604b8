// The ground's side of a link to one vehicle, shared by the streamer (streamer.h) and
// the mission watch (mission_watch.h): our HEARTBEAT at its rate; the vehicle's mode
// from its HEARTBEAT and the time of the last one; the echoes of setpoints still
// pending; one mode command at a time, sent again until answered; TIMESYNC round trips;
// the vehicle's telemetry against the setpoint in force; its STATUSTEXTs.
#pragma once

#include <cstdint>
#include <set>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "capsule/firmware_bridge/streamer.h"

namespace capsule::firmware_bridge {

class GroundSession {
 public:
  GroundSession(Link& link, const StreamOptions& options) : link_(link), o_(options) {}

  double now() const { return link_.Now(); }
  void SendHeartbeatIfDue();
  // Receives for up to wait_s, handling what comes.
  void Receive(double wait_s);

  // The setpoint's messages (setpoint_messages.h) with this time stamp.
  void SendSetpoint(const formats::Setpoint& s, uint32_t time_boot_ms);
  // A setpoint counted in the stream: its echo is awaited.
  void SendCountedSetpoint(const formats::Setpoint& s, uint32_t time_boot_ms);
  // time_boot_ms for the next setpoint: ms since `base_s`, strictly increasing (it is
  // the key of the echo, and setpoints sent back to back after a stall would otherwise
  // share a millisecond).
  uint32_t NextBootMs(double base_s);

  // A new mode command (its attempts counted from 0).
  void RequestMode(formats::Mode mode);
  // Sends an unanswered mode command again when due; false once the retries are used up.
  bool RetryModeIfDue();
  bool mode_answered() const { return command_answered_; }
  uint8_t mode_result() const { return command_result_; }
  formats::Mode requested_mode() const { return requested_; }
  // Asks for hold and waits for the answer (the retries' time at most); true when answered.
  bool RequestHold();

  void SendTimesyncRequest();
  // Mean and largest round trip and the mean clock offset, when an answer came.
  bool TimesyncFigures(double* rtt_mean_s, double* rtt_max_s, double* offset_s) const;

  bool have_heartbeat() const { return have_heartbeat_; }
  // A heartbeat is taken as just received (the watch starts after an acknowledged start).
  void AssumeHeartbeat();
  bool link_lost() const;
  formats::Mode vehicle_mode() const { return mode_; }

  // Telemetry is recorded from now on, against `in_force` on the setpoint clock `clock_s`.
  void Record(size_t in_force, double clock_s);
  std::vector<TelemetrySample> TakeTelemetry() { return std::move(telemetry_); }
  size_t telemetry_count() const { return telemetry_.size(); }
  size_t pending_echoes() const { return pending_.size(); }
  size_t acknowledged() const { return acknowledged_; }
  uint64_t frames_lost() const { return link_.received().lost; }
  size_t commands_sent() const { return commands_sent_; }
  size_t commands_acknowledged() const { return commands_acknowledged_; }
  // The STATUSTEXTs (severity, text) received since the last call.
  std::vector<std::pair<uint8_t, std::string>> TakeStatusTexts() { return std::move(status_texts_); }

 private:
  void Handle(const Frame& f);
  void SendModeCommand();

  Link& link_;
  const StreamOptions& o_;
  double next_heartbeat_s_ = 0;
  double last_heartbeat_s_ = 0;
  bool have_heartbeat_ = false;
  formats::Mode mode_ = formats::Mode::kWheel;
  std::set<uint32_t> pending_;
  size_t acknowledged_ = 0;
  uint32_t last_boot_ms_ = 0;
  // The mode command in flight.
  formats::Mode requested_ = formats::Mode::kWheel;
  bool command_pending_ = false, command_answered_ = false;
  uint8_t command_result_ = 0;
  int command_attempts_ = 0;
  double command_sent_s_ = 0;
  size_t commands_sent_ = 0, commands_acknowledged_ = 0;
  std::vector<double> rtts_s_;
  double offset_sum_s_ = 0;
  bool recording_ = false;
  size_t in_force_ = 0;
  double clock_s_ = 0;
  Vec3 attitude_ = Vec3::Zero();
  std::vector<TelemetrySample> telemetry_;
  std::vector<std::pair<uint8_t, std::string>> status_texts_;
};

// The start of a stream's or a watch's one-line summary: "status (message)", the message
// left out when empty, the stream set to 3 decimals for the figures that follow.
std::ostringstream SummaryStart(const char* status, const std::string& message);

}  // namespace capsule::firmware_bridge
