// The rotor layout the aerial fit models: the bi-copter of the robot file's `geometry`, or
// the generic multirotor listed in its `airframe.rotors`, and the wrench of its rotors.
//
// Frames and units: B is the body frame (FLU) at the COM; SI units. Rotor i's hub sits at
// p_i from a reference point (B axes); the COM is at c = (c_x, 0, -H) from that point
// (c_x = geometry.com_offset_x_m, H = geometry.rotor_height_m), so the hub is at
// r_i = p_i + (-c_x, 0, H) from the COM. At servo angle theta_i the thrust direction is
// the zero-tilt axis a_i turned about the tilt axis e_i (Rodrigues; e_i = 0: fixed rotor):
//   t_i = a_i cos theta_i + (e_i x a_i) sin theta_i + e_i (e_i . a_i)(1 - cos theta_i)
//   F_B = sum_i F_i t_i
//   tau_B = sum_i r_i x F_i t_i - c_q sum_i s_i F_i t_i
// with s_i = +1 for a rotor turning counter-clockwise about +a_i (its drag reaction on the
// body is about -t_i), -1 for clockwise. The bi-copter is p_1,2 = (0, +-D/2, 0),
// a = z_B, e = y_B, servos 0 and 1, s = (+1, -1): exactly dynamics::RotorWrench_B.
#pragma once

#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include "capsule/robot/robot.h"
#include "capsule/sysid/log_series.h"

namespace capsule::sysid {

struct RotorLayout {
  Eigen::Vector3d position_m = Eigen::Vector3d::Zero();  // p_i
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();       // a_i (unit)
  Eigen::Vector3d tilt_axis = Eigen::Vector3d::Zero();   // e_i (unit, or zero: fixed)
  double spin = 1.0;                                     // s_i
  std::optional<int> servo;                              // servo_rad column of a tilting rotor; empty: fixed
};

struct Airframe {
  std::string name;  // "bi-copter" or "multirotor (4 rotors)"
  std::vector<RotorLayout> rotors;
  // Rotor i's command is the log's output outputs[i], u = (c - lo) / (hi - lo) in [0, 1]
  // with (lo, hi) = command_range in command_unit (robot file: airframe).
  std::vector<int> outputs;
  robot::MotorCommandUnit command_unit = robot::MotorCommandUnit::kNormalised;
  double command_lo = 0.0, command_hi = 1.0;
  bool tilting() const;
  int servo_count() const;  // 1 + the largest servo column (0 without tilting rotors)
};

// The layout of robot.airframe (the bi-copter's from geometry.rotor_spacing_m).
Airframe AirframeOf(const robot::Robot& robot);

// Each rotor's command u_i in [0, 1] from the log's actuator outputs (motor_cmd), exactly
// as the airframe says: output outputs[i], u = clamp((c - lo) / (hi - lo), 0, 1). Throws
// std::invalid_argument when the log's unit is not the airframe's or an output is beyond
// the log's, naming the robot file's key and what the log has.
TimeSeries RotorCommands(const LogSeries& log, const Airframe& airframe);

// The log's outputs that vary by more than 5 % of the command range and are no rotor of
// the airframe (to say so: they may be rotors the robot file does not list).
std::vector<int> ActiveOutputsNotRotors(const LogSeries& log, const Airframe& airframe);

// t_i at servo angle tilt_rad.
Eigen::Vector3d ThrustDirection(const RotorLayout& rotor, double tilt_rad);

// F_B and tau_B of thrusts F_i (N) at servo angles theta_i (rad; a fixed rotor's is
// ignored), with the COM offset (c_x, H) and drag-torque coefficient c_q (m).
void MultirotorWrench_B(const Airframe& airframe, const Eigen::VectorXd& thrust_n, const Eigen::VectorXd& tilt_rad,
                        double com_offset_x_m, double rotor_height_m, double drag_torque_coeff_m,
                        Eigen::Vector3d* force_B, Eigen::Vector3d* torque_B);

// Rotor drag (blade flapping and induced drag of a rotor moving edgewise). Rotor i turns at
// the fraction n_i = sqrt(F_i / F_max) of its full-command speed (thrust goes with the
// square of the speed; F_max at the nominal voltage). Moving with the body velocity v_B
// (no wind; the rotation's share w x r_i is left out), its disc feels the in-plane part
// v_i = v_B - t_i (t_i . v_B) and gives
//   f_i   = -c_rd n_i v_i                        (drag force, at the hub)
//   tau_i = r_i x f_i - c_rm n_i t_i x v_B        (its lever arm, and the flapping moment:
//                                                  the disc tilts away from v, nose up)
// c_rd (N s/m) and c_rm (N m s/m) per rotor at full speed: rotors.rotor_drag_n_s_m and
// rotors.rotor_drag_moment_n_s.
struct RotorDragParams {
  double max_thrust_n = 1.0;
  double com_offset_x_m = 0.0, rotor_height_m = 0.0;
  double drag_n_s_m = 0.0;   // c_rd
  double moment_n_s = 0.0;   // c_rm
};
double RotorSpeedFraction(double thrust_n, double max_thrust_n);
void RotorDragWrench_B(const Airframe& airframe, const Eigen::VectorXd& thrust_n, const Eigen::VectorXd& tilt_rad,
                       const RotorDragParams& params, const Eigen::Vector3d& v_B, Eigen::Vector3d* force_B,
                       Eigen::Vector3d* torque_B);

}  // namespace capsule::sysid
