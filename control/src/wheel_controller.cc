#include "capsule/control/wheel_controller.h"

#include <algorithm>
#include <cmath>

namespace capsule::control {

double ForwardSpeedFromEncoders(const WheelMeasurement& m, double wheel_radius_m) {
  return wheel_radius_m * (0.5 * (m.servo_rate_rad_s[0] + m.servo_rate_rad_s[1]) + m.pitch_rate_rad_s);
}

double BalancePitch(const dynamics::WheelParams<double>& p, double slope_rad, double accel_mps2, double speed_mps) {
  const double g = p.gravity_mps2, r = p.wheel_radius_m, ml = p.body_mass_kg * p.body_com_distance_m;
  const double m_eff = p.total_mass_kg + 2 * p.wheel_inertia_kg_m2 / (r * r);
  const double rolling = p.rolling_resistance * p.total_mass_kg * g * std::cos(slope_rad) * std::tanh(speed_mps / 0.01);
  const double rhs = r * (m_eff * accel_mps2 + p.total_mass_kg * g * std::sin(slope_rad) + rolling);
  const double limit = 80 * M_PI / 180;
  double d = std::asin(std::clamp(rhs / (ml * g), -1.0, 1.0));
  for (int k = 0; k < 20; ++k) {
    const double f = ml * (g * std::sin(d) - std::cos(d + slope_rad) * accel_mps2) - rhs;
    const double df = ml * (g * std::cos(d) + std::sin(d + slope_rad) * accel_mps2);
    if (std::abs(df) < 1e-12) break;
    const double step = f / df;
    d = std::clamp(d - step, -limit, limit);
    if (std::abs(step) < 1e-12) break;
  }
  return d - p.body_com_angle_rad;
}

WheelController::WheelController(const WheelControllerParams& p, double dt_s)
    : terrestrial_(p.terrestrial),
      transition_(p.transition),
      gains_(DesignWheelBalanceGains(p.model, dt_s, WheelBalancePoles(p.terrestrial))),
      dt_s_(dt_s),
      wheel_radius_m_(p.wheel_radius_m),
      track_m_(p.track_m) {}

void WheelController::Reset() {
  pitch_integral_ = 0;
  velocity_integral_ = 0;
  position_integral_ = 0;
  transition_speed_ = 0;
  pitch_reference_ = 0;
  slow_speed_valid_ = false;
  lean_valid_ = false;
}

Vec2<double> WheelController::Terrestrial(double forward_speed_mps, double yaw_rate_rad_s,
                                          const WheelMeasurement& m, const WheelFeedForward& feed_forward) {
  position_integral_ = 0;  // a transition starts from wherever the wheels are
  transition_speed_ = forward_speed_mps;
  return Cascade(forward_speed_mps, yaw_rate_rad_s, m, feed_forward);
}

Vec2<double> WheelController::Cascade(double forward_speed_mps, double yaw_rate_rad_s, const WheelMeasurement& m,
                                      const WheelFeedForward& feed_forward) {
  const auto& g = terrestrial_;
  const auto& k = gains_;
  const double max_ref = g.max_pitch_ref_deg * M_PI / 180;
  const double v = ForwardSpeedFromEncoders(m, wheel_radius_m_);
  const double v_error = forward_speed_mps - v;
  velocity_integral_ += v_error * dt_s_;
  if (k.velocity_i_rad_per_m != 0) {  // anti-windup: the integral alone stays within the limit
    const double limit = max_ref / std::abs(k.velocity_i_rad_per_m);
    velocity_integral_ = std::clamp(velocity_integral_, -limit, limit);
  }
  // The speed's fast part, v - v_slow, bypasses the limit (header).
  if (!slow_speed_valid_) slow_speed_ = v;
  slow_speed_valid_ = true;
  slow_speed_ += (v - slow_speed_) * (1 - std::exp(-dt_s_ / kSlowSpeedTimeConstantS));
  const double fast_speed = std::clamp(v - slow_speed_, -kMaxFastSpeedMps, kMaxFastSpeedMps);
  // The planned lean at most kMaxLeanRateRadS (header).
  if (!lean_valid_) lean_ = feed_forward.pitch_rad;
  lean_valid_ = true;
  const double max_change = kMaxLeanRateRadS * dt_s_;
  lean_ += std::clamp(feed_forward.pitch_rad - lean_, -max_change, max_change);
  pitch_reference_ = std::clamp(lean_ + k.velocity_gain_rad_per_mps * (v_error + fast_speed) +
                                    k.velocity_i_rad_per_m * velocity_integral_,
                                -max_ref, max_ref) -
                     k.velocity_gain_rad_per_mps * fast_speed;
  const double e = m.pitch_rad - pitch_reference_;
  pitch_integral_ += e * dt_s_;
  const double base = feed_forward.wheel_speed_rad_s + k.pitch_p * e + g.pitch_i * pitch_integral_ +
                      k.pitch_d * m.pitch_rate_rad_s;
  const double steer = track_m_ / (2 * wheel_radius_m_) * yaw_rate_rad_s +
                       g.yaw_rate_gain * (yaw_rate_rad_s - m.yaw_rate_rad_s);
  return Vec2<double>(base - steer, base + steer);
}

Vec2<double> WheelController::Transition(const WheelMeasurement& m) {
  const auto& g = transition_;
  // Each rotor's angle from the vertical, alpha_i + delta: the wheel's own angle, which
  // rolling changes and leaning does not.
  const Vec2<double> x(dynamics::WrapAngle(m.servo_angle_rad[0] + m.pitch_rad),
                       dynamics::WrapAngle(m.servo_angle_rad[1] + m.pitch_rad));
  const double mean = 0.5 * (x[0] + x[1]);
  const double half_difference = 0.5 * (x[1] - x[0]);
  // Anti-windup: the integral alone asks for at most the speed limit.
  const double limit = g.position_i_1_s2 > 0 ? g.max_speed_mps / (wheel_radius_m_ * g.position_i_1_s2) : 0.0;
  position_integral_ = std::clamp(position_integral_ + mean * dt_s_, -limit, limit);
  const double target = std::clamp(-wheel_radius_m_ * (g.position_p_1_s * mean + g.position_i_1_s2 * position_integral_),
                                   -g.max_speed_mps, g.max_speed_mps);
  // Slew-limited: a step in the speed command would step the pitch reference.
  const double max_change = g.max_accel_mps2 * dt_s_;
  transition_speed_ += std::clamp(target - transition_speed_, -max_change, max_change);
  const double speed = transition_speed_;
  // (alpha_2_dot - alpha_1_dot) / 2 = d / (2 r) yaw_rate drives the difference down.
  const double yaw_rate = -2 * wheel_radius_m_ / track_m_ * g.differential_p_1_s * half_difference;
  return Cascade(speed, yaw_rate, m, {});
}

}  // namespace capsule::control
