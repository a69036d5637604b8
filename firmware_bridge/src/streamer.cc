#include "capsule/firmware_bridge/streamer.h"

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <optional>
#include <sstream>

#include "capsule/formats/enum_names.h"
#include "capsule/formats/setpoint_clock.h"
#include "ground_session.h"

namespace capsule::firmware_bridge {

using formats::ClockGate;
using formats::Mode;
using formats::Setpoint;

namespace {

constexpr double kFinalEchoWaitS = 1.0;  // s, for the last setpoints' echoes
constexpr double kMaxWaitS = 0.005;      // the timed stream's longest wait between looks

double Percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const size_t i = static_cast<size_t>(std::ceil(p * static_cast<double>(v.size()))) - 1;
  return v[std::min(i, v.size() - 1)];
}

// Why a stage of the stream stopped it.
struct Stop {
  StreamStatus status;
  std::string message;
};

std::string NoAnswerToMode(Mode mode) { return std::string("no answer to mode ") + VehicleModeName(mode); }

std::optional<Stop> WaitForHeartbeat(GroundSession& s, const StreamOptions& o, const std::atomic<bool>& interrupt) {
  const double deadline = s.now() + o.config.heartbeat_wait_s;
  while (!s.have_heartbeat()) {
    if (interrupt.load()) return Stop{StreamStatus::kInterrupted, "before the vehicle answered"};
    if (s.now() > deadline) {
      std::ostringstream m;
      m << "none within " << o.config.heartbeat_wait_s << " s";
      return Stop{StreamStatus::kNoHeartbeat, m.str()};
    }
    s.SendHeartbeatIfDue();
    s.Receive(0.05);
  }
  return std::nullopt;
}

void SynchroniseTime(GroundSession& s, const StreamOptions& o, StreamResult* r) {
  for (int i = 0; i < o.timesync_exchanges; ++i) {
    s.SendTimesyncRequest();
    s.Receive(0.02);
  }
  s.Receive(0.05);
  s.TimesyncFigures(&r->rtt_mean_s, &r->rtt_max_s, &r->clock_offset_s);
}

// The first setpoint for prestream_s, then its mode requested; the pre-stream goes on
// until the vehicle answers.
std::optional<Stop> PreStream(GroundSession& s, const SetpointSequence& seq, const StreamOptions& o,
                              double base_s, const std::atomic<bool>& interrupt) {
  const Setpoint& first = seq.items.front();
  const Mode wanted = VehicleModeFor(first.mode);
  const double period = 1.0 / seq.rate_hz;
  const double prestream_end = s.now() + o.config.prestream_s;
  bool requested = false;
  double next_send = s.now();
  while (!interrupt.load()) {
    if (s.link_lost()) return Stop{StreamStatus::kLinkLost, "during the pre-stream"};
    const double t = s.now();
    if (t >= next_send) {
      s.SendSetpoint(first, s.NextBootMs(base_s));
      next_send += period;
    }
    s.SendHeartbeatIfDue();
    if (t >= prestream_end && !requested) {
      s.RequestMode(wanted);
      requested = true;
    }
    if (requested && s.mode_answered()) {
      if (s.mode_result() == mav::kResultAccepted) return std::nullopt;
      return Stop{StreamStatus::kModeRefused, std::string("mode ") + VehicleModeName(wanted) +
                                                  " refused, MAV_RESULT " + std::to_string(s.mode_result())};
    }
    if (requested && !s.RetryModeIfDue()) return Stop{StreamStatus::kModeRefused, NoAnswerToMode(wanted)};
    s.Receive(std::max(0.0, std::min(next_send - s.now(), 0.01)));
  }
  return std::nullopt;  // interrupted: the timed stream reports it
}

// The timed stream: each setpoint when the setpoint clock reaches it.
class TimedStream {
 public:
  TimedStream(GroundSession& s, const SetpointSequence& seq, const StreamOptions& o, double base_s,
              const std::atomic<bool>& interrupt, const ProgressFn& progress, StreamResult* r)
      : s_(s), seq_(seq), o_(o), base_s_(base_s), interrupt_(interrupt), progress_(progress), r_(r),
        clock_(seq.items, seq.items.front().t_s), period_s_(1.0 / seq.rate_hz) {}

  std::optional<Stop> Run() {
    s_.Record(0, 0);
    double last = s_.now();
    next_progress_s_ = last + o_.progress_period_s;
    while (true) {
      const double now = s_.now();
      const bool ran = clock_.Advance(now - last, s_.vehicle_mode());
      last = now;
      s_.Record(clock_.index(), clock_.t_s() - seq_.items.front().t_s);
      if (std::optional<Stop> stop = Checks(ran)) return stop;
      if (ran) {
        ReportWaitIfOver();
        while (next_ <= clock_.index()) Send(next_++);
        if (next_ == seq_.items.size()) return std::nullopt;
        s_.Receive(std::clamp(seq_.items[next_].t_s - clock_.t_s(), 0.0, kMaxWaitS));
      } else {
        if (std::optional<Stop> stop = Hold()) return stop;
      }
      s_.SendHeartbeatIfDue();
    }
  }

  const std::vector<double>& lateness() const { return lateness_; }
  double waited_s() const { return clock_.waited_s(); }

 private:
  std::optional<Stop> Checks(bool ran) {
    if (interrupt_.load()) return Stop{StreamStatus::kInterrupted, ""};
    if (s_.link_lost()) {
      std::ostringstream m;
      if (ran) {
        m << "no heartbeat for " << o_.config.link_timeout_s << " s at setpoint " << next_;
      } else {
        m << "no heartbeat while waiting for the vehicle to " << ToString(clock_.holding());
      }
      return Stop{StreamStatus::kLinkLost, m.str()};
    }
    if (ran && next_ > 0 && !s_.RetryModeIfDue()) {
      return Stop{StreamStatus::kModeRefused, NoAnswerToMode(s_.requested_mode())};
    }
    return std::nullopt;
  }

  // Sends setpoint i, first asking for its mode where it changes.
  void Send(size_t i) {
    const Setpoint& sp = seq_.items[i];
    const Mode mode = VehicleModeFor(sp.mode);
    if (mode != s_.requested_mode()) s_.RequestMode(mode);
    s_.SendCountedSetpoint(sp, s_.NextBootMs(base_s_));
    last_send_s_ = s_.now();
    ++r_->sent;
    const double late = clock_.t_s() - sp.t_s;
    lateness_.push_back(late);
    if (late > period_s_ / 2) ++r_->late;
    if (progress_ && last_send_s_ >= next_progress_s_) {
      next_progress_s_ += o_.progress_period_s;
      std::ostringstream line;
      line << "t " << sp.t_s << " / " << seq_.items.back().t_s << " s, sent " << r_->sent << ", acknowledged "
           << s_.acknowledged() << ", mode " << VehicleModeName(s_.vehicle_mode()) << ", vehicle frames lost "
           << s_.frames_lost();
      progress_(line.str());
    }
  }

  // The clock holds for the vehicle: the setpoint in force again every period.
  std::optional<Stop> Hold() {
    held_gate_ = clock_.holding();
    held_s_ = clock_.current_wait_s();
    if (held_s_ > o_.mode_switch_timeout_s) {
      std::ostringstream m;
      m << "the vehicle did not " << ToString(held_gate_) << " within " << o_.mode_switch_timeout_s << " s";
      return Stop{StreamStatus::kModeRefused, m.str()};
    }
    if (!s_.RetryModeIfDue()) return Stop{StreamStatus::kModeRefused, NoAnswerToMode(s_.requested_mode())};
    const double now = s_.now();
    if (now >= last_send_s_ + period_s_) {
      s_.SendSetpoint(seq_.items[clock_.index()], s_.NextBootMs(base_s_));
      last_send_s_ = now;
    }
    s_.Receive(std::clamp(last_send_s_ + period_s_ - s_.now(), 0.0, kMaxWaitS));
    return std::nullopt;
  }

  // A hold just ended: said when it was longer than the loop's own latency.
  void ReportWaitIfOver() {
    if (held_gate_ == ClockGate::kNone) return;
    if (progress_ && held_s_ >= 0.01) {
      std::ostringstream line;
      line << std::fixed << std::setprecision(2) << "waited " << held_s_ << " s for the vehicle to "
           << ToString(held_gate_);
      progress_(line.str());
    }
    held_gate_ = ClockGate::kNone;
  }

  GroundSession& s_;
  const SetpointSequence& seq_;
  const StreamOptions& o_;
  double base_s_;
  const std::atomic<bool>& interrupt_;
  const ProgressFn& progress_;
  StreamResult* r_;
  formats::SetpointClock clock_;
  double period_s_;
  size_t next_ = 0;
  double last_send_s_ = 0;
  double next_progress_s_ = 0;
  ClockGate held_gate_ = ClockGate::kNone;
  double held_s_ = 0;
  std::vector<double> lateness_;
};

void JitterFigures(const std::vector<double>& lateness, StreamResult* r) {
  if (lateness.empty()) return;
  std::vector<double> abs_late(lateness.size());
  std::transform(lateness.begin(), lateness.end(), abs_late.begin(), [](double v) { return std::abs(v); });
  r->jitter_p50_s = Percentile(abs_late, 0.5);
  r->jitter_p99_s = Percentile(abs_late, 0.99);
  r->jitter_max_s = *std::max_element(abs_late.begin(), abs_late.end());
}

}  // namespace

StreamOptions StreamOptionsFrom(const robot::Robot& robot) {
  StreamOptions o(BridgeConfigFrom(robot));
  o.max_total_thrust_n = 2 * robot.rotors.max_thrust_n;
  return o;
}

constexpr formats::EnumNames<StreamStatus, 6> kStreamStatusNames{{
    {StreamStatus::kCompleted, "completed"}, {StreamStatus::kLimitsViolated, "refused: setpoints break the limits"},
    {StreamStatus::kNoHeartbeat, "no heartbeat from the vehicle"},
    {StreamStatus::kModeRefused, "mode change refused or unanswered"}, {StreamStatus::kLinkLost, "link lost"},
    {StreamStatus::kInterrupted, "interrupted (hold requested)"}}};

const char* ToString(StreamStatus status) { return formats::NameOf(kStreamStatusNames, status, "unknown"); }

std::string StreamResult::Summary() const {
  std::ostringstream s = SummaryStart(ToString(status), message);  // 3 decimals: milliseconds and seconds
  s << ": sent " << sent << ", acknowledged " << acknowledged << " (" << std::setprecision(1)
    << (sent ? 100.0 * static_cast<double>(sent - std::min(sent, acknowledged)) / static_cast<double>(sent) : 0.0)
    << std::setprecision(3) << " % unacknowledged), late " << late << ", jitter p50 " << jitter_p50_s * 1e3
    << " ms p99 " << jitter_p99_s * 1e3 << " ms max " << jitter_max_s * 1e3
    << " ms, round trip " << rtt_mean_s * 1e3 << " ms (max " << rtt_max_s * 1e3
    << " ms), commands " << commands_acknowledged << "/" << commands_sent
    << " acknowledged, waited " << mode_wait_s << " s for lift-off/touch-down, vehicle frames lost " << frames_lost << " of " << frames_received + frames_lost
    << ", " << TrackingSummary(tracking);
  return s.str();
}

StreamResult StreamSetpoints(Link& link, const SetpointSequence& seq, const SetpointLimits& limits,
                             const StreamOptions& o, const std::atomic<bool>& interrupt,
                             const ProgressFn& progress) {
  StreamResult r;
  const double start = link.Now();
  GroundSession s(link, o);
  auto finish = [&](const Stop& stop) {
    r.status = stop.status;
    r.message = stop.message;
    r.acknowledged = s.acknowledged();
    r.commands_sent = s.commands_sent();
    r.commands_acknowledged = s.commands_acknowledged();
    r.telemetry = s.TakeTelemetry();
    r.tracking = TrackingOf(seq, r.telemetry);
    r.duration_s = link.Now() - start;
    r.frames_lost = link.received().lost;
    r.frames_received = link.received().frames;
    return r;
  };
  const LimitReport report = CheckLimits(seq, limits);
  if (report.status != LimitStatus::kWithinLimits) return finish({StreamStatus::kLimitsViolated, report.Summary()});
  if (seq.items.empty()) return finish({StreamStatus::kCompleted, "no setpoints"});
  if (std::optional<Stop> stop = WaitForHeartbeat(s, o, interrupt)) return finish(*stop);
  SynchroniseTime(s, o, &r);
  const double base_s = s.now();
  if (std::optional<Stop> stop = PreStream(s, seq, o, base_s, interrupt)) return finish(*stop);
  TimedStream stream(s, seq, o, base_s, interrupt, progress, &r);
  Stop stop = stream.Run().value_or(Stop{StreamStatus::kCompleted, ""});
  r.mode_wait_s = stream.waited_s();
  if (stop.status == StreamStatus::kInterrupted) {
    stop.message = s.RequestHold() ? "hold acknowledged" : "hold not acknowledged";  // hold first, then report
  } else {
    // The last echoes: wait until every setpoint is answered, or for at most 1 s (a busy
    // machine or a slow link delays them; lost ones never come).
    const double end = s.now() + kFinalEchoWaitS;
    while (s.pending_echoes() > 0 && s.now() < end) s.Receive(0.01);
  }
  JitterFigures(stream.lateness(), &r);
  return finish(stop);
}

}  // namespace capsule::firmware_bridge
