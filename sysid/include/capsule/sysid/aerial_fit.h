// Identification of the aerial parameters from a flight log, by equation error on the
// rigid-body model of capsule::dynamics (aerial_model.h) with the rotor layout of the robot
// file's `airframe` (multirotor.h: the bi-copter, or a generic multirotor of listed fixed or
// tilting rotors), solved with Ceres (the Jacobian written out, Huber loss) and with
// 1-sigma bounds from ceres::Covariance. The residual and its Jacobian: aerial_residual.h.
//
// The log is aligned on one time base (log_series.h) and only free-flight samples are used
// (flight_phases.h: detected from the thrust, the accelerometer, the height and the land
// detector; valid; in the window). For each such sample k:
//   F_i,k      = first-order lag (time constant tau_m) of the steady thrust
//                F_ss = F_max (V / V_nom)^e ((1 - k) u_i + k u_i^2)        (rotor.h),
//                L_k = L_k-1 + (1 - exp(-dt / tau_m)) (F_ss,k-1 - L_k-1): exact for a
//                command held over each step; computed as F_max ((1 - k) lag(s_V u) +
//                k lag(s_V u^2)) since the lag is linear
//   theta_i,k  = the measured servo angle of a tilting rotor (0 when the log has none)
//   F_B, tau_B = sum_i F_i t_i, sum_i (r_i x F_i t_i - s_i c_q F_i t_i)     (multirotor.h)
//                with r_i = p_i + (-c_x, 0, H): for the bi-copter RotorWrench_B exactly
//   F_rd, tau_rd = the rotor drag of multirotor.h (RotorDragWrench_B) at v_B = R_WB^T v_WB_W:
//                sum_i -c_rd n_i v_i and sum_i (r_i x (-c_rd n_i v_i) - c_rm n_i t_i x v_B),
//                n_i = sqrt(F_i / F_max) with k at its latest estimate
//   r_f,k      = f_meas,k+d_a - b_f - (F_B + F_rd - c_d v_B) / m             (m/s^2, 3)
//   r_w,k      = w_dot_meas,k+d_g - avg_k[J^-1 (tau_B + tau_rd - w x J w - q)]  (rad/s^2, 3)
//   q          = dh_r/dt + w x h_r, the bi-copter's rotors' and assemblies' own angular
//                momentum h_r = sum_i s_i I_p Omega_max n_i t_i + I_a (theta_1_dot +
//                theta_2_dot) y_B (N m s, in B; aerial_model.h's h_B less J w), with I_p,
//                Omega_max and I_a the robot file's (held; docs/sysid.md)
// where f_meas is the accelerometer's specific force, b_f its bias (estimated, a nuisance
// parameter), w_dot_meas the gyro differentiated by a centred Savitzky-Golay filter
// (local quadratic fit over 2N+1 samples: w_dot_k = sum_j j w_k+j / (dt sum_j j^2),
// j = -N..N), which adds no lag, avg_k the model's angular acceleration averaged over the
// samples k - N .. k + N the way that derivative averages the true one
// (aerial_residual.h, AveragingWeights: without it the fast part of the torque, which the
// derivative attenuates and the model would not, biases the inertia high), and d_g, d_a
// the gyro's and accelerometer's delays behind the commands in grid samples (searched,
// -1 to max_sensor_delay_s). The other readings
// are taken as sampled with the IMU: the servo angle and the battery voltage at k + d_g,
// the attitude and velocity of the drag term at k + d_a. Each residual group
// is divided by its RMS at the prior (so both weigh alike) and passed through a Huber loss
// of width 3. Since the wrench is linear in the two lagged thrust terms of each rotor, it
// is precomputed per sample as six 3-vectors: the residual costs the same for any rotor
// count.
//
// Estimated: rotors.max_thrust_n (F_max), rotors.thrust_curve_quadratic (k),
// rotors.drag_torque_coeff_m (c_q), body.inertia_kg_m2[0..2] (J), geometry.rotor_height_m
// (H), geometry.com_offset_x_m (c_x), body.linear_drag_n_s_m (c_d), with
// AerialFitOptions::fit_rotor_drag rotors.rotor_drag_n_s_m (c_rd) and
// rotors.rotor_drag_moment_n_s (c_rm), and
// rotors.time_constant_s (tau_m, by golden-section search of the solved cost over
// [2 ms, 200 ms], refined by a parabola), and body.mass_kg m when the options list known
// payload changes (the force residual's mass is m + the payload changes up to the sample;
// without one, m only scales F_max and is given), and rotors.thrust_voltage_exponent e
// (golden section of the re-solved cost over [0, 4]) when the in-air battery voltage spans
// at least 3 % (the sag under load alone follows the command, which k explains as well).
// Given: the rotor positions and axes, the battery's nominal voltage, and for the
// bi-copter rotors.spin_inertia_kg_m2 (I_p), rotors.max_speed_rad_s (Omega_max) and
// wheels.inertia_kg_m2 (I_a, one wheel-rotor assembly about its shaft).
//
// Weights: each residual group is divided by its RMS at a first estimate (a solve from the
// prior on the search's samples), not at the prior, so a poor prior does not weigh the
// groups by its own error.
//
// Identifiability, the same for any prior and any units: a parameter is held at its prior
// and reported not identifiable when the normalised Fisher information (J^T J of each
// parameter's change relative to its reference) has an eigenvalue under 1e-9 of its
// largest along it, when the covariance is rank-deficient, or when its 1-sigma exceeds
// 30 % of its reference: the estimate, at least a floor from the robot's mass and the
// airframe's geometry (aerial_fit.cc, ReferenceFloors). For a multirotor of vertical
// rotors H makes no torque and is always reported so.
//
// A failed fit (FitStatus::kFailed, the reason in `failure`): a sensor delay at either
// edge of its search, an accelerometer bias above max_accel_bias_mps2, an estimate no
// robot can have (F_max <= 0, k outside [0, 1], a negative drag-torque coefficient or
// drag, a principal inertia <= 0 or above the sum of the other two, a mass <= 0), or a
// fitted robot file that fails robot::Validate (`capsule robot check`).
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <string>
#include <vector>

#include "capsule/robot/robot.h"
#include "capsule/sysid/fit_parameter.h"
#include "capsule/sysid/flight_phases.h"
#include "capsule/sysid/log_series.h"

namespace capsule::sysid {

// A known change of the carried mass at t_s (s since the log's start, as LogSeries
// times): mass_kg added (negative: dropped). The payload is taken as a point mass at the
// centre of mass (the inertia and the COM do not change).
struct PayloadChange {
  double t_s = 0.0;
  double mass_kg = 0.0;
};

struct AerialFitOptions {
  double rate_hz = 400.0;          // alignment rate
  int derivative_half_width = 2;   // N of the gyro derivative
  bool fit_motor_time_constant = true;
  // rotors.thrust_voltage_exponent, when the in-air battery voltage spans at least 3 %.
  bool fit_voltage_exponent = true;
  // rotors.rotor_drag_n_s_m and rotors.rotor_drag_moment_n_s (needs the velocity). Off:
  // the robot file's values (0 by default: not modelled) are used and not reported.
  bool fit_rotor_drag = false;
  // The residual's Jacobian written out (aerial_residual.h); false: Ceres' automatic
  // differentiation of the same residual (the reference, several times slower).
  bool analytic_derivatives = true;
  double max_sensor_delay_s = 0.02;  // sensor delays searched in whole grid samples; 0: none
  int max_iterations = 50;
  std::size_t max_search_samples = 4000;   // per solve of the delay / motor-lag search
  std::size_t max_final_samples = 50000;   // in the final solve
  std::size_t max_covariance_samples = 12000;  // of those, in the rank check and covariance
  int tau_search_steps = 11;               // golden-section steps over log tau_m
  // With at least one, body.mass_kg (the mass before the first change) is estimated.
  std::vector<PayloadChange> payload_changes;
  PhaseOptions phases;  // the in-air detection (flight_phases.h), and the window to fit
  // A larger accelerometer bias fails the fit: 1.5 m/s^2 (0.15 g) is several times the
  // zero-g offsets MEMS accelerometers of this class specify (tens of mg); the thrust the
  // log lacks (outputs that are not the rotors' commands, ground contact) shows as one.
  double max_accel_bias_mps2 = 1.5;
};

// Measured and predicted signals of the fitted model on the in-air samples (at most
// 20000 of them, evenly thinned), for plots: rows are samples, columns x, y, z of B.
struct AerialPrediction {
  std::vector<double> t_s;  // s since the log's start
  Eigen::MatrixXd measured_force_mps2, predicted_force_mps2;                    // specific force
  Eigen::MatrixXd measured_angular_accel_rad_s2, predicted_angular_accel_rad_s2;  // w_dot
};

// Root-mean-square residuals of a model on a log.
struct PredictionError {
  double specific_force_mps2 = 0.0;   // RMS of |r_f| (3 components pooled)
  double angular_accel_rad_s2 = 0.0;  // RMS of |r_w|
  std::size_t samples = 0;
};

struct AerialFitResult {
  FitStatus status = FitStatus::kNotEnoughData;
  std::string failure;  // why the fit failed (kFailed); empty otherwise
  std::string summary;  // one paragraph a person can read (Ceres' brief report included)
  std::vector<FitParameter> parameters;
  std::vector<double> accel_bias_mps2;  // b_f (3)
  double gyro_delay_s = 0.0;   // the sensors' delays behind the commands found (whole grid
  double accel_delay_s = 0.0;  // samples, -1 to max_sensor_delay_s)
  double residual_correlation_samples = 1.0;  // tau_int the variances were scaled by
  robot::Robot fitted;                  // the prior with the identifiable estimates
  PredictionError prior_error;
  PredictionError fitted_error;
  double air_time_s = 0.0;
  std::string model;            // "bi-copter" or "multirotor (N rotors)" (robot file airframe)
  AerialPrediction prediction;  // of the fitted model
  FlightPhases phases;          // the in-air detection along the log (empty without a grid)
  std::vector<double> phase_t_s;  // the grid's times of phases.phase
};

// Throws std::invalid_argument when the log lacks a signal the model needs (named), has
// fewer than 1 s in the air, or the options are out of range.
AerialFitResult FitAerial(const LogSeries& log, const robot::Robot& prior, const AerialFitOptions& options = {});

// The prediction error of `model` on `log` (in-air samples, as in the fit, accelerometer
// bias taken as the mean residual).
PredictionError EvaluateAerial(const LogSeries& log, const robot::Robot& model, const AerialFitOptions& options = {});

}  // namespace capsule::sysid
