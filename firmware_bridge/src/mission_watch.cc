#include "capsule/firmware_bridge/mission_watch.h"

#include <iomanip>
#include <optional>
#include <sstream>
#include <tuple>

#include "capsule/formats/arrival.h"
#include "capsule/formats/enum_names.h"
#include "capsule/formats/setpoint_clock.h"
#include "ground_session.h"

namespace capsule::firmware_bridge {
namespace {

constexpr double kLookS = 0.005;  // the watch's period

// What the vehicle's STATUSTEXTs say of the mission, when they say it ended.
std::optional<std::pair<WatchStatus, std::string>> MissionEnd(GroundSession& s) {
  std::optional<std::pair<WatchStatus, std::string>> end;
  for (const auto& [severity, text] : s.TakeStatusTexts()) {
    if (text.rfind("mission flown", 0) == 0) {
      end = {WatchStatus::kFlown, text};
    } else if (severity <= mav::kSeverityError && text.rfind("mission", 0) == 0) {
      end = {WatchStatus::kFailed, text};
    }
  }
  return end;
}

}  // namespace

constexpr formats::EnumNames<WatchStatus, 6> kWatchStatusNames{{
    {WatchStatus::kFlown, "flown"}, {WatchStatus::kStoppedShort, "stopped short"}, {WatchStatus::kFailed, "failed"},
    {WatchStatus::kLinkLost, "link lost"}, {WatchStatus::kTimedOut, "timed out"},
    {WatchStatus::kInterrupted, "interrupted (hold requested)"}}};

const char* ToString(WatchStatus status) { return formats::NameOf(kWatchStatusNames, status, "unknown"); }

std::string WatchResult::Summary() const {
  std::ostringstream s = SummaryStart(ToString(status), message);
  s << ": " << duration_s << " s, waited " << mode_wait_s << " s for lift-off/touch-down, "
    << telemetry.size() << " telemetry samples, " << TrackingSummary(tracking);
  return s.str();
}

WatchResult WatchMission(Link& link, const SetpointSequence& seq, const StreamOptions& o,
                         const std::atomic<bool>& interrupt, const ProgressFn& progress) {
  WatchResult w;
  if (seq.items.empty()) {
    w.status = WatchStatus::kFlown;
    return w;
  }
  GroundSession s(link, o);
  const double start = s.now();
  s.AssumeHeartbeat();  // the mission start was just acknowledged
  const double t_first = seq.items.front().t_s;
  const double span = seq.items.back().t_s - t_first;
  formats::SetpointClock clock(seq.items, t_first);
  s.Record(0, 0);
  double next_progress = start + o.progress_period_s;
  double last = start;
  while (true) {
    s.Receive(kLookS);
    s.SendHeartbeatIfDue();
    const double now = s.now();
    clock.Advance(now - last, s.vehicle_mode());
    last = now;
    s.Record(clock.index(), clock.t_s() - t_first);
    if (auto end = MissionEnd(s)) {
      std::tie(w.status, w.message) = *end;
      break;
    }
    if (interrupt.load()) {
      w.status = WatchStatus::kInterrupted;
      w.message = s.RequestHold() ? "hold acknowledged" : "hold not acknowledged";
      break;
    }
    if (s.link_lost()) {
      w.status = WatchStatus::kLinkLost;
      std::ostringstream m;
      m << "no heartbeat for " << o.config.link_timeout_s << " s at setpoint " << clock.index();
      w.message = m.str();
      break;
    }
    if (now - start > span + o.mode_switch_timeout_s) {
      w.status = WatchStatus::kTimedOut;
      w.message = "the vehicle did not finish the mission";
      break;
    }
    if (progress && now >= next_progress) {
      next_progress += o.progress_period_s;
      std::ostringstream line;
      line << "t " << seq.items[clock.index()].t_s << " / " << seq.items.back().t_s << " s, mode "
           << VehicleModeName(s.vehicle_mode()) << ", telemetry " << s.telemetry_count();
      progress(line.str());
    }
  }
  w.duration_s = s.now() - start;
  w.mode_wait_s = clock.waited_s();
  w.telemetry = s.TakeTelemetry();
  w.tracking = TrackingOf(seq, w.telemetry);
  if (w.status == WatchStatus::kFlown && !w.telemetry.empty()) {
    const formats::Arrival arrival =
        formats::ArrivalOf(w.telemetry.back().p_WA, seq.items.back().p_WA, formats::ArrivalToleranceM(0));
    if (!arrival.reached) {
      w.status = WatchStatus::kStoppedShort;
      w.message += (w.message.empty() ? "" : "; ") + ("the vehicle " + arrival.Text());
    }
  }
  return w;
}

}  // namespace capsule::firmware_bridge
