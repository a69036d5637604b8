// A wheel segment as an optimal-control problem on the wheeled inverted pendulum of
// dynamics/wheel_model.h, by the same trapezoidal collocation with free final time as
// flight.h (knots t_k = k T / N, defects x_{k+1} - x_k - h/2 (f_k + f_{k+1}) = 0).
//
//   f         WheelDerivative with the slope beta(p_k) under knot k (rotors off)
//   path      |delta - delta_rest(beta(p_k))| <= max_pitch, |s_dot| <= max
//             wheel speed, |psi_dot| <= max yaw rate, |omega_cmd_i| <= servo speed
//             limit (bounds); servo torque |K (omega_cmd_i - alpha_i_dot)| <= tau_max
//             (a constraint, so the model's torque clamp stays inactive);
//             corridor: |n_k . (p_k - a_k)| <= corridor half-width, with a_k, n_k the
//             plan polyline's point and left normal nearest the warm start's knot k
//   boundary  x_0 fixed (at rest); at x_N the axle position is fixed, speed, yaw rate
//             and pitch rate zero and the pitch at rest on the slope, delta_N =
//             delta_rest(beta(p_N)) (balanced)
//   take-off  (end_rotors_vertical) the segment ends where both rotors stand vertical,
//             delta_N + alpha_N,i = A_i (a multiple of 2 pi): the rotor turns with its
//             wheel, so otherwise the onboard transition rolls the robot up to
//             pi r = 0.44 m to bring them vertical before it lifts off. The end point
//             is then free along the last piece of the path, p_N = e + sigma d with
//             sigma in [-(2 pi r - kTakeoffShiftAheadM), kTakeoffShiftAheadM] (mostly
//             back along the path, which the plan has shown to be traversable), and
//             A_i is the multiple that window reaches from the warm start's wheel
//             angle, which counts the distance along the surface (the speed s_dot is
//             along it): n = floor((L_s + 0.05 m) / (2 pi r)) turns.
//   contact   at every knot each wheel's normal force N_i >= N_min and its friction
//             need |(F_t,i, L_i)| <= mu N_i (dynamics::GroundForces at the knot's state,
//             input and ground; src/wheel_contact_rows.h); N_min = wheel_normal_force_margin
//             x M g / 2 (settings.h), mu = wheels.friction_coefficient
//   clearance d(p_k) >= c at the free knots and d((p_k + p_{k+1}) / 2) >= c at the
//             chords' midpoints, d the ground-plane distance to the obstacles beside
//             the path (spec.obstacles), c = the footprint radius +
//             maps.clearance_margin_m (params.h clearance_m, the flight's); at and next
//             to the ends at most the plan end's own distance less 2 cm
//             (src/chord_clearance.h)
//   objective h sum_k' P_wheel(x_k, u_k) + time_weight T + w sum |u_{k+1} - u_k|^2
//
// The slope under each knot is a smooth function of the knot's own axle position p_k,
// beta(p_k) = beta(u_k(p_k)): the ground's gradient along the plan's path as a C2
// profile of the distance u along it (src/ground_profile.h, smoothed over 1 m), u_k
// linear in p_k on the piece of the path the corridor keeps knot k on. Its derivatives
// are in the defects' Jacobian and Hessian and in the pitch limit's.
#pragma once

#include <Eigen/Core>

#include <functional>
#include <memory>
#include <vector>

#include "capsule/dynamics/power.h"
#include "capsule/dynamics/wheel_model.h"
#include "capsule/ocp/obstacles.h"
#include "capsule/ocp/params.h"
#include "capsule/ocp/problem.h"
#include "capsule/ocp/settings.h"
#include "capsule/ocp/solver.h"

namespace capsule::ocp {

namespace internal {
struct WheelGround;
}

// Slope along heading `yaw_rad` at (x, y) in W, uphill positive (rad).
using SlopeFunction = std::function<double(double x_m, double y_m, double yaw_rad)>;

struct WheelKnots {
  double duration_s = 0;
  std::vector<double> t_s;
  std::vector<double> slope_rad;
  std::vector<dynamics::WheelState<double>> x;
  std::vector<dynamics::WheelInput<double>> u;
  // Each wheel's normal force and the friction it needs at the knot (N; the contact
  // rows' forces, src/wheel_contact_rows.h). Filled by WheelProblem::Decode.
  std::vector<dynamics::Vec2<double>> normal_n;
  std::vector<dynamics::Vec2<double>> friction_n;
};

struct WheelSpec {
  std::vector<Eigen::Vector2d> waypoints;   // axle midpoint path (x, y) in W
  double start_yaw_rad = 0;                 // heading at the first knot
  double nominal_duration_s = 0;
  int knots = 0;
  SlopeFunction slope;                      // flat ground when empty
  // The next segment is a take-off: end with both rotors vertical (see above).
  bool end_rotors_vertical = false;
  // What the segment keeps clear of, in the ground plane (ground_obstacles.h; the
  // query's z is 0): none when null or empty.
  const Obstacles* obstacles = nullptr;
};

// How far past the plan's take-off point a take-off stop may be moved (m).
constexpr double kTakeoffShiftAheadM = 0.05;

// Pitch at rest on slope beta: sin(delta + delta_0) = M r sin(beta) / (M_b l).
double RestPitch(const dynamics::WheelParams<double>& p, double slope_rad);

class WheelProblem {
 public:
  WheelProblem(const OcpParams& params, const WheelSpec& spec, const OcpSettings& settings);
  const Problem& problem() const { return problem_; }
  WheelKnots Decode(const Eigen::VectorXd& z) const;
  int knots() const { return knots_; }

 private:
  Problem problem_;
  int knots_;
  std::shared_ptr<const internal::WheelGround> ground_;
  dynamics::WheelParams<double> wheel_params_;
  VariableHandle x_, u_, duration_;
};

// The solver's options for a wheel segment: on sloped ground (spec.slope set) without
// Ipopt's heuristic that accepts a step despite a wrong inertia
// (negative_curvature_tolerance 0): the slope's curvature in the knots' positions makes
// the Hessian indefinite, and with the heuristic the first steps moved knots by
// kilometres and the default mission's climb ended infeasible after 250 iterations.
SolverOptions WheelSolverOptions(const WheelSpec& spec, const SolverOptions& options);

// Builds and solves a wheel segment with WheelSolverOptions.
struct WheelSolution {
  SolveResult solved;
  WheelKnots knots;
  int variables = 0, constraints = 0;
};
WheelSolution SolveWheel(const OcpParams& params, const WheelSpec& spec, const OcpSettings& settings);

// Electrical energy (J) of a wheel segment by the trapezoid rule over the knots.
double WheelEnergy(const OcpParams& params, const WheelKnots& knots);

}  // namespace capsule::ocp
