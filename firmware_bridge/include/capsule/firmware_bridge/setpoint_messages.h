// Setpoints (map frame W, body B) to MAVLink messages and back, through frames.h.
//
// Air items: SET_POSITION_TARGET_LOCAL_NED in MAV_FRAME_LOCAL_NED with position,
// velocity and yaw (accelerations and yaw rate ignored), and SET_ATTITUDE_TARGET with
// the attitude, the feed-forward body rates (FRD) and
//   thrust = thrust_n / (2 rotors.max_thrust_n)   (normalised collective thrust).
// Wheel items: SET_POSITION_TARGET_LOCAL_NED in MAV_FRAME_BODY_NED with vx = the
// forward speed and yaw_rate = the yaw rate about the NED down axis (= -yaw rate
// about z_W); position, accelerations and yaw ignored.
//
// Mission items (one per setpoint): MISSION_ITEM_INT, MAV_CMD_NAV_WAYPOINT in
// MAV_FRAME_LOCAL_NED, x = round(1e4 x_NED), y = round(1e4 y_NED), z = z_NED,
// param1 = t_s, param2 = mode index (0 wheel, 1 transition, 2 takeoff, 3 air,
// 4 landing), param3 = thrust_n (air) or forward_speed_mps (wheel), param4 = yaw in NED.
// Velocity, attitude and rates are not carried: the mission is the path, and read
// back is compared item by item as sent.
#pragma once

#include <cstdint>

#include "capsule/firmware_bridge/messages.h"
#include "capsule/firmware_bridge/setpoints.h"

namespace capsule::firmware_bridge {

// POSITION_TARGET_TYPEMASK and ATTITUDE_TARGET_TYPEMASK bits (common.xml).
constexpr uint16_t kIgnorePosition = 1 | 2 | 4;
constexpr uint16_t kIgnoreVelocity = 8 | 16 | 32;
constexpr uint16_t kIgnoreAcceleration = 64 | 128 | 256;
constexpr uint16_t kIgnoreYaw = 1024;
constexpr uint16_t kIgnoreYawRate = 2048;
constexpr uint8_t kIgnoreBodyRates = 1 | 2 | 4;
constexpr uint8_t kIgnoreThrottle = 64;
constexpr uint8_t kIgnoreAttitude = 128;

SetPositionTargetLocalNed PositionTargetFor(const Setpoint& s, uint32_t time_boot_ms,
                                            uint8_t target_system, uint8_t target_component);
SetAttitudeTarget AttitudeTargetFor(const Setpoint& s, double max_total_thrust_n,
                                    uint32_t time_boot_ms, uint8_t target_system,
                                    uint8_t target_component);
// The inverse: update `s` with what the message carries (its mask respected).
void ApplyPositionTarget(const SetPositionTargetLocalNed& m, Setpoint* s);
void ApplyAttitudeTarget(const SetAttitudeTarget& m, double max_total_thrust_n, Setpoint* s);

MissionItemInt MissionItemFor(const Setpoint& s, uint16_t seq, uint8_t target_system,
                              uint8_t target_component);
Setpoint SetpointFromMissionItem(const MissionItemInt& item);
// Field-by-field equality of the parts of an item the mission protocol transfers.
bool SameMissionItem(const MissionItemInt& a, const MissionItemInt& b);

}  // namespace capsule::firmware_bridge
