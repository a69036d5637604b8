// The balance cascade's gains from the robot's wheel model: pole placement on the
// wheeled pendulum linearised upright on flat ground, discretised at the control rate.
//
// Plant (dynamics/wheel_model.h, delta' = delta + delta_0 small, beta = 0, rolling
// resistance left out): with M_eff = M + 2 I_w / r^2, a = M_b l, I_p = I_b + M_b l^2,
//   M_eff s_ddot + a delta_ddot = tau / r
//   a s_ddot + I_p delta_ddot   = -tau + a g delta'
//   tau = 2 K (u - s_dot / r + delta_dot)      (both servos' speed loops, within limits)
// u the common wheel speed command relative to the body (what the cascade outputs). The
// state x = [z, v, delta', delta_dot], z = int(v - v_d), v = s_dot; u held over each
// period T (ZOH, exact by the matrix exponential). The servo loop's mode (a few ms) is
// in the model: it is what makes gains designed in continuous time chatter at T.
//
// Design: u = -k x placing the closed loop's four poles at the robot file's
// (control.terrestrial.balance_*), mapped to the control rate by z = exp(s T), by
// Ackermann's formula k = [0 0 0 1] C^-1 phi(A), C = [B AB A^2B A^3B], phi the poles'
// characteristic polynomial. The poles, not the gains, describe the behaviour: a robot
// with another COM height, mass, inertia, wheel or servo gets the gains that give it the
// same closed loop. In the cascade's terms (wheel_controller.h):
//   u = K_p (delta + K_v (v - v_d) + K_vi z) + K_d delta_dot
//   => K_p = -k_3, K_d = -k_4, K_v = k_2 / k_3, K_vi = k_1 / k_3.
#pragma once

#include <Eigen/Dense>
#include <array>
#include <complex>
#include <vector>

#include "capsule/dynamics/wheel_model.h"
#include "capsule/robot/robot.h"

namespace capsule::control {

// The balance cascade's gains (wheel_controller.h's names and units).
struct WheelBalanceGains {
  double pitch_p = 0;                    // K_p: wheel rad/s per rad of pitch error
  double pitch_d = 0;                    // K_d: wheel rad/s per rad/s of pitch rate
  double velocity_gain_rad_per_mps = 0;  // K_v
  double velocity_i_rad_per_m = 0;       // K_vi
};

// +1 when the COM lies above the axle (the model is linearised at delta' = 0), -1 below
// it (at delta' = pi, the pendulum hanging; delta' then counts from there).
double WheelBalanceSide(const dynamics::WheelParams<double>& p);

// The linearised plant of the header, discretised at dt_s: x(k+1) = A x(k) + B u(k).
struct WheelBalanceModel {
  Eigen::Matrix4d a = Eigen::Matrix4d::Zero();
  Eigen::Vector4d b = Eigen::Vector4d::Zero();
};
WheelBalanceModel DiscreteWheelBalanceModel(const dynamics::WheelParams<double>& p, double dt_s);

// The continuous-time poles of robot::TerrestrialControl's balance_* keys, 1/s.
std::array<std::complex<double>, 4> WheelBalancePoles(const robot::TerrestrialControl& t);

// The state feedback k (u = -k x) that places the model's closed-loop poles at the
// discrete poles z (a conjugate pair or real); throws std::invalid_argument when the model
// is not controllable (the COM on the axle: robot check refuses it).
Eigen::RowVector4d PlaceWheelBalancePoles(const WheelBalanceModel& model, const std::array<std::complex<double>, 4>& z);

// The gains for robot p at control period dt_s with the continuous poles s.
WheelBalanceGains DesignWheelBalanceGains(const dynamics::WheelParams<double>& p, double dt_s,
                                          const std::array<std::complex<double>, 4>& s);

// The closed loop's eigenvalues: the model under the cascade's linear law with gains g and
// the pitch-error integral pitch_i (state w = int(delta' - delta_ref), advanced by T e),
// the command applied delay_steps periods late (a measurement delay).
std::vector<std::complex<double>> WheelBalanceClosedLoopEigenvalues(const WheelBalanceModel& model, double dt_s,
                                                                    const WheelBalanceGains& g, double pitch_i,
                                                                    int delay_steps = 0);

}  // namespace capsule::control
