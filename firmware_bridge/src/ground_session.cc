#include "ground_session.h"

#include <algorithm>
#include <iomanip>

#include "capsule/firmware_bridge/setpoint_messages.h"

namespace capsule::firmware_bridge {

using formats::Mode;

void GroundSession::SendHeartbeatIfDue() {
  const double t = now();
  if (t < next_heartbeat_s_) return;
  next_heartbeat_s_ = t + 1.0 / o_.config.heartbeat_rate_hz;
  Heartbeat hb;
  hb.type = mav::kTypeGcs;
  hb.autopilot = mav::kAutopilotInvalid;
  hb.system_status = mav::kStateActive;
  link_.Send(hb);
}

void GroundSession::Receive(double wait_s) {
  Frame f;
  const double end = now() + wait_s;
  while (true) {
    const double left = end - now();
    if (!link_.Poll(&f, left > 0 ? left : 0)) return;
    Handle(f);
    if (now() >= end) return;
  }
}

void GroundSession::Handle(const Frame& f) {
  if (f.system_id != o_.target_system) return;
  if (auto hb = Decode<Heartbeat>(f)) {
    last_heartbeat_s_ = now();
    have_heartbeat_ = true;
    if (const std::optional<Mode> m = ModeFromCustomMode(hb->custom_mode)) mode_ = *m;
  } else if (auto e = Decode<PositionTargetLocalNed>(f)) {
    if (pending_.erase(e->time_boot_ms) > 0) ++acknowledged_;
  } else if (auto ack = Decode<CommandAck>(f)) {
    if (ack->command == mav::kCmdDoSetMode && command_pending_) {
      command_pending_ = false;
      ++commands_acknowledged_;
      command_result_ = ack->result;
      command_answered_ = true;
    }
  } else if (auto t = Decode<Timesync>(f)) {
    if (t->tc1 == 0) return;  // a request, not our answer
    const double t_now = now();
    const double sent = static_cast<double>(t->ts1) * 1e-9;
    const double rtt = t_now - sent;
    if (rtt >= 0 && rtt < 10) {
      rtts_s_.push_back(rtt);
      offset_sum_s_ += static_cast<double>(t->tc1) * 1e-9 - (sent + t_now) / 2;
    }
  } else if (auto lp = Decode<LocalPositionNed>(f)) {
    if (!recording_) return;
    TelemetrySample s;
    s.t_s = clock_s_;
    s.p_WA = NedToWorld({lp->x, lp->y, lp->z});
    s.v_WB_W = NedToWorld({lp->vx, lp->vy, lp->vz});
    s.roll_pitch_yaw_ned = attitude_;
    s.mode = mode_;
    s.setpoint_index = in_force_;
    telemetry_.push_back(s);
  } else if (auto a = Decode<Attitude>(f)) {
    attitude_ = {a->roll, a->pitch, a->yaw};
  } else if (auto st = Decode<StatusText>(f)) {
    status_texts_.emplace_back(st->severity, st->Text());
  }
}

void GroundSession::SendSetpoint(const formats::Setpoint& s, uint32_t time_boot_ms) {
  const uint8_t sys = o_.target_system, comp = o_.target_component;
  if (!formats::IsFlight(s.mode)) link_.Send(WheelPositionTargetFor(s, time_boot_ms, sys, comp));
  link_.Send(PositionTargetFor(s, time_boot_ms, sys, comp));
  if (formats::IsFlight(s.mode)) link_.Send(AttitudeTargetFor(s, o_.max_total_thrust_n, time_boot_ms, sys, comp));
}

void GroundSession::SendCountedSetpoint(const formats::Setpoint& s, uint32_t time_boot_ms) {
  SendSetpoint(s, time_boot_ms);
  pending_.insert(time_boot_ms);
}

uint32_t GroundSession::NextBootMs(double base_s) {
  last_boot_ms_ = std::max(static_cast<uint32_t>((now() - base_s) * 1000) + 1, last_boot_ms_ + 1);
  return last_boot_ms_;
}

void GroundSession::RequestMode(Mode mode) {
  requested_ = mode;
  command_attempts_ = 0;
  SendModeCommand();
}

void GroundSession::SendModeCommand() {
  CommandLong c = SetModeCommand(requested_, o_.target_system, o_.target_component);
  c.confirmation = static_cast<uint8_t>(std::min(command_attempts_, 255));
  link_.Send(c);
  ++commands_sent_;
  command_pending_ = true;
  command_answered_ = false;
  command_sent_s_ = now();
}

bool GroundSession::RetryModeIfDue() {
  if (!command_pending_ || now() - command_sent_s_ < o_.config.command_timeout_s) return true;
  if (++command_attempts_ > o_.command_retries) return false;
  SendModeCommand();
  return true;
}

bool GroundSession::RequestHold() {
  RequestMode(Mode::kHold);
  const double end = now() + o_.config.command_timeout_s * (o_.command_retries + 1);
  while (!command_answered_ && now() < end) {
    RetryModeIfDue();
    Receive(0.01);
  }
  return command_answered_;
}

void GroundSession::SendTimesyncRequest() {
  Timesync t;
  t.tc1 = 0;
  t.ts1 = static_cast<int64_t>(now() * 1e9);
  t.target_system = o_.target_system;
  t.target_component = o_.target_component;
  link_.Send(t);
}

bool GroundSession::TimesyncFigures(double* rtt_mean_s, double* rtt_max_s, double* offset_s) const {
  if (rtts_s_.empty()) return false;
  double sum = 0;
  for (double v : rtts_s_) sum += v;
  const double n = static_cast<double>(rtts_s_.size());
  *rtt_mean_s = sum / n;
  *rtt_max_s = *std::max_element(rtts_s_.begin(), rtts_s_.end());
  *offset_s = offset_sum_s_ / n;
  return true;
}

void GroundSession::AssumeHeartbeat() {
  last_heartbeat_s_ = now();
  have_heartbeat_ = true;
}

bool GroundSession::link_lost() const {
  return have_heartbeat_ && now() - last_heartbeat_s_ > o_.config.link_timeout_s;
}

void GroundSession::Record(size_t in_force, double clock_s) {
  recording_ = true;
  in_force_ = in_force;
  clock_s_ = clock_s;
}

std::ostringstream SummaryStart(const char* status, const std::string& message) {
  std::ostringstream s;
  s << status;
  if (!message.empty()) s << " (" << message << ")";
  s << std::fixed << std::setprecision(3);
  return s;
}

}  // namespace capsule::firmware_bridge
