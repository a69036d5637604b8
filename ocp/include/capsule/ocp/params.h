// The robot as capsule's trajectory problems see it: the models' physical parameters and
// the limits the robot file sets, converted from the robot file once (OcpParamsFromRobot)
// at ocp's entry points (RefinePlan, ToFormatsTrajectory, ...) and passed below them.
// The algorithm's own choices (knots, weights, the solver) are OcpSettings (settings.h).
// Frames and units as in dynamics/: W the map frame (z up), B FLU at the COM, SI units.
#pragma once

#include <string>

#include "capsule/dynamics/aerial_model.h"
#include "capsule/dynamics/power.h"
#include "capsule/dynamics/wheel_model.h"
#include "capsule/robot/robot.h"

namespace capsule::ocp {

struct OcpParams {
  std::string robot_name;                   // name: trajectory.json's "robot"
  dynamics::AerialParams<double> aerial;    // the flight problems' model (aerial_model.h)
  dynamics::WheelParams<double> wheel;      // the wheel problems' model (wheel_model.h)
  dynamics::PowerParams<double> power;      // both problems' electrical power (power.h)
  double nominal_voltage_v = 0;             // battery.nominal_voltage_v: the thrust curve's voltage in the problems
  double tilt_limit_rad = 0;                // servos.tilt_limit_deg: |theta_i|, |theta_cmd_i| in the air
  // What the onboard controllers follow (control/).
  double max_attitude_tilt_rad = 0;         // control.aerial.max_tilt_deg: z_B from vertical
  double max_body_rate_rad_s = 0;           // control.aerial.max_rate_rad_s: |w_WB_B| per axis
  double landing_descent_mps = 0;           // control.mode.landing_descent_mps: a landing's |v_z|, at touch-down
  double max_pitch_rad = 0;                 // control.terrestrial.max_pitch_ref_deg: |delta - delta_rest|
  double friction_coefficient = 0;          // wheels.friction_coefficient: a wheel's friction <= mu N
  // The robot's size against the map.
  // Distance-field value kept at the COM in the air: the footprint radius
  // max(size_m[0], size_m[1]) / 2 plus maps.clearance_margin_m.
  double clearance_m = 0;
  // Lateral distance from the plan's polyline on the wheels: the plan keeps the footprint
  // radius from what the robot cannot roll over, and the wheel meets the ground up to r
  // ahead (control/terrain.h), so the refined path keeps that reach clear only within
  // max(0, footprint radius - geometry.wheel_radius_m) (CapsuleBot: 0.24 - 0.14 = 0.10 m;
  // at 0.25 m the refined wall and rough paths cut the plan's corners into the wall and
  // field B).
  double corridor_half_width_m = 0;
  // What the rolling body meets (ground_obstacles.h): the step it rolls up
  // (maps.max_step_m) and its height with the margin above it (geometry.size_m[2] +
  // maps.clearance_margin_m).
  double max_step_m = 0;
  double body_clear_height_m = 0;
  // The plan's nominal motion (planning:): the warm starts' speeds, and the take-off's
  // hold (the onboard transition at idle, then the spin-up at hover power).
  double wheel_speed_mps = 0;               // planning.wheel_speed_mps
  double air_speed_mps = 0;                 // the energy-optimal cruise speed (dynamics/flight_power.h)
  double takeoff_align_s = 0;               // planning.takeoff_align_s
  double takeoff_spinup_s = 0;              // planning.takeoff_spinup_s
};

OcpParams OcpParamsFromRobot(const robot::Robot& robot);

}  // namespace capsule::ocp
