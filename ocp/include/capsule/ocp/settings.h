// The choices of capsule's trajectory problems that are not the robot's: discretisation,
// the margins the optimiser keeps, the objective's weights and the solver. The robot's
// own values and limits are OcpParams (params.h). Defaults are stated here and in
// docs/ocp.md; SettingsFromRobot takes the objective's time weight from the robot file.
#pragma once

#include "capsule/ocp/solver.h"
#include "capsule/robot/robot.h"

namespace capsule::ocp {

struct OcpSettings {
  // Discretisation: knots per second of the nominal duration, clamped to [min, max].
  double knots_per_second = 10;          // flight
  double wheel_knots_per_second = 4;     // wheels (slower motion, stiffer solve)
  int min_knots = 10;
  int max_knots = 200;
  // A wheel segment has at most 100 knots (1 s apart on the bench's 50 m roll): in the
  // closed loop 100 knots track a 50 m roll as 200 do (wheel RMSE 0.0125 / 0.0132 m,
  // energy +3.6 % / +3.6 % of the prediction; 50 knots 0.0137 m, 25 knots 0.028 m:
  // ocp_wheel_knots_test, docs/ocp.md) and solve in half the time. Segments shorter
  // than 25 s are not affected.
  int max_wheel_knots = 100;
  // ... and its knots at most this far apart along the plan's path, whatever the caps: the
  // setpoints are the straight chords between knots, and a chord longer than a turn's
  // diameter cuts the turn (docs/ocp.md, "Long wheel runs beside obstacles").
  double max_wheel_knot_spacing_m = 0.6;
  // Flight (SettingsFromRobot: the robot file's planning.max_air_speed_mps,
  // max_climb_mps and takeoff_climb_mps, the limits the planner prices with).
  double max_air_speed_mps = 2.0;        // |v_WB_W|
  double max_climb_mps = 1.5;            // |v_z| in the air (the onboard position loop's climb rate)
  double max_takeoff_climb_mps = 0.5;    // v_z during the take-off climb (lift-off transient of the onboard)
  // Wheels.
  // |s_dot| (SettingsFromRobot: planning.wheel_speed_mps, the speed the planner prices
  // rolling at): a margin under servos.speed_limit_rad_s x r (0.98 m/s) for balancing.
  double max_wheel_speed_mps = 0.6;
  double max_yaw_rate_rad_s = 1.5;
  // The warm start's mean speed at most this: its smooth rest-to-rest profile peaks at
  // 1.875 times the mean, so at the 0.6 m/s limit's pace it starts 1.9 times over the
  // limit; at 0.5 m/s the default mission's climb solves in 14 iterations, at 0.6 m/s in
  // 128 (docs/ocp.md, "Wheel speed"). Its duration also sets the knot count.
  double wheel_warm_start_speed_mps = 0.5;
  // Contact (docs/ocp.md, "Wheel contact"): at every knot each wheel's normal force is at
  // least this share of its static load on level ground, M g / 2 (CapsuleBot: 0.25 x
  // 8.83 N = 2.21 N), and its friction need within wheels.friction_coefficient times it.
  // Why a margin and not zero: the balance loop's own corrections around the planned
  // motion move the normal force, and a plan that uses it all up leaves them none.
  double wheel_normal_force_margin = 0.25;
  bool wheel_contact_limits = true;  // false: without the contact rows (what the motion alone would need)
  // Wheel segments keep the footprint radius plus maps.clearance_margin_m from the
  // obstacles beside them (wheel.h, "clearance"); false: the corridor alone.
  bool wheel_clearance_rows = true;
  // Objective: energy + time_weight_j_per_s T + input-rate regularisation.
  double time_weight_j_per_s = 0;        // SettingsFromRobot: planning.time_weight_j_per_s; 0 = energy alone
  double motor_rate_weight_j = 50;       // J per (unit of u per knot)^2
  double tilt_rate_weight_j_per_rad2 = 5;  // J per (rad per knot)^2
  // Wheel commands: the wheeled pendulum is non-minimum-phase, so the balance cascade
  // answers every change of acceleration late; this weight keeps the wheel trajectory
  // smooth enough to follow without slowing it much (docs/ocp.md, "Objective").
  double wheel_rate_weight_j_s2_per_rad2 = 1.0;  // J per (rad/s per knot)^2
  SolverOptions solver;
};

// The defaults above with the robot file's planning.time_weight_j_per_s, flight limits and
// rolling speed; throws std::invalid_argument for a rolling speed the servos cannot reach.
OcpSettings SettingsFromRobot(const robot::Robot& robot);

// Knots of a flight or wheel segment whose warm start lasts nominal_duration_s: the
// knots per second above, clamped to [min_knots, max_knots]. Wheels: at most
// max_wheel_knots, but at least enough that knots evenly spread over the path's
// length_m are at most max_wheel_knot_spacing_m apart.
int FlightKnotCount(const OcpSettings& s, double nominal_duration_s);
int WheelKnotCount(const OcpSettings& s, double nominal_duration_s, double length_m);

}  // namespace capsule::ocp
