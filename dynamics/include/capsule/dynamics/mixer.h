// The mixer: rotor thrusts and tilts <-> collective force and body torques.
//
// With the virtual inputs a = (F1 sin th1, F1 cos th1, F2 sin th2, F2 cos th2) the
// wrench of aerial_model.h (rotor drag torque included) is linear in a:
//
//   F     =                 a2          + a4
//   tau_x =  -c_q a1 + D/2 a2 + c_q a3 - D/2 a4
//   tau_y =   H a1   + c_x a2 + H a3   + c_x a4
//   tau_z = -D/2 a1 - c_q a2 + D/2 a3 + c_q a4
//
// (the paper's Eq. 4 in FLU when c_x = c_q = 0). F is the force along z_B; the body-x
// force a1 + a3 = (tau_y - c_x F) / H is not a free input and follows from tau_y.
// Inverse, in closed form from the matrix (NOTES.md item 1: the printed F1, F2 are wrong):
//   a2 + a4 = F,  a1 + a3 = (tau_y - c_x F) / H,
//   [D/2  c_q; -c_q  D/2] [a2 - a4; a3 - a1] = [tau_x; tau_z]
//   F_i = |(a_sin, a_cos)|,  theta_i = atan2(a_sin, a_cos).
//
// Saturation, when a request exceeds the rotors: thrust first, then roll, then pitch and
// yaw together. (1) F is clipped to [2 F_min, 2 F_max]; (2) tau_x is scaled down until
// both vertical parts a2, a4 lie in [F_min, F_max]; (3) the horizontal parts a1, a3 are
// scaled by one factor until every rotor has |theta_i| <= theta_max and F_i <= F_max.
// The result reports the wrench actually produced.
#pragma once

#include "capsule/dynamics/math.h"
#include "capsule/robot/robot.h"

namespace capsule::dynamics {

struct Wrench {
  double force_n = 0;            // F along z_B
  Vec3<double> torque_n_m = Vec3<double>::Zero();  // tau_B
};

struct ActuatorSetpoint {
  Vec2<double> thrust_n = Vec2<double>::Zero();  // F_1, F_2
  Vec2<double> tilt_rad = Vec2<double>::Zero();  // theta_1, theta_2
};

struct MixerResult {
  ActuatorSetpoint actuators;
  Wrench achieved;        // the wrench of `actuators` (equals the request when !saturated)
  bool saturated = false;
};

struct MixerGeometry {
  double rotor_spacing_m;   // D
  double rotor_height_m;    // H
  double com_offset_x_m;    // c_x
  double drag_torque_coeff_m;  // c_q
  double min_thrust_n;
  double max_thrust_n;
  double tilt_limit_rad;
};

MixerGeometry MixerGeometryFromRobot(const robot::Robot& robot);

// Actuators to wrench (the forward map above).
Wrench MixerForward(const MixerGeometry& g, const ActuatorSetpoint& a);

// Wrench to actuators, exact where feasible (no limits applied).
ActuatorSetpoint MixerInverse(const MixerGeometry& g, const Wrench& w);

// Wrench to actuators within the limits, by the saturation strategy above.
MixerResult MixerAllocate(const MixerGeometry& g, const Wrench& w);

}  // namespace capsule::dynamics
