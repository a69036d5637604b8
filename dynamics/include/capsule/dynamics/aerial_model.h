// Aerial mode: the body and its two wheel-rotor assemblies (paper Sec. III-A, re-derived
// as three bodies).
//
// Frames: W world, z up, gravity -g z_W; B at the whole robot's COM, FLU (docs/dynamics.md,
// "Frames and conventions"). Units: SI (m, s, kg, N, rad).
// Bodies: the body, and wheel-rotor assembly i (wheel, motor, propeller; i = 1 the left
// one) on a shaft along y_B through the rotor hub r_i = (-c_x, +-D/2, H); its servo turns
// it to the tilt theta_i and acts between body and assembly. The assembly's COM is on the
// shaft and its inertia is taken axisymmetric about it (I_a about y_B; the wheel's disc
// dominates), so the whole robot's COM and inertia J (the robot file's, diagonal) do not
// change with the tilts. Rotor i's thrust F_i acts at the hub along
// t_i = (sin theta_i, 0, cos theta_i)_B; its propeller turns at Omega_i = sqrt(F_i / k_F)
// about sigma_i t_i, sigma_1 = +1 (rotor 1 counter-clockwise seen from above its disc),
// sigma_2 = -1, with spin inertia I_p.
//
// Angular momentum about the COM, in B:
//   h_B = J w + I_a (theta_1_dot + theta_2_dot) y_B + sum_i sigma_i I_p Omega_i t_i
// Euler's law for the three bodies together (the servo torques are internal),
// h_B_dot + w x h_B = tau_B:
//   J w_dot  = tau_B - w x h_B - I_a (theta_1_ddot + theta_2_ddot) y_B
//              - sum_i sigma_i I_p (Omega_i_dot t_i + Omega_i theta_i_dot t_i'),   t_i' = dt_i/dtheta_i
//   tau_B    = sum_i r_i x F_i t_i - sum_i sigma_i c_q F_i t_i + tau_rd  (the drag torque opposes
//              the spin; tau_rd the rotor drag's, below)
// and the rest as one rigid body (every COM is fixed in B):
//   p_WB_dot = v_WB_W
//   m v_dot  = R_WB (F_B + F_rd) - m g z_W - c_d v_WB_W,  F_B = sum_i F_i t_i  (the body-x force kept, NOTES 4)
//   q_WB_dot = 1/2 q_WB * (0, w_WB_B)
//   F_i_dot  = (F_ss(u_i, V) - F_i) / tau_m                              (rotor.h)
//   theta_i_dot  = clamp((theta_cmd_i - theta_i) / tau_s, +-rate_max)    (the servo's position loop)
//   theta_i_ddot = -theta_i_dot / tau_s inside the clamp, 0 on it (theta_cmd held over a step)
//   Omega_i_dot  = F_i_dot / (2 k_F Omega_i)
// A step of theta_cmd steps theta_i_dot: the servo's impulse on the body keeps h_B,
//   w_y+ = w_y- - I_a sum_i (theta_i_dot+ - theta_i_dot-) / J_yy     (TiltRateImpulse).
// The servo's torque on assembly i, from the assembly's own Euler equation about the shaft:
//   tau_servo_i = I_a (w_y_dot + theta_i_ddot) + sigma_i I_p Omega_i (w_z sin theta_i - w_x cos theta_i).
// Rotor drag (blade flapping and the induced drag of a disc moving edgewise; the same
// equations as sysid/multirotor.h's RotorDragWrench_B, which the fit estimates): rotor i
// turns at the fraction n_i = sqrt(F_i / F_max) of its full-command speed, the body moves
// with v_B = R_WB^T v_WB_W (no wind; the rotation's share w x r_i is left out), its disc
// feels the in-plane part v_i = v_B - t_i (t_i . v_B), and
//   F_rd = sum_i -c_rd n_i v_i                              (added to F_B, at the hubs)
//   tau_rd = sum_i (r_i x (-c_rd n_i v_i) - c_rm n_i t_i x v_B)  (added to tau_B: the lever
//            arm, and the flapping moment that turns the nose up away from v)
// with c_rd (N s/m) and c_rm (N m s/m) one rotor's at full speed (rotors.rotor_drag_n_s_m,
// rotors.rotor_drag_moment_n_s; both 0 in the robot files: not modelled, and skipped).
// Written out (c_x = 0, c_q = 0, I_a = I_p = 0) the torques are the paper's Eq. 1 in FLU:
//   tau_x = D/2 (F1 cos th1 - F2 cos th2), tau_y = H (F1 sin th1 + F2 sin th2),
//   tau_z = D/2 (F2 sin th2 - F1 sin th1).
// Not modelled: ground effect, blade flapping, aerodynamic torque on the tilting
// assemblies, and the change with the tilt of the propeller's and motor's inertia about
// axes across the shaft (I_p / 2, about 1e-5 kg m^2 a rotor, 0.1 % of J).
#pragma once

#include "capsule/dynamics/math.h"
#include "capsule/dynamics/rotor.h"
#include "capsule/robot/robot.h"

namespace capsule::dynamics {

// Layout of the aerial state vector x (17) and input vector u (4).
struct AerialIndex {
  static constexpr int kPosition = 0;   // p_WB, m (3)
  static constexpr int kVelocity = 3;   // v_WB_W, m/s (3)
  static constexpr int kQuaternion = 6; // q_WB (w, x, y, z) (4)
  static constexpr int kRate = 10;      // w_WB_B, rad/s (3)
  static constexpr int kThrust = 13;    // F_1, F_2, N (2)
  static constexpr int kTilt = 15;      // theta_1, theta_2, rad (2)
  static constexpr int kStateSize = 17;
  static constexpr int kMotorCommand = 0;  // u_1, u_2 in [0, 1] (2)
  static constexpr int kTiltCommand = 2;   // theta_cmd_1, theta_cmd_2, rad (2)
  static constexpr int kInputSize = 4;
};

template <class T> using AerialState = Eigen::Matrix<T, AerialIndex::kStateSize, 1>;
template <class T> using AerialInput = Eigen::Matrix<T, AerialIndex::kInputSize, 1>;

template <class T>
struct AerialParams {
  T mass_kg;
  Vec3<T> inertia_kg_m2;   // diagonal of J_B, the whole robot (assemblies included) about its COM
  T assembly_inertia_kg_m2;  // I_a: one wheel-rotor assembly about its shaft
  T rotor_spacing_m;       // D
  T rotor_height_m;        // H
  T com_offset_x_m;        // c_x
  T linear_drag_n_s_m;     // c_d
  T servo_time_constant_s;
  T servo_rate_limit_rad_s;
  T gravity_mps2;
  RotorParams<T> rotor;
  T rotor_drag_n_s_m;       // c_rd, one rotor at full speed
  T rotor_drag_moment_n_s;  // c_rm (N m per m/s), one rotor at full speed

  template <class U>
  AerialParams<U> Cast() const {
    return {U(mass_kg), inertia_kg_m2.template cast<U>(), U(assembly_inertia_kg_m2), U(rotor_spacing_m), U(rotor_height_m),
            U(com_offset_x_m), U(linear_drag_n_s_m), U(servo_time_constant_s),
            U(servo_rate_limit_rad_s), U(gravity_mps2), rotor.template Cast<U>(), U(rotor_drag_n_s_m),
            U(rotor_drag_moment_n_s)};
  }
};

AerialParams<double> AerialParamsFromRobot(const robot::Robot& robot);

// Position of rotor i's hub in B (i = 0 for rotor 1, 1 for rotor 2).
template <class T>
Vec3<T> RotorPosition_B(const AerialParams<T>& p, int i) {
  const T half = p.rotor_spacing_m / T(2);
  return Vec3<T>(-p.com_offset_x_m, i == 0 ? half : -half, p.rotor_height_m);
}

// Force F_B (N) and torque tau_B (N m) of the two rotors at thrusts F and tilts theta.
template <class T>
void RotorWrench_B(const AerialParams<T>& p, const Vec2<T>& thrust_n, const Vec2<T>& tilt_rad,
                   Vec3<T>* force_B, Vec3<T>* torque_B) {
  using std::cos;
  using std::sin;
  force_B->setZero();
  torque_B->setZero();
  for (int i = 0; i < 2; ++i) {
    const Vec3<T> t_B(sin(tilt_rad[i]), T(0), cos(tilt_rad[i]));
    const Vec3<T> f_B = thrust_n[i] * t_B;
    const T spin_reaction = i == 0 ? T(-1) : T(1);  // -sigma_i
    *force_B += f_B;
    *torque_B += RotorPosition_B(p, i).cross(f_B) + spin_reaction * p.rotor.drag_torque_coeff_m * f_B;
  }
}

// Whether the rotor drag is modelled (either coefficient non-zero).
template <class T>
bool HasRotorDrag(const AerialParams<T>& p) {
  return p.rotor_drag_n_s_m != T(0) || p.rotor_drag_moment_n_s != T(0);
}

// The rotor drag's force F_rd and torque tau_rd in B (header) at thrusts F, tilts theta and
// body velocity v_B (m/s, in B). A rotor without thrust (F_i <= 0) makes none.
template <class T>
void RotorDragWrench_B(const AerialParams<T>& p, const Vec2<T>& thrust_n, const Vec2<T>& tilt_rad, const Vec3<T>& v_B,
                       Vec3<T>* force_B, Vec3<T>* torque_B) {
  using std::cos;
  using std::sin;
  using std::sqrt;
  force_B->setZero();
  torque_B->setZero();
  for (int i = 0; i < 2; ++i) {
    if (!(thrust_n[i] > T(0))) continue;
    const T n = sqrt(thrust_n[i] / p.rotor.max_thrust_n);
    const Vec3<T> t_B(sin(tilt_rad[i]), T(0), cos(tilt_rad[i]));
    const Vec3<T> f = -p.rotor_drag_n_s_m * n * (v_B - t_B * t_B.dot(v_B));
    *force_B += f;
    *torque_B += RotorPosition_B(p, i).cross(f) - p.rotor_drag_moment_n_s * n * t_B.cross(v_B);
  }
}

// The rotor drag at state x: v_B from its attitude and velocity.
template <class T>
void StateRotorDragWrench_B(const AerialParams<T>& p, const AerialState<T>& x, Vec3<T>* force_B, Vec3<T>* torque_B) {
  using I = AerialIndex;
  const Mat3<T> R_WB = RotationFromQuaternion(Vec4<T>(x.template segment<4>(I::kQuaternion)));
  const Vec3<T> v_B = R_WB.transpose() * Vec3<T>(x.template segment<3>(I::kVelocity));
  RotorDragWrench_B(p, Vec2<T>(x.template segment<2>(I::kThrust)), Vec2<T>(x.template segment<2>(I::kTilt)), v_B,
                    force_B, torque_B);
}

// sigma_i: +1 for rotor 1 (counter-clockwise seen from above its disc), -1 for rotor 2.
inline double SpinDirection(int i) { return i == 0 ? 1.0 : -1.0; }

// The servo's tilt rate theta_i_dot (rad/s) for command theta_cmd_i held: its position
// loop, clamped to the rate limit.
template <class T>
T ServoTiltRate(const AerialParams<T>& p, const T& tilt_rad, const T& tilt_cmd_rad) {
  T rate = (tilt_cmd_rad - tilt_rad) / p.servo_time_constant_s;
  if (rate > p.servo_rate_limit_rad_s) rate = p.servo_rate_limit_rad_s;
  if (rate < -p.servo_rate_limit_rad_s) rate = -p.servo_rate_limit_rad_s;
  return rate;
}

// The tilt rates and accelerations of the servo law with the commands held (header).
template <class T>
void ServoTiltMotion(const AerialParams<T>& p, const Vec2<T>& tilt_rad, const Vec2<T>& tilt_cmd_rad,
                     Vec2<T>* rate_rad_s, Vec2<T>* accel_rad_s2) {
  for (int i = 0; i < 2; ++i) {
    (*rate_rad_s)[i] = ServoTiltRate(p, tilt_rad[i], tilt_cmd_rad[i]);
    const bool clamped = (*rate_rad_s)[i] >= p.servo_rate_limit_rad_s || (*rate_rad_s)[i] <= -p.servo_rate_limit_rad_s;
    (*accel_rad_s2)[i] = clamped ? T(0) : -(*rate_rad_s)[i] / p.servo_time_constant_s;
  }
}

// Angular momentum h_B about the COM (N m s) with tilt rates theta_dot.
template <class T>
Vec3<T> AngularMomentum_B(const AerialParams<T>& p, const AerialState<T>& x, const Vec2<T>& tilt_rate_rad_s) {
  using I = AerialIndex;
  using std::cos;
  using std::sin;
  const Vec3<T> w_B = x.template segment<3>(I::kRate);
  Vec3<T> h = p.inertia_kg_m2.cwiseProduct(w_B);
  h[1] += p.assembly_inertia_kg_m2 * (tilt_rate_rad_s[0] + tilt_rate_rad_s[1]);
  for (int i = 0; i < 2; ++i) {
    const T th = x[I::kTilt + i];
    const T spin = T(SpinDirection(i)) * p.rotor.spin_inertia_kg_m2 * RotorSpeed(p.rotor, T(x[I::kThrust + i]));
    h += spin * Vec3<T>(sin(th), T(0), cos(th));
  }
  return h;
}

// The rotors' wrench at state x (its thrusts and tilts), the rotor drag included: F_B (N)
// and tau_B (N m).
template <class T>
void StateRotorWrench_B(const AerialParams<T>& p, const AerialState<T>& x, Vec3<T>* force_B, Vec3<T>* torque_B) {
  using I = AerialIndex;
  RotorWrench_B(p, Vec2<T>(x.template segment<2>(I::kThrust)), Vec2<T>(x.template segment<2>(I::kTilt)), force_B,
                torque_B);
  if (HasRotorDrag(p)) {
    Vec3<T> drag_force_B, drag_torque_B;
    StateRotorDragWrench_B(p, x, &drag_force_B, &drag_torque_B);
    *force_B += drag_force_B;
    *torque_B += drag_torque_B;
  }
}

// The body's angular acceleration w_dot (rad/s^2) from Euler's law of the header, given
// the tilt rates and accelerations and the thrust rates F_dot (N/s).
template <class T>
Vec3<T> BodyAngularAcceleration_B(const AerialParams<T>& p, const AerialState<T>& x, const Vec2<T>& tilt_rate,
                                  const Vec2<T>& tilt_accel, const Vec2<T>& thrust_rate) {
  using I = AerialIndex;
  using std::cos;
  using std::sin;
  const Vec3<T> w_B = x.template segment<3>(I::kRate);
  const Vec2<T> thrust = x.template segment<2>(I::kThrust);
  const Vec2<T> tilt = x.template segment<2>(I::kTilt);
  Vec3<T> force_B, torque_B;
  StateRotorWrench_B(p, x, &force_B, &torque_B);
  Vec3<T> rhs = torque_B - w_B.cross(AngularMomentum_B(p, x, tilt_rate));
  rhs[1] -= p.assembly_inertia_kg_m2 * (tilt_accel[0] + tilt_accel[1]);
  for (int i = 0; i < 2; ++i) {
    const T omega = RotorSpeed(p.rotor, thrust[i]);
    if (!(omega > T(0))) continue;
    const Vec3<T> t(sin(tilt[i]), T(0), cos(tilt[i])), t_prime(cos(tilt[i]), T(0), -sin(tilt[i]));
    const T omega_dot = thrust_rate[i] / (T(2) * p.rotor.thrust_per_speed2_n_s2 * omega);
    rhs -= T(SpinDirection(i)) * p.rotor.spin_inertia_kg_m2 * (omega_dot * t + omega * tilt_rate[i] * t_prime);
  }
  return rhs.cwiseQuotient(p.inertia_kg_m2);
}

// x_dot = f(x, u; V) with the tilt motion given (rates and accelerations of the tilts):
// the model of the header for any servo law (the optimizer's is smooth).
template <class T>
AerialState<T> AerialDerivativeWithTiltMotion(const AerialParams<T>& p, const AerialState<T>& x,
                                              const AerialInput<T>& u, const T& voltage_v, const Vec2<T>& tilt_rate,
                                              const Vec2<T>& tilt_accel) {
  using I = AerialIndex;
  const Vec3<T> v_W = x.template segment<3>(I::kVelocity);
  const Vec4<T> q = x.template segment<4>(I::kQuaternion);
  const Vec3<T> w_B = x.template segment<3>(I::kRate);
  const Vec2<T> thrust = x.template segment<2>(I::kThrust);

  Vec3<T> force_B, torque_B;
  StateRotorWrench_B(p, x, &force_B, &torque_B);
  const Mat3<T> R_WB = RotationFromQuaternion(q);
  Vec2<T> thrust_rate;
  for (int i = 0; i < 2; ++i) {
    const T target = SteadyThrust(p.rotor, u[I::kMotorCommand + i], voltage_v);
    thrust_rate[i] = (target - thrust[i]) / p.rotor.time_constant_s;
  }

  AerialState<T> dx;
  dx.template segment<3>(I::kPosition) = v_W;
  dx.template segment<3>(I::kVelocity) =
      (R_WB * force_B - p.linear_drag_n_s_m * v_W) / p.mass_kg - Vec3<T>(T(0), T(0), p.gravity_mps2);
  dx.template segment<4>(I::kQuaternion) = QuaternionDerivative(q, w_B);
  dx.template segment<3>(I::kRate) = BodyAngularAcceleration_B(p, x, tilt_rate, tilt_accel, thrust_rate);
  dx.template segment<2>(I::kThrust) = thrust_rate;
  dx.template segment<2>(I::kTilt) = tilt_rate;
  return dx;
}

// x_dot = f(x, u; V), the tilt commands held. `voltage_v` is the battery voltage feeding
// the thrust curve.
template <class T>
AerialState<T> AerialDerivative(const AerialParams<T>& p, const AerialState<T>& x,
                                const AerialInput<T>& u, const T& voltage_v) {
  using I = AerialIndex;
  Vec2<T> rate, accel;
  ServoTiltMotion(p, Vec2<T>(x.template segment<2>(I::kTilt)), Vec2<T>(u.template segment<2>(I::kTiltCommand)),
                  &rate, &accel);
  return AerialDerivativeWithTiltMotion(p, x, u, voltage_v, rate, accel);
}

// The state after the tilt rates step from `rate_before` to the servo law's rates for
// `tilt_cmd_rad` (a new command, or the hand-over from the wheel model's servo speeds):
// the servo's impulse turns the body back so that h_B is kept (header).
AerialState<double> TiltRateImpulse(const AerialParams<double>& p, const AerialState<double>& x,
                                    const Vec2<double>& rate_before, const Vec2<double>& tilt_cmd_rad);

// One RK4 step of dt (s) with u held: the servo's impulse for the change from
// `tilt_rate_rad_s` (the servos' rates before; updated to theirs at the step's end), then
// the flow. The quaternion is normalised after the step.
AerialState<double> AerialStep(const AerialParams<double>& p, const AerialState<double>& x,
                               const AerialInput<double>& u, double voltage_v, double dt_s,
                               Vec2<double>* tilt_rate_rad_s);

// The torque (N m) each servo applies to its assembly about the shaft, with the tilt
// commands held (header), e.g. to compare with the servo's torque-speed curve.
Vec2<double> AerialServoTorque(const AerialParams<double>& p, const AerialState<double>& x,
                               const AerialInput<double>& u, double voltage_v);

// Specific force in B (what an accelerometer at the COM reads), m/s^2.
template <class T>
Vec3<T> AerialSpecificForce_B(const AerialParams<T>& p, const AerialState<T>& x) {
  using I = AerialIndex;
  Vec3<T> force_B, torque_B;
  RotorWrench_B(p, Vec2<T>(x.template segment<2>(I::kThrust)), Vec2<T>(x.template segment<2>(I::kTilt)),
                &force_B, &torque_B);
  const Mat3<T> R_WB = RotationFromQuaternion(Vec4<T>(x.template segment<4>(I::kQuaternion)));
  Vec3<T> drag_B = -p.linear_drag_n_s_m * (R_WB.transpose() * Vec3<T>(x.template segment<3>(I::kVelocity)));
  if (HasRotorDrag(p)) {
    Vec3<T> rotor_drag_B, rotor_drag_torque_B;
    StateRotorDragWrench_B(p, x, &rotor_drag_B, &rotor_drag_torque_B);
    drag_B += rotor_drag_B;
  }
  return (force_B + drag_B) / p.mass_kg;
}

// Mechanical energy (J) with the tilts at rest relative to the body, the propellers'
// spin left out: kinetic + rotational + potential (z_W up).
template <class T>
T AerialMechanicalEnergy(const AerialParams<T>& p, const AerialState<T>& x) {
  using I = AerialIndex;
  const Vec3<T> v = x.template segment<3>(I::kVelocity);
  const Vec3<T> w = x.template segment<3>(I::kRate);
  return T(0.5) * p.mass_kg * v.squaredNorm() + T(0.5) * w.dot(p.inertia_kg_m2.cwiseProduct(w)) +
         p.mass_kg * p.gravity_mps2 * x[I::kPosition + 2];
}

// Electrical power of both rotors (W), momentum theory with each rotor's axial inflow.
template <class T>
T AerialRotorPower(const AerialParams<T>& p, const AerialState<T>& x) {
  using I = AerialIndex;
  using std::cos;
  using std::sin;
  const Mat3<T> R_WB = RotationFromQuaternion(Vec4<T>(x.template segment<4>(I::kQuaternion)));
  const Vec3<T> v_B = R_WB.transpose() * Vec3<T>(x.template segment<3>(I::kVelocity));
  T power = T(0);
  for (int i = 0; i < 2; ++i) {
    const T th = x[I::kTilt + i];
    const Vec3<T> t_B(sin(th), T(0), cos(th));
    power += RotorElectricalPower(p.rotor, x[I::kThrust + i], T(v_B.dot(t_B)));
  }
  return power;
}

// A state at rest at p with attitude q, rotors at hover thrust, tilts zero.
AerialState<double> HoverState(const AerialParams<double>& p, const Vec3<double>& p_WB,
                               double yaw_rad = 0);

}  // namespace capsule::dynamics
