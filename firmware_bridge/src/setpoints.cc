#include "capsule/firmware_bridge/setpoints.h"

#include <cmath>
#include <sstream>

namespace capsule::firmware_bridge {
namespace {

constexpr double kPi = 3.14159265358979323846;

}  // namespace

SetpointSequence SequenceFrom(const formats::Trajectory& trajectory) {
  SetpointSequence seq;
  seq.rate_hz = trajectory.rate_hz;
  seq.items = trajectory.setpoints;
  for (size_t i = 0; i + 1 < seq.items.size(); ++i) {
    formats::Setpoint& s = seq.items[i];
    const formats::Setpoint& next = seq.items[i + 1];
    if (formats::IsFlight(s.mode) || formats::IsFlight(next.mode) || !(next.t_s > s.t_s)) continue;
    s.forward_accel_mps2 = (next.forward_speed_mps - s.forward_speed_mps) / (next.t_s - s.t_s);
  }
  return seq;
}

BridgeConfig::BridgeConfig() = default;

BridgeConfig BridgeConfigFrom(const robot::Robot& robot) {
  BridgeConfig c;
  static_cast<robot::Bridge&>(c) = robot.bridge;
  return c;
}

SetpointLimits LimitsFrom(const robot::Robot& robot, const BridgeConfig& config) {
  SetpointLimits l;
  l.max_thrust_n = 2 * robot.rotors.max_thrust_n;
  l.max_tilt_rad = robot.control.aerial.max_tilt_deg * kPi / 180;
  l.max_wheel_speed_mps = robot.servos.speed_limit_rad_s * robot.geometry.wheel_radius_m;
  l.max_air_speed_mps = config.max_air_speed_mps;
  l.max_setpoint_jump_m = config.max_setpoint_jump_m;
  return l;
}

std::string LimitReport::Summary() const {
  if (violations.empty()) return "all setpoints within the limits";
  std::ostringstream s;
  s << violations.size() << " setpoint(s) break the limits";
  const size_t shown = violations.size() < 5 ? violations.size() : 5;
  for (size_t i = 0; i < shown; ++i) {
    s << (i == 0 ? ": " : "; ") << "setpoint " << violations[i].index << " (t = "
      << violations[i].t_s << " s): " << violations[i].what;
  }
  if (shown < violations.size()) s << "; ...";
  return s.str();
}

namespace {

// The first field of a setpoint that is not finite as the float32 it travels in (a
// double of 1e39 is inf there); empty when all are.
std::string NonFiniteAsFloat(const formats::Setpoint& s) {
  auto bad = [](double v) { return !std::isfinite(static_cast<float>(v)); };
  const std::pair<const char*, const double*> scalars[] = {
      {"t_s", &s.t_s},           {"yaw_rad", &s.yaw_rad},
      {"yaw_rate_rad_s", &s.yaw_rate_rad_s}, {"forward_speed_mps", &s.forward_speed_mps},
      {"forward_accel_mps2", &s.forward_accel_mps2}, {"thrust_n", &s.thrust_n}};
  for (const auto& [name, value] : scalars) {
    if (bad(*value)) return name;
  }
  for (int k = 0; k < 3; ++k) {
    if (bad(s.p_WA[k])) return "position_m";
    if (bad(s.v_W[k])) return "velocity_mps";
    if (bad(s.w_WB_B[k])) return "body_rates_rad_s";
  }
  for (int k = 0; k < 4; ++k) {
    if (bad(s.q_WB[k])) return "attitude_wxyz";
  }
  return "";
}

}  // namespace

LimitReport CheckLimits(const SetpointSequence& sequence, const SetpointLimits& limits) {
  LimitReport report;
  auto add = [&](size_t i, const std::string& what) {
    report.violations.push_back({i, sequence.items[i].t_s, what});
  };
  for (size_t i = 0; i < sequence.items.size(); ++i) {
    const formats::Setpoint& s = sequence.items[i];
    std::ostringstream w;
    if (const std::string field = NonFiniteAsFloat(s); !field.empty()) {
      add(i, field + " not finite as a float32");
      continue;  // the other checks would compare NaN or inf
    }
    if (formats::IsFlight(s.mode)) {
      if (s.thrust_n < 0 || s.thrust_n > limits.max_thrust_n) {
        w << "thrust_n " << s.thrust_n << " outside [0, " << limits.max_thrust_n << "]";
        add(i, w.str());
        w.str("");
      }
      const double tilt = TiltAngle(s.q_WB);
      if (tilt > limits.max_tilt_rad) {
        w << "tilt " << tilt * 180 / kPi << " deg above " << limits.max_tilt_rad * 180 / kPi << " deg";
        add(i, w.str());
        w.str("");
      }
      if (s.v_W.norm() > limits.max_air_speed_mps) {
        w << "speed " << s.v_W.norm() << " m/s above " << limits.max_air_speed_mps << " m/s";
        add(i, w.str());
        w.str("");
      }
    } else if (std::abs(s.forward_speed_mps) > limits.max_wheel_speed_mps) {
      w << "forward_speed_mps " << s.forward_speed_mps << " beyond +-" << limits.max_wheel_speed_mps;
      add(i, w.str());
      w.str("");
    }
    if (i > 0) {
      const formats::Setpoint& p = sequence.items[i - 1];
      if (!(s.t_s > p.t_s)) {
        w << "t_s " << s.t_s << " not after the previous " << p.t_s;
        add(i, w.str());
        w.str("");
      }
      const double jump = Distance(s.p_WA, p.p_WA);
      if (jump > limits.max_setpoint_jump_m) {
        w << "jump of " << jump << " m from the previous setpoint above " << limits.max_setpoint_jump_m << " m";
        add(i, w.str());
      }
    }
  }
  report.status = report.violations.empty() ? LimitStatus::kWithinLimits : LimitStatus::kViolated;
  return report;
}

}  // namespace capsule::firmware_bridge
