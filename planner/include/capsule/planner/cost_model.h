// The mission cost model: energy and duration of rolling, flying, taking off and
// landing. Rolling is priced from the robot file's `planning:` section (paper IV-A);
// flight from the rotor and power models at the robot file's mass, drag and figure of
// merit (dynamics/flight_power.h, the models the optimizer and the simulator use), times
// the calibration factor planning.air_power_factor (f, default 1).
//
// For a polyline of robot-centre waypoints p_0 .. p_n (map frame W, metres), with
// l_k = |p_k - p_{k-1}|, rise d_k = z_k - z_{k-1} and climb c_k = max(d_k, 0), per piece k:
//   rolling  E = l_k wheel_power_w / wheel_speed_mps + m g c_k / wheel_climb_efficiency
//            T = l_k / wheel_speed_mps
//   flight   T = max(l_k / v*, c_k / v_up, max(-d_k, 0) / v_down)
//            E = P_piece T + m g c_k / eta_air
// summed over the pieces (climb counts piece by piece, descents give nothing back), with
//   v*       the energy-optimal cruise speed within planning.max_air_speed_mps (flight_power.h),
//   P_piece  f P_level(v*) (air, take-off), f P_vert(-v_land) (landing: the onboard's
//            descent at v_land = control.mode.landing_descent_mps),
//   v_up     planning.takeoff_climb_mps (take-off), planning.max_climb_mps (air, landing),
//   v_down   v_land (landing), planning.max_climb_mps (air, take-off),
//   eta_air  m g v_t / (f (P_vert(v_t) - P_h)), v_t = planning.takeoff_climb_mps: the
//            rotors' extra power per watt of climb (momentum theory: about 2 FM eta_motor).
// Each flight starts and ends at rest: with the level acceleration a = g tan(control.
// aerial.max_tilt_deg) a rest-to-rest flight of length L at v* lasts L / v* + v* / a and
// spends v* / a (2 P_acc(a) - P_level(v*)) more than cruising (flight_power.h, (2)); half
// of that goes to the take-off, half to the landing:
//   take-off fixed  T = takeoff_align_s + takeoff_spinup_s + v* / (2 a)
//                   E = takeoff_align_s P_idle + takeoff_spinup_s f P_h + f v* / (2 a) (2 P_acc - P_level)
//            (the trajectory's hold: the onboard's transition at idle power, the rotors
//            at hover before lift-off), plus its pieces: the rise from the ground pose
//            (centre wheel_radius_m above the surface) to the first flight waypoint;
//   landing fixed   T = v* / (2 a), E = f v* / (2 a) (2 P_acc - P_level), plus its
//            pieces: the descent at v_land from the landing's start height to the ground
//            pose, so a landing that starts high costs its height.
// Objective J = E + time_weight_j_per_s T. m is body.mass_kg, g standard gravity.
//
// Noise (quiet zones): a source of level L_1 at 1 m (air_noise_db_at_1m while the
// rotors turn: air, take-off, landing; wheel_noise_db_at_1m when rolling) heard at
// distance d with spherical spreading: L(d) = L_1 - 20 log10(d / 1 m). An observer
// with limit L_max is broken by every point closer than d_min = 10^((L_1 - L_max) / 20).
#pragma once

#include <Eigen/Core>

#include <string>
#include <vector>

#include "capsule/formats/mode.h"
#include "capsule/robot/robot.h"

namespace capsule::planner {

struct SegmentCost {
  double energy_j = 0;
  double duration_s = 0;
  double length_m = 0;
};

// The flight figures the cost model derives from the robot file (header), the factor f
// applied to every power.
struct FlightFigures {
  double hover_power_w = 0;            // f P_h
  double cruise_speed_mps = 0;         // v*
  double cruise_power_w = 0;           // f P_level(v*)
  double cruise_j_per_m = 0;           // f P_level(v*) / v*
  double climb_efficiency = 0;         // eta_air
  double takeoff_climb_mps = 0;        // v_t
  double max_climb_mps = 0;            // planning.max_climb_mps
  double landing_descent_mps = 0;      // v_land
  double landing_power_w = 0;          // f P_vert(-v_land)
  double accel_mps2 = 0;               // a
  double accel_power_w = 0;            // f P_acc(a)
  double idle_power_w = 0;             // P_idle, the take-off's transition
  double rest_to_rest_s = 0;           // v* / a
  double rest_to_rest_j = 0;           // f v* / a (2 P_acc - P_level)
};

// A point where the predicted sound level must stay below a limit.
struct QuietZone {
  Eigen::Vector3d p_W = Eigen::Vector3d::Zero();  // observer position in W [m]
  double limit_db = 0;                            // sound pressure level limit [dB]
};

class CostModel {
 public:
  explicit CostModel(const robot::Robot& robot);

  const robot::Planning& params() const { return p_; }
  const FlightFigures& flight() const { return f_; }
  double mass_kg() const { return mass_kg_; }
  double wheel_radius_m() const { return wheel_radius_m_; }
  // The robot file's battery, for the state of charge along a plan (charge.h).
  const robot::Battery& battery() const { return battery_; }

  // The cost of one segment of `mode` through `waypoints` (any number, >= 1).
  SegmentCost Segment(formats::Mode mode, const std::vector<Eigen::Vector3d>& waypoints) const;
  // One straight piece of a `mode` segment, without its fixed part.
  SegmentCost Piece(formats::Mode mode, const Eigen::Vector3d& a, const Eigen::Vector3d& b) const;
  // Fixed part of a take-off or landing (zero for wheel and air).
  SegmentCost Fixed(formats::Mode mode) const;
  // J = E + time_weight T.
  double Objective(const SegmentCost& c) const { return c.energy_j + p_.time_weight_j_per_s * c.duration_s; }
  // A lower bound of any piece's objective per metre: rolling (kWheel), or any flight mode.
  double ObjectivePerMetre(formats::Mode mode) const;
  // The largest climb efficiency of the modes: m g c / eta_max bounds every piece's climb.
  double MaxClimbEfficiency() const;

  // Source level at 1 m of a mode [dB].
  double NoiseAt1m(formats::Mode mode) const;
  // Closest a `mode` source may come to `zone` [m].
  double MinDistance(formats::Mode mode, const QuietZone& zone) const;
  // Whether the straight piece a-b in `mode` keeps every zone under its limit.
  bool Quiet(formats::Mode mode, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
             const std::vector<QuietZone>& zones) const;

 private:
  robot::Planning p_;
  FlightFigures f_;
  double mass_kg_;
  double wheel_radius_m_;
  robot::Battery battery_;
};

// The figures of the header for `robot` (also what `capsule robot show` prints).
FlightFigures FlightFiguresOf(const robot::Robot& robot);

// Distance from point q to the segment a-b [m].
double PointSegmentDistance(const Eigen::Vector3d& q, const Eigen::Vector3d& a, const Eigen::Vector3d& b);

}  // namespace capsule::planner
