// Identification of the wheel-mode parameters from a log: the centre of mass's height
// above the axle (h = -geometry.rotor_height_m) and the rolling resistance
// (wheels.rolling_resistance), on the wheeled inverted pendulum of capsule::dynamics
// (wheel_model.h), solved with Ceres (automatic differentiation, Huber loss, 1-sigma from
// ceres::Covariance).
//
// Equation: the sum of wheel_model.h's Lagrange equations for s and delta, the latter
// divided by r, has no servo torque in it (the servos push the wheels and the body
// equally and oppositely). With the generalised momenta
//   p_s = m11 s_dot + m12 delta_dot,   p_delta = m12 s_dot + m22 delta_dot,
//   m11 = M + 2 I_w / r^2,  m12 = M_b l cos(delta'),  m22 = I_b + M_b l^2,  delta' = delta + delta_0,
// with the rotors off, on a slope beta (m12 = M_b l cos(delta' + beta) then):
//   d/dt (p_s + p_delta / r) = -C_rr M g cos(beta) tanh(s_dot / 0.01 m/s) - M g sin(beta)
//                              + M_b l [g sin(delta') - sin(delta' + beta) s_dot delta_dot] / r.
// Integrated over a window [t_a, t_b] (no differentiation of noisy signals):
//   r_w = [P(t_b) - P(t_a)] - integral of the right-hand side (trapezoid on the log's grid)
// in N s, P = p_s + p_delta / r. M_b, l, delta_0 and I_b follow from the robot file's
// whole-robot values exactly as dynamics::WheelParamsFromRobot splits them, with the
// unknown H (l and delta_0 from c_x and h = -H; I_b from J_yy and l).
//
// Measured: delta from the attitude (pitch of R_WB), delta_dot = gyro y (the pitch rate
// in B for zero roll) less its bias, s_dot = r (mean servo speed relative to the body +
// delta_dot) (rolling without slip). The bias is the gyro's integral less the attitude's
// change of pitch over the usable samples, per second: on a slope it would otherwise
// bring a force that follows the direction of rolling (the rolling resistance's). Given: body.mass_kg, wheels.mass_kg, wheels.inertia_kg_m2,
// body.inertia_kg_m2[1], geometry.com_offset_x_m, geometry.wheel_radius_m.
//
// Windows are selected automatically: runs of mode `wheel` without gaps, with every motor
// command 0 for at least settle_s (the rotor thrust has died out), cut into disjoint
// windows of window_s (one grid sample between neighbours, so no two share an endpoint's
// noise). Each window's slope, taken as constant in it, is the axle's rise over its
// horizontal travel along the heading, tan(beta) = dz_axle / dh (the axle from the
// logged COM position and attitude, placed with H: the prior's, then again with the
// estimate), over the window widened until it has travelled 5 cm (at most 2 s); a window
// that rises over 2 mm without travelling that far is left out. Without a position
// signal the ground is taken as flat.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "capsule/robot/robot.h"
#include "capsule/sysid/fit_parameter.h"
#include "capsule/sysid/log_series.h"

namespace capsule::sysid {

struct WheelFitOptions {
  double rate_hz = 400.0;    // alignment rate
  double window_s = 0.25;    // length of one integration window
  double settle_s = 0.5;     // rotors off (commands 0) this long before a window
  double min_wheel_time_s = 2.0;  // fewer seconds of windows: kNotEnoughData
  int max_iterations = 50;
};

struct WheelFitResult {
  FitStatus status = FitStatus::kNotEnoughData;
  std::string summary;
  std::vector<FitParameter> parameters;  // geometry.rotor_height_m, wheels.rolling_resistance
  robot::Robot fitted;                   // the prior with the identifiable estimates
  std::size_t windows = 0;
  double wheel_time_s = 0.0;             // in the windows
  double prior_rms_n_s = 0.0;            // RMS of r_w at the prior and at the estimate
  double fitted_rms_n_s = 0.0;
};

// Throws std::invalid_argument when the log lacks a signal the fit needs (named) or the
// options are out of range.
WheelFitResult FitWheel(const LogSeries& log, const robot::Robot& prior, const WheelFitOptions& options = {});

}  // namespace capsule::sysid
