#include "capsule/firmware_bridge/setpoint_messages.h"

#include <cmath>

namespace capsule::firmware_bridge {
namespace {

float F(double v) { return static_cast<float>(v); }

}  // namespace

SetPositionTargetLocalNed PositionTargetFor(const Setpoint& s, uint32_t time_boot_ms,
                                            uint8_t target_system, uint8_t target_component) {
  SetPositionTargetLocalNed m;
  m.time_boot_ms = time_boot_ms;
  m.target_system = target_system;
  m.target_component = target_component;
  if (IsAirMode(s.mode)) {
    const Vec3 p = WorldToNed(s.p_WB), v = WorldToNed(s.v_WB_W);
    m.coordinate_frame = mav::kFrameLocalNed;
    m.type_mask = kIgnoreAcceleration | kIgnoreYawRate;
    m.x = F(p[0]); m.y = F(p[1]); m.z = F(p[2]);
    m.vx = F(v[0]); m.vy = F(v[1]); m.vz = F(v[2]);
    m.yaw = F(WorldYawToNed(s.yaw_rad));
  } else {
    m.coordinate_frame = mav::kFrameBodyNed;
    m.type_mask = kIgnorePosition | kIgnoreAcceleration | kIgnoreYaw;
    m.vx = F(s.forward_speed_mps);
    m.yaw_rate = F(-s.yaw_rate_rad_s);
  }
  return m;
}

SetAttitudeTarget AttitudeTargetFor(const Setpoint& s, double max_total_thrust_n,
                                    uint32_t time_boot_ms, uint8_t target_system,
                                    uint8_t target_component) {
  SetAttitudeTarget m;
  m.time_boot_ms = time_boot_ms;
  m.target_system = target_system;
  m.target_component = target_component;
  const Quat q = WorldBodyToNedFrd(s.q_WB);
  const Vec3 w = BodyFluToFrd(s.w_WB_B);
  m.q = {F(q[0]), F(q[1]), F(q[2]), F(q[3])};
  m.body_roll_rate = F(w[0]);
  m.body_pitch_rate = F(w[1]);
  m.body_yaw_rate = F(w[2]);
  m.thrust = F(s.thrust_n / max_total_thrust_n);
  return m;
}

void ApplyPositionTarget(const SetPositionTargetLocalNed& m, Setpoint* s) {
  if (m.coordinate_frame == mav::kFrameBodyNed) {
    if ((m.type_mask & kIgnoreVelocity) == 0) s->forward_speed_mps = m.vx;
    if ((m.type_mask & kIgnoreYawRate) == 0) s->yaw_rate_rad_s = -m.yaw_rate;
    return;
  }
  if ((m.type_mask & kIgnorePosition) == 0) s->p_WB = NedToWorld({m.x, m.y, m.z});
  if ((m.type_mask & kIgnoreVelocity) == 0) s->v_WB_W = NedToWorld({m.vx, m.vy, m.vz});
  if ((m.type_mask & kIgnoreYaw) == 0) s->yaw_rad = NedYawToWorld(m.yaw);
  if ((m.type_mask & kIgnoreYawRate) == 0) s->yaw_rate_rad_s = -m.yaw_rate;
}

void ApplyAttitudeTarget(const SetAttitudeTarget& m, double max_total_thrust_n, Setpoint* s) {
  if ((m.type_mask & kIgnoreAttitude) == 0) s->q_WB = NedFrdToWorldBody({m.q[0], m.q[1], m.q[2], m.q[3]});
  if ((m.type_mask & kIgnoreBodyRates) == 0) {
    s->w_WB_B = BodyFrdToFlu({m.body_roll_rate, m.body_pitch_rate, m.body_yaw_rate});
  }
  if ((m.type_mask & kIgnoreThrottle) == 0) s->thrust_n = m.thrust * max_total_thrust_n;
}

MissionItemInt MissionItemFor(const Setpoint& s, uint16_t seq, uint8_t target_system,
                              uint8_t target_component) {
  MissionItemInt m;
  m.target_system = target_system;
  m.target_component = target_component;
  m.seq = seq;
  m.frame = mav::kFrameLocalNed;
  m.command = mav::kCmdNavWaypoint;
  m.current = seq == 0 ? 1 : 0;
  m.autocontinue = 1;
  const Vec3 p = WorldToNed(s.p_WB);
  m.param1 = F(s.t_s);
  m.param2 = static_cast<float>(static_cast<int>(s.mode));
  m.param3 = F(IsAirMode(s.mode) ? s.thrust_n : s.forward_speed_mps);
  m.param4 = F(WorldYawToNed(s.yaw_rad));
  m.x = static_cast<int32_t>(std::lround(p[0] * 1e4));
  m.y = static_cast<int32_t>(std::lround(p[1] * 1e4));
  m.z = F(p[2]);
  return m;
}

Setpoint SetpointFromMissionItem(const MissionItemInt& m) {
  Setpoint s;
  s.t_s = m.param1;
  const int mode = static_cast<int>(m.param2);
  s.mode = mode >= 0 && mode <= 4 ? static_cast<SetpointMode>(mode) : SetpointMode::kWheel;
  if (IsAirMode(s.mode)) {
    s.thrust_n = m.param3;
  } else {
    s.forward_speed_mps = m.param3;
  }
  s.yaw_rad = NedYawToWorld(m.param4);
  s.p_WB = NedToWorld({m.x * 1e-4, m.y * 1e-4, m.z});
  return s;
}

bool SameMissionItem(const MissionItemInt& a, const MissionItemInt& b) {
  return a.seq == b.seq && a.frame == b.frame && a.command == b.command &&
         a.current == b.current && a.autocontinue == b.autocontinue && a.param1 == b.param1 &&
         a.param2 == b.param2 && a.param3 == b.param3 && a.param4 == b.param4 && a.x == b.x &&
         a.y == b.y && a.z == b.z && a.mission_type == b.mission_type;
}

}  // namespace capsule::firmware_bridge
