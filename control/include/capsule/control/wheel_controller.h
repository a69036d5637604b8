// Wheel-mode controllers (paper Sec. III-B), outputs are wheel speed commands relative to
// the body (what the servos track). Sign convention (docs/dynamics.md): pitch delta > 0 leans the
// top forward, so the wheels must drive forward to catch a forward lean. The balance terms
// are the paper's with the wheel speed's sign flipped: its delta_e = K_v (v_d - v) - delta
// is -e below, and its w = K_p delta_e + ... is -w_base (flipping the pitch's sign instead
// drives the wheels away from the lean and the robot falls over). The yaw-rate term keeps
// the paper's sign: wheel 1, the left one, slows to turn left.
//
// Terrestrial state (velocity -> pitch reference -> wheel speed, plus the yaw-rate term):
//   delta_ref = clamp(lean + K_v (v_d - v_f) + K_vi int(v_d - v), +-delta_max) - K_v (v - v_f),
//   v_f = v_slow + clamp(v - v_slow, +-kMaxFastSpeedMps)
//   e         = delta - delta_ref
//   w_base    = K_p e + K_i int(e) + K_d delta_dot
//   w_1,2     = w_base -+ [ d/(2r) yaw_rate_d + K_gamma (yaw_rate_d - yaw_rate) ]
// The kinematic feed-forward d/(2r) yaw_rate_d is added to the paper's P term on the
// yaw-rate error, which alone would leave a large steady error on a circle.
// v_slow is v through a first-order low-pass (kSlowSpeedTimeConstantS); within the limit
// delta_ref is the plain lean + K_v (v_d - v) + K_vi int(v_d - v). The limit applies to the
// slow part only, because the fast part keeps the loop stable at the control rate: the servo's
// speed loop (K = 1 N m s/rad) moves the wheel against the body with a time constant of
// 2.1-3.4 ms (the lean from 0 to 50 deg), so within one 2.5 ms control period a wheel
// command turns the body's pitch rate and the encoders' speed v = r (alpha_dot +
// delta_dot) alike. Through the pitch-rate term alone (K_d) that feedback returns 1.9-2.2
// times the command, negated, at 400-500 Hz: unstable at half the control rate. Through
// the velocity term (K_p K_v r) it returns more than that with the opposite sign, so the
// two together are stable; a limit on the whole reference cuts the velocity term, and at
// the limit the wheel command alternates step by step by more than 1 rad/s (docs/physics.md,
// "The hard slope ramp"). 20 ms is about seven times the servo's mode and a quarter of the
// balance's time scale (sqrt(l_eff / g) ~ 0.09 s); at the limit the reference may pass it
// by K_v (v - v_slow), K_v a T under a steady acceleration a (1.5 deg at 0.6 m/s^2), and
// by K_v kMaxFastSpeedMps (6.3 deg) at most: off the ground a wheel spins free, and its
// encoder speed must not drive the reference without bound.
// lean is the feed-forward's planned lean (WheelFeedForward::pitch_rad) moved at most
// kMaxLeanRateRadS towards it: a step in it (where a planned acceleration starts) would
// step the pitch error, and the P term's kick of the wheels back under the body would
// need the ground to pull (docs/physics.md, "The hard slope ramp": a 21 deg step needs
// -6.3 N per wheel; moved at 1 rad/s the normal force stays above 6 N, in MuJoCo too).
//
// Transitional state (rotors brought vertical, body balanced; paper III-B: "the inner loop
// tracks the desired pitch angle of zero to maintain balance, and the outer loop tracks
// the desired wheel position"): a wheel-position loop commands the cascade above.
//   x_i   = wrap(alpha_i + delta), rotor i's angle from the vertical (the wheel's angle:
//           rolling changes it, leaning does not; zero with the body upright means the
//           encoder is at its zero, the rotor along z_B)
//   x     = (x_1 + x_2) / 2,  x_t = (x_2 - x_1) / 2
//   v_d   = clamp(-r (K_p^pos x + K_i^pos int(x)), +-v_max)     (roll to the zero),
//           slew-limited to a_max
//   yaw_rate_d = -(2 r / d) K_t x_t                               (turn the difference out)
// The paper's signal combiner w = k_delta u_delta + k_x u_x (a position PID added to the
// balance PID's wheel-speed output) is not used: with the servo's finite stiffness and
// the rolling resistance, tuned by search, it either stalls short of the zero or topples
// the body (docs/control.md, "Controllers"); feeding the position error in as the balance cascade's speed
// reference is the paper's own description of the state, and it meets the criterion.
// The integral of the pitch error carries over between the two states (bumpless).
#pragma once

#include "capsule/dynamics/math.h"
#include "capsule/control/params.h"
#include "capsule/control/wheel_balance_design.h"
#include "capsule/dynamics/wheel_model.h"

namespace capsule::control {

using dynamics::Vec2;

// What the wheel controllers measure: IMU pitch and rates, servo encoders.
struct WheelMeasurement {
  double pitch_rad = 0;
  double pitch_rate_rad_s = 0;
  double yaw_rate_rad_s = 0;
  Vec2<double> servo_angle_rad = Vec2<double>::Zero();  // alpha_i
  Vec2<double> servo_rate_rad_s = Vec2<double>::Zero(); // alpha_i_dot
};

// Forward speed on the surface from the encoders and the gyro: r (mean alpha_dot + delta_dot).
double ForwardSpeedFromEncoders(const WheelMeasurement& m, double wheel_radius_m);

// A planned motion fed forward into the terrestrial cascade (zeros: the plain cascade).
//   pitch_rad:         added to the velocity loop's pitch reference (the lean the motion needs)
//   wheel_speed_rad_s: added to the pitch loop's wheel speed command (the rolling it needs)
struct WheelFeedForward {
  double pitch_rad = 0;
  double wheel_speed_rad_s = 0;
};

// The pitch delta (rad) at which the body rides steadily (delta_ddot = delta_dot = 0)
// while the axle accelerates at accel_mps2 along slope_rad at speed_mps, from the two
// Lagrange equations of wheel_model.h with the servo torque eliminated:
//   M_b l (g sin delta' - cos(delta' + beta) a) = r (M_eff a + M g sin beta + F_rr),
//   delta' = delta + delta_0, M_eff = M + 2 I_w / r^2, F_rr = C_rr M g cos beta tanh(v / 0.01).
// Solved by Newton's method; clamped to +-80 degrees of delta' if no balance exists.
double BalancePitch(const dynamics::WheelParams<double>& p, double slope_rad, double accel_mps2, double speed_mps);

class WheelController {
 public:
  WheelController(const WheelControllerParams& params, double dt_s);

  Vec2<double> Terrestrial(double forward_speed_mps, double yaw_rate_rad_s, const WheelMeasurement& m,
                           const WheelFeedForward& feed_forward = {});
  Vec2<double> Transition(const WheelMeasurement& m);

  void Reset();
  double pitch_reference_rad() const { return pitch_reference_; }
  // The balance gains designed for the robot at construction (wheel_balance_design.h).
  const WheelBalanceGains& balance_gains() const { return gains_; }

 private:
  Vec2<double> Cascade(double forward_speed_mps, double yaw_rate_rad_s, const WheelMeasurement& m,
                       const WheelFeedForward& feed_forward);

  robot::TerrestrialControl terrestrial_;
  robot::TransitionControl transition_;
  WheelBalanceGains gains_;        // K_p, K_d, K_v, K_vi of the cascade, from the wheel model
  double dt_s_;
  double wheel_radius_m_;
  double track_m_;
  double pitch_integral_ = 0;      // shared by both states
  double velocity_integral_ = 0;
  double position_integral_ = 0;
  double transition_speed_ = 0;    // the slew-limited speed command of the transition
  double pitch_reference_ = 0;
  static constexpr double kSlowSpeedTimeConstantS = 0.02;  // v_slow's low-pass (header)
  double slow_speed_ = 0;          // v_slow
  bool slow_speed_valid_ = false;  // false until the first measurement after Reset
  static constexpr double kMaxLeanRateRadS = 1.0;
  static constexpr double kMaxFastSpeedMps = 0.05;  // the bound on v - v_slow (header)  // the feed-forward lean's rate limit (header)
  double lean_ = 0;                // the feed-forward lean, rate-limited
  bool lean_valid_ = false;        // false until the first feed-forward after Reset
};

}  // namespace capsule::control
