// The aerial cascade (paper Sec. III-A) with a position loop on top:
//
//   position:  v_cmd = v_r + K_p (p_r - p),  a_cmd = a_ff + K_v (v_cmd - v) + K_i int(v_cmd - v)
//              f_W   = m (a_cmd + g z_W)   or, with an attitude feed-forward (q_ff, F_ff),
//              f_W   = F_ff R(q_ff) z_B + m (a_cmd - a_ff)
//              tilt of f_W limited to max_tilt; z_d = f_W / |f_W|, yaw from the reference;
//              collective F = f_W . z_B (projected on the current body z)
//   attitude:  q_e = q_d^* (x) q (the body-frame error; taken with w >= 0, the short way),
//              phi = 2 atan2(|eps_e|, eta_e),  w_d = w_ff - K_att (phi / sin(phi/2)) eps_e
//              ("quaternion linear", Lyu et al. 2017; NOTES.md item 5: the paper's eps is
//              eps_e, and the sign is fixed by this order of q_e, checked in simulation)
//   rate:      tau = K_p e + K_i int(e) + K_d e_dot, e = w_d - w, the integral clamped,
//              e_dot the backward difference of the error (w_d's change included, as in
//              the paper's Eq. 6) through a first-order 40 Hz filter
//   mixer:     (F, tau) -> (F_i, theta_i) with the saturation of mixer.h, then
//              u_i = CommandForThrust(F_i, V_battery) (voltage compensation)
#pragma once

#include <optional>

#include "capsule/dynamics/math.h"
#include "capsule/dynamics/mixer.h"
#include "capsule/dynamics/rotor.h"
#include "capsule/control/params.h"

namespace capsule::control {

using dynamics::Vec2;
using dynamics::Vec3;
using dynamics::Vec4;

// What the onboard estimator provides, with the actuators' own readings.
struct NavigationEstimate {
  Vec3<double> p_W = Vec3<double>::Zero();   // COM position, m
  Vec3<double> v_W = Vec3<double>::Zero();   // COM velocity, m/s
  Vec4<double> q_WB = Vec4<double>(1, 0, 0, 0);
  Vec3<double> w_B = Vec3<double>::Zero();   // body rate (gyro less its bias estimate), rad/s
  double battery_v = 0;
  Vec2<double> tilt_rad = Vec2<double>::Zero();          // servo encoders: theta_i
  Vec2<double> tilt_rate_rad_s = Vec2<double>::Zero();   // and their rates
  Vec2<double> rotor_speed_rad_s = Vec2<double>::Zero(); // ESC telemetry: Omega_i
};

struct AttitudeFeedForward {
  Vec4<double> q_WB;                          // desired attitude
  double thrust_n = 0;                        // collective thrust
  Vec3<double> w_B = Vec3<double>::Zero();    // body-rate feed-forward
};

struct AerialReference {
  Vec3<double> p_W = Vec3<double>::Zero();
  Vec3<double> v_W = Vec3<double>::Zero();
  Vec3<double> a_W = Vec3<double>::Zero();    // acceleration feed-forward
  double yaw_rad = 0;
  std::optional<AttitudeFeedForward> attitude;  // from an optimised trajectory
  // Attitude mode (the paper's manual flight): the attitude and rate loops alone track
  // `attitude` (required) with its thrust; the position loop and p_W, v_W, a_W, yaw_rad
  // are not used.
  bool attitude_mode = false;
};

struct AerialCommand {
  Vec2<double> motor_cmd = Vec2<double>::Zero();  // u_i in [0, 1]
  Vec2<double> tilt_cmd_rad = Vec2<double>::Zero();
  Vec4<double> q_desired = Vec4<double>(1, 0, 0, 0);
  Vec3<double> rate_desired_B = Vec3<double>::Zero();
  dynamics::Wrench wrench_desired;
  bool saturated = false;
};

class AerialController {
 public:
  AerialController(const AerialControllerParams& params, double dt_s);

  // Full cascade from a position reference.
  AerialCommand Update(const AerialReference& ref, const NavigationEstimate& est);

  // Attitude and rate loops only: track q_d with collective thrust F (for attitude tests
  // and for manual flight, as in the paper's experiments).
  AerialCommand UpdateAttitude(const Vec4<double>& q_d, double thrust_n, const Vec3<double>& w_ff_B,
                               const NavigationEstimate& est);

  // Clears integrators and filters; `thrust_n` seeds nothing but is kept for symmetry.
  void Reset();

  // The attitude law alone (body-rate command for attitude error), exposed for tests.
  Vec3<double> AttitudeLaw(const Vec4<double>& q_d, const Vec4<double>& q) const;

  // The rate the rate loop controls: the robot's angular momentum about its COM over J,
  //   w_h = J^-1 h_B = w + J^-1 (I_a (theta_1_dot + theta_2_dot) y_B + sum_i sigma_i I_p Omega_i t_i)
  // (aerial_model.h). The servos' reaction and the propellers' spin are internal to the
  // robot: only the rotors' thrust and drag torques change h_B, so the loop from the
  // mixer's torque to w_h is the rigid body's, J w_h_dot = tau - w x h_B.
  Vec3<double> MomentumRate_B(const NavigationEstimate& est) const;

 private:
  AerialCommand Allocate(const Vec4<double>& q_d, double thrust_n, const Vec3<double>& w_ff_B,
                         const NavigationEstimate& est);

  robot::AerialControl gains_;
  double mass_kg_;
  double dt_s_;
  dynamics::MixerGeometry mixer_;
  dynamics::RotorParams<double> rotor_;
  double max_tilt_tan_;
  Vec3<double> inertia_kg_m2_;      // J, diagonal
  double assembly_inertia_kg_m2_;   // I_a
  double derivative_filter_gain_;  // first-order filter on the rate error's derivative
  Vec3<double> velocity_integral_ = Vec3<double>::Zero();
  Vec3<double> rate_integral_ = Vec3<double>::Zero();
  Vec3<double> rate_derivative_ = Vec3<double>::Zero();
  std::optional<Vec3<double>> last_rate_error_;
};

}  // namespace capsule::control
