// Watching a vehicle fly its uploaded sequence after MAV_CMD_MISSION_START was
// acknowledged: records LOCAL_POSITION_NED against the setpoint in force on the
// setpoint clock (formats/setpoint_clock.h, held for lift-off and touch-down by the
// vehicle's HEARTBEAT mode as the vehicle holds its own); ends when the vehicle says
// "mission flown" (STATUSTEXT), says the mission failed (a STATUSTEXT of severity error
// starting "mission"), the link is lost, `interrupt` is set (a hold is requested first)
// or the sequence's duration plus mode_switch_timeout_s has passed. A vehicle that says
// "mission flown" while its last LOCAL_POSITION_NED is farther from the last setpoint's
// position than formats::kArrivalMinM (formats/arrival.h; the watch knows no map) has
// not flown the mission: kStoppedShort, the message says where it stopped.
#pragma once

#include <atomic>
#include <string>
#include <vector>

#include "capsule/firmware_bridge/link.h"
#include "capsule/firmware_bridge/streamer.h"
#include "capsule/firmware_bridge/tracking.h"

namespace capsule::firmware_bridge {

enum class WatchStatus { kFlown, kStoppedShort, kFailed, kLinkLost, kTimedOut, kInterrupted };
const char* ToString(WatchStatus status);

struct WatchResult {
  WatchStatus status = WatchStatus::kTimedOut;
  std::string message;          // the vehicle's STATUSTEXT, or what stopped the watch
  double duration_s = 0;
  double mode_wait_s = 0;       // the setpoint clock held for lift-off and touch-down
  Tracking tracking;
  std::vector<TelemetrySample> telemetry;
  std::string Summary() const;
};

WatchResult WatchMission(Link& link, const SetpointSequence& sequence, const StreamOptions& options,
                         const std::atomic<bool>& interrupt, const ProgressFn& progress);

}  // namespace capsule::firmware_bridge
