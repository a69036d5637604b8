// Setpoint sequences: the setpoints of a trajectory (formats/trajectory.h, read from
// trajectory.json by formats::ReadTrajectoryFile) and checking a sequence against the
// robot's limits before sending.
//
// Limits (docs/firmware_bridge.md, "Limits"):
//   air items:   0 <= thrust_n <= 2 rotors.max_thrust_n,
//                tilt(attitude_wxyz) <= control.aerial.max_tilt_deg,
//                |velocity_mps| <= bridge.max_air_speed_mps;
//   wheel items: |forward_speed_mps| <= servos.speed_limit_rad_s * geometry.wheel_radius_m;
//   every item:  t_s strictly increasing, finite values,
//                |p_WA[k+1] - p_WA[k]| <= bridge.max_setpoint_jump_m
// (robot file; BridgeConfig, overridden by the command line).
// All positions and velocities are in the map frame W, body vectors in B (FLU).
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "capsule/firmware_bridge/frames.h"
#include "capsule/formats/mode.h"
#include "capsule/formats/trajectory.h"
#include "capsule/robot/robot.h"

namespace capsule::firmware_bridge {

// A sequence of setpoints to stream or upload: a trajectory's (SequenceFrom) or a
// decoded mission's.
struct SetpointSequence {
  double rate_hz = 0;
  std::vector<formats::Setpoint> items;
};

// The setpoints of `trajectory` with each wheel item's forward_accel_mps2, a feed-forward
// for the balance loop that trajectory.json does not hold: (v_k+1 - v_k) / (t_k+1 - t_k)
// to the next item when both are wheel items (wheel, transition), 0 otherwise.
SetpointSequence SequenceFrom(const formats::Trajectory& trajectory);

// The link's own settings, the robot file's `bridge:` section (robot::Bridge says what
// each is; BridgeConfigFrom is the only way to make them): limits beyond the robot's,
// link timing.
struct BridgeConfig : robot::Bridge {
 private:
  BridgeConfig();  // user-provided, so that BridgeConfig{} is no aggregate bypassing it
  friend BridgeConfig BridgeConfigFrom(const robot::Robot& robot);
};

BridgeConfig BridgeConfigFrom(const robot::Robot& robot);

struct SetpointLimits {
  double max_thrust_n = 0;
  double max_tilt_rad = 0;
  double max_wheel_speed_mps = 0;
  double max_air_speed_mps = 0;
  double max_setpoint_jump_m = 0;
};
SetpointLimits LimitsFrom(const robot::Robot& robot, const BridgeConfig& config);

enum class LimitStatus { kWithinLimits, kViolated };
struct LimitViolation {
  size_t index = 0;
  double t_s = 0;
  std::string what;  // "thrust_n 60 outside [0, 54]"
};
struct LimitReport {
  LimitStatus status = LimitStatus::kWithinLimits;
  std::vector<LimitViolation> violations;
  std::string Summary() const;  // the first violations, one a line
};
LimitReport CheckLimits(const SetpointSequence& sequence, const SetpointLimits& limits);

}  // namespace capsule::firmware_bridge
