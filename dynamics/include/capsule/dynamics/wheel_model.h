// Wheel mode: a wheeled inverted pendulum on a sloped surface (derived here by Lagrange;
// the paper cites balance-bot models without writing them, NOTES.md).
//
// Coordinates: s, distance rolled along the heading on the surface; delta, body pitch
// from the world vertical (positive: top forward, a rotation about +y_B); psi, heading;
// the two servo angles alpha_i (shaft relative to body). Surface slope beta along the
// heading (positive uphill); its cross-slope is taken as carried by the wheels (no roll
// motion). Rolling without slip: wheel i turns at phi_i_dot = (s_dot -+ d/2 psi_dot) / r
// (absolute), so alpha_i_dot = phi_i_dot - delta_dot (- for wheel 1, the left one).
//
// Body (all but the two wheel assemblies): mass M_b, pitch inertia I_b about its own COM,
// its COM at distance l from the axle, at angle delta_0 ahead of the body's z axis.
// Wheels: mass m_w, axial inertia I_w each; total mass M = M_b + 2 m_w; d track, r radius.
// With delta' = delta + delta_0:
//   T = 1/2 (M + 2 I_w / r^2) s_dot^2 + M_b l cos(delta' + beta) s_dot delta_dot
//       + 1/2 (I_b + M_b l^2) delta_dot^2 + 1/2 I_psi psi_dot^2
//   V = M g s sin(beta) + M_b g l cos(delta')
// Servo torques tau_i act on wheel i (+) and the body (-): Q_s = (tau_1 + tau_2)/r,
// Q_delta = -(tau_1 + tau_2), Q_psi = d/(2r) (tau_2 - tau_1). Lagrange's equations:
//   (M + 2 I_w/r^2) s_ddot + M_b l cos(delta'+beta) delta_ddot
//       = (tau_1+tau_2)/r + M_b l sin(delta'+beta) delta_dot^2 - M g sin(beta) - F_rr + F_T,s
//   M_b l cos(delta'+beta) s_ddot + (I_b + M_b l^2) delta_ddot = -(tau_1+tau_2) + M_b g l sin(delta')
//   I_psi psi_ddot = d/(2r) (tau_2 - tau_1) - c_psi psi_dot
// I_psi = J_zz + 2 I_w (d/2r)^2 (J_zz the whole robot's yaw inertia). Rolling resistance
// F_rr = C_rr N tanh(s_dot / 0.01 m/s), N = M g cos(beta) - F_T,n (quasi-static normal
// force). Rotor thrusts act at the axle (the rotor hubs sit on it): they push along the
// surface (F_T,s) and unload the wheels (F_T,n) but exert no pitch torque about the axle.
// Servo (speed mode on the ground): its speed loop within the torque-speed curve of its
// DC motor at the supply voltage (stall torque tau_s, no-load speed w_0), limited to the
// stall torque (the current limit):
//   tau_i = clamp(K (omega_cmd_i - w_i), tau_min(w_i), tau_max(w_i)),  w_i = alpha_i_dot,
//   tau_max(w) = tau_s min(1, 1 - w / w_0),  tau_min(w) = -tau_s min(1, 1 + w / w_0),
// omega_cmd_i clamped to +-w_0.
// Neglected: yaw-pitch coupling terms of order M_b l^2 psi_dot^2 (l is a few cm), tyre
// slip, the body's roll, the change of slope under the wheels within one step.
#pragma once

#include "capsule/dynamics/math.h"
#include "capsule/robot/robot.h"

namespace capsule::dynamics {

struct WheelIndex {
  static constexpr int kX = 0;          // axle midpoint x_W, m
  static constexpr int kY = 1;          // axle midpoint y_W, m
  static constexpr int kYaw = 2;        // psi, rad
  static constexpr int kPitch = 3;      // delta, rad
  static constexpr int kServo = 4;      // alpha_1, alpha_2, rad (2)
  static constexpr int kSpeed = 6;      // s_dot, m/s along the surface
  static constexpr int kYawRate = 7;    // psi_dot, rad/s
  static constexpr int kPitchRate = 8;  // delta_dot, rad/s
  static constexpr int kStateSize = 9;
  static constexpr int kWheelCommand = 0;  // omega_cmd_1, omega_cmd_2, rad/s relative (2)
  static constexpr int kInputSize = 2;
};

template <class T> using WheelState = Eigen::Matrix<T, WheelIndex::kStateSize, 1>;
template <class T> using WheelInput = Eigen::Matrix<T, WheelIndex::kInputSize, 1>;

template <class T>
struct WheelParams {
  T total_mass_kg;        // M
  T body_mass_kg;         // M_b
  T body_com_distance_m;  // l
  T body_com_angle_rad;   // delta_0
  T body_pitch_inertia_kg_m2;  // I_b
  T yaw_inertia_kg_m2;    // I_psi
  T wheel_inertia_kg_m2;  // I_w
  T wheel_radius_m;       // r
  T track_m;              // d
  T rolling_resistance;   // C_rr
  T yaw_damping_n_m_s;    // c_psi
  T servo_gain_n_m_s;     // K
  T servo_torque_limit_n_m;   // tau_s, the stall torque
  T servo_speed_limit_rad_s;  // w_0, the no-load speed
  T gravity_mps2;

  template <class U>
  WheelParams<U> Cast() const {
    return {U(total_mass_kg), U(body_mass_kg), U(body_com_distance_m), U(body_com_angle_rad),
            U(body_pitch_inertia_kg_m2), U(yaw_inertia_kg_m2), U(wheel_inertia_kg_m2),
            U(wheel_radius_m), U(track_m), U(rolling_resistance), U(yaw_damping_n_m_s),
            U(servo_gain_n_m_s), U(servo_torque_limit_n_m), U(servo_speed_limit_rad_s),
            U(gravity_mps2)};
  }
};

// Splits the robot file's whole-robot values (mass, J, COM height -H above the axle)
// into body and wheels as the model needs them.
WheelParams<double> WheelParamsFromRobot(const robot::Robot& robot);

// External inputs besides the servo commands: slope under the robot and rotor thrusts.
template <class T>
struct WheelEnvironment {
  T slope_rad = T(0);                      // beta, along the heading, uphill positive
  Vec2<T> thrust_n = Vec2<T>::Zero();      // rotor thrusts F_1, F_2 (0 with rotors off)
};

template <class T>
Vec2<T> ServoRelativeSpeed(const WheelParams<T>& p, const WheelState<T>& x) {
  using I = WheelIndex;
  const T half = p.track_m / T(2);
  return Vec2<T>((x[I::kSpeed] - half * x[I::kYawRate]) / p.wheel_radius_m - x[I::kPitchRate],
                 (x[I::kSpeed] + half * x[I::kYawRate]) / p.wheel_radius_m - x[I::kPitchRate]);
}

// The servo's torque range (tau_min, tau_max) at relative speed w, N m (header).
template <class T>
Vec2<T> ServoTorqueRange(const WheelParams<T>& p, const T& speed_rad_s) {
  const T stall = p.servo_torque_limit_n_m;
  const T slope = stall / p.servo_speed_limit_rad_s;
  T hi = stall - slope * speed_rad_s, lo = -stall - slope * speed_rad_s;
  if (hi > stall) hi = stall;
  if (lo < -stall) lo = -stall;
  return Vec2<T>(lo, hi);
}

template <class T>
Vec2<T> ServoTorque(const WheelParams<T>& p, const WheelState<T>& x, const WheelInput<T>& u) {
  const Vec2<T> rel = ServoRelativeSpeed(p, x);
  Vec2<T> tau;
  for (int i = 0; i < 2; ++i) {
    T cmd = u[i];
    if (cmd > p.servo_speed_limit_rad_s) cmd = p.servo_speed_limit_rad_s;
    if (cmd < -p.servo_speed_limit_rad_s) cmd = -p.servo_speed_limit_rad_s;
    T t = p.servo_gain_n_m_s * (cmd - rel[i]);
    const Vec2<T> range = ServoTorqueRange(p, rel[i]);
    if (t < range[0]) t = range[0];
    if (t > range[1]) t = range[1];
    tau[i] = t;
  }
  return tau;
}

// Rotor thrust components along the surface (x) and along its normal (y), N.
template <class T>
Vec2<T> ThrustOnSurface(const WheelState<T>& x, const WheelEnvironment<T>& env) {
  using I = WheelIndex;
  using std::cos;
  using std::sin;
  T along = T(0), normal = T(0);
  for (int i = 0; i < 2; ++i) {
    if (env.thrust_n[i] == T(0)) continue;  // rotors off: skip the trig of a wound-up wheel angle
    const T tilt_from_vertical = x[I::kPitch] + x[I::kServo + i];
    along += env.thrust_n[i] * sin(tilt_from_vertical + env.slope_rad);
    normal += env.thrust_n[i] * cos(tilt_from_vertical + env.slope_rad);
  }
  return Vec2<T>(along, normal);
}

// Normal force of the ground on both wheels (N), quasi-static; <= 0 means lift-off.
template <class T>
T WheelNormalForce(const WheelParams<T>& p, const WheelState<T>& x, const WheelEnvironment<T>& env) {
  using std::cos;
  return p.total_mass_kg * p.gravity_mps2 * cos(env.slope_rad) - ThrustOnSurface(x, env)[1];
}

// The two Lagrange equations solved for the accelerations: (axle acceleration along
// the surface s_ddot, body pitch acceleration delta_ddot), m/s^2 and rad/s^2, from the
// pitch delta, speed s_dot, pitch rate delta_dot, the sum of both servo torques and the
// rotors' force (along, normal) to the surface, N (zero with the rotors off):
//   [m11 m12; m12 m22] [s_ddot; delta_ddot] = [b1; b2]  (the header's equations).
template <class T>
Vec2<T> WheelAccelerations(const WheelParams<T>& p, const T& beta, const T& delta, const T& speed,
                           const T& pitch_rate, const T& tau_sum, const Vec2<T>& thrust_on_surface) {
  using std::cos;
  using std::sin;
  using std::tanh;
  const T pitch = delta + p.body_com_angle_rad;  // delta'
  T normal = p.total_mass_kg * p.gravity_mps2 * cos(beta) - thrust_on_surface[1];
  if (normal < T(0)) normal = T(0);
  const T rolling = p.rolling_resistance * normal * tanh(speed / T(0.01));
  const T ml = p.body_mass_kg * p.body_com_distance_m;
  const T r = p.wheel_radius_m;

  const T m11 = p.total_mass_kg + T(2) * p.wheel_inertia_kg_m2 / (r * r);
  const T m12 = ml * cos(pitch + beta);
  const T m22 = p.body_pitch_inertia_kg_m2 + ml * p.body_com_distance_m;
  const T b1 = tau_sum / r + ml * sin(pitch + beta) * pitch_rate * pitch_rate -
               p.total_mass_kg * p.gravity_mps2 * sin(beta) - rolling + thrust_on_surface[0];
  const T b2 = -tau_sum + ml * p.gravity_mps2 * sin(pitch);
  const T det = m11 * m22 - m12 * m12;
  return Vec2<T>((m22 * b1 - m12 * b2) / det, (m11 * b2 - m12 * b1) / det);
}

// x_dot = f(x, u; environment).
template <class T>
WheelState<T> WheelDerivative(const WheelParams<T>& p, const WheelState<T>& x, const WheelInput<T>& u,
                              const WheelEnvironment<T>& env) {
  using I = WheelIndex;
  using std::cos;
  using std::sin;
  const T beta = env.slope_rad;
  const Vec2<T> tau = ServoTorque(p, x, u);
  const Vec2<T> acc = WheelAccelerations(p, beta, x[I::kPitch], x[I::kSpeed], x[I::kPitchRate], T(tau[0] + tau[1]),
                                         ThrustOnSurface(x, env));
  const T r = p.wheel_radius_m;

  WheelState<T> dx;
  dx[I::kX] = x[I::kSpeed] * cos(beta) * cos(x[I::kYaw]);
  dx[I::kY] = x[I::kSpeed] * cos(beta) * sin(x[I::kYaw]);
  dx[I::kYaw] = x[I::kYawRate];
  dx[I::kPitch] = x[I::kPitchRate];
  dx.template segment<2>(I::kServo) = ServoRelativeSpeed(p, x);
  dx[I::kSpeed] = acc[0];
  dx[I::kYawRate] = (p.track_m / (T(2) * r) * (tau[1] - tau[0]) - p.yaw_damping_n_m_s * x[I::kYawRate]) /
                    p.yaw_inertia_kg_m2;
  dx[I::kPitchRate] = acc[1];
  return dx;
}

// Mechanical energy (J) given the axle's height z_axle_m (the caller knows the terrain).
template <class T>
T WheelMechanicalEnergy(const WheelParams<T>& p, const WheelState<T>& x, const T& slope_rad,
                        const T& z_axle_m) {
  using I = WheelIndex;
  using std::cos;
  const T pitch = x[I::kPitch] + p.body_com_angle_rad;
  const T ml = p.body_mass_kg * p.body_com_distance_m;
  const T r = p.wheel_radius_m;
  const T v = x[I::kSpeed], w = x[I::kPitchRate], yr = x[I::kYawRate];
  const T kinetic = T(0.5) * (p.total_mass_kg + T(2) * p.wheel_inertia_kg_m2 / (r * r)) * v * v +
                    ml * cos(pitch + slope_rad) * v * w +
                    T(0.5) * (p.body_pitch_inertia_kg_m2 + ml * p.body_com_distance_m) * w * w +
                    T(0.5) * p.yaw_inertia_kg_m2 * yr * yr;
  return kinetic + p.total_mass_kg * p.gravity_mps2 * z_axle_m + ml * p.gravity_mps2 * cos(pitch);
}

// Pitch at which the body balances at rest on slope 0 with no torque, rad.
inline double WheelBalancePitch(const WheelParams<double>& p) { return -p.body_com_angle_rad; }

}  // namespace capsule::dynamics
