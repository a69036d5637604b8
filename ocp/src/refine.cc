#include "capsule/ocp/refine.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "capsule/dynamics/centre.h"
#include "capsule/ocp/ground_obstacles.h"
#include "capsule/ocp/wheel_contact.h"
#include "plan_height.h"

namespace capsule::ocp {
namespace {

using dynamics::AerialIndex;
using dynamics::WheelIndex;
using formats::Mode;

std::string ViolationText(const Violation& v) {
  std::ostringstream s;
  s << v.constraint << " (" << v.row.what << ") violated by " << v.amount;
  return s.str();
}

}  // namespace

void CheckRefinable(const formats::Plan& plan, const std::string& origin) {
  const std::string name = origin.empty() ? "plan" : "plan '" + origin + "'";
  if (plan.status != formats::PlanStatus::kSolved) {
    throw PlanInputError(name + ": status is '" + ToString(plan.status) + "', not 'solved'");
  }
  if (plan.segments.empty()) throw PlanInputError(name + ": no segments");
  for (size_t i = 0; i < plan.segments.size(); ++i) {
    if (plan.segments[i].waypoints.size() < 2) {
      throw PlanInputError(name + " segment " + std::to_string(i) + ": 'waypoints' must hold at least two [x, y, z]");
    }
  }
}

namespace {

// R_WB of an aerial state (its quaternion normalised).
dynamics::Mat3<double> AttitudeOf(const dynamics::AerialState<double>& x) {
  return dynamics::RotationFromQuaternion<double>(Eigen::Vector4d(x.segment<4>(AerialIndex::kQuaternion).normalized()));
}

// What one refinement shares across its segments.
struct Refinement {
  const OcpParams& p;
  const formats::Plan& plan;
  const RefineInputs& inputs;
  const OcpSettings& s;
  const Obstacles& obstacles;
};

// What one segment hands the next (the joins of refine.h).
struct Join {
  double clock_s = 0;  // the trajectory clock at the end of the last segment
  double yaw_rad = 0;  // the heading the last segment ended on
  // The state the last flight segment ended in (valid while in the air). A value and a
  // flag rather than std::optional: GCC's -Wmaybe-uninitialized misfires on the optional
  // of a fixed-size Eigen vector.
  dynamics::AerialState<double> last_air = dynamics::AerialState<double>::Zero();
  bool in_air = false;
  std::optional<Eigen::Vector2d> wheel_end;  // where the last wheel segment stopped
};

// A robot that cannot carry its weight fails before any solve, naming the limit.
std::optional<RefineFailure> ThrustFailure(const Refinement& r) {
  const dynamics::AerialParams<double>& aerial = r.p.aerial;
  const double weight_n = aerial.mass_kg * aerial.gravity_mps2;
  const double max_total_n = 2 * aerial.rotor.max_thrust_n * dynamics::VoltageScale(aerial.rotor, r.p.nominal_voltage_v);
  for (size_t i = 0; i < r.plan.segments.size(); ++i) {
    if (!IsFlight(r.plan.segments[i].mode) || weight_n <= max_total_n) continue;
    std::ostringstream m;
    m << "segment " << i << " (" << ToString(r.plan.segments[i].mode) << "): the robot weighs " << weight_n
      << " N and both rotors give at most " << max_total_n << " N (rotors.max_thrust_n = " << aerial.rotor.max_thrust_n
      << " N a rotor): it cannot fly";
    return RefineFailure{static_cast<int>(i), r.plan.segments[i].mode, SolveStatus::kInfeasible, "rotors.max_thrust_n",
                         std::nullopt, m.str()};
  }
  return std::nullopt;
}

// The heading of the first segment's straight line (0 when it has no extent in the plane).
double StartYaw(const formats::Plan& plan) {
  const auto& w = plan.segments.front().waypoints;
  const Eigen::Vector3d d = w.back() - w.front();
  return d.head<2>().norm() > 1e-6 ? std::atan2(d[1], d[0]) : 0.0;
}

// The slope along a heading under (x, y): the gradient of the ground surface nearest the
// plan path's height there.
SlopeFunction GroundSlope(const maps::GroundModel& g, const std::vector<Eigen::Vector3d>& waypoints, double wheel_radius_m) {
  const std::vector<Eigen::Vector3d> pts = waypoints;
  const double r = wheel_radius_m;
  return [&g, pts, r](double x, double y, double heading) {
    const double z = PlanHeightAt(pts, x, y) - r;
    double best = 1e300, slope = 0;
    for (const maps::SurfaceId id : g.SurfacesAt(x, y)) {
      const maps::Surface& sf = g.surface(id);
      if (std::abs(sf.height_m - z) < best) {
        best = std::abs(sf.height_m - z);
        slope = std::atan(sf.gradient_x * std::cos(heading) + sf.gradient_y * std::sin(heading));
      }
    }
    return slope;
  };
}

// Why a wheel segment failed when the ground's contact is the cause: the same segment
// solved without the contact rows, and the contact limit its motion breaks most (none
// when that solve fails too, or keeps them all).
std::optional<ContactShortfall> ContactCause(const Refinement& r, const WheelSpec& spec) {
  if (!r.s.wheel_contact_limits) return std::nullopt;
  OcpSettings without = r.s;
  without.wheel_contact_limits = false;
  const WheelSolution ws = SolveWheel(r.p, spec, without);
  if (!Succeeded(ws.solved.status) || ws.solved.worst) return std::nullopt;
  return WorstContactShortfall(r.p, r.s, ws.knots, 10 * r.s.solver.constraint_tolerance);
}

// Segment i on the wheels, from the heading the last segment ended on; a failed solve's
// contact cause in *contact.
SolveResult RefineWheel(const Refinement& r, size_t i, Join* join, RefinedSegment* seg,
                        std::optional<ContactShortfall>* contact) {
  const formats::PlanSegment& in = r.plan.segments[i];
  join->in_air = false;
  WheelSpec spec;
  for (const auto& p : in.waypoints) spec.waypoints.emplace_back(p[0], p[1]);
  spec.start_yaw_rad = join->yaw_rad;
  // The warm start rolls the whole polyline at the plan's mean speed, at most the warm
  // start's (settings.h). Before a take-off
  // the plan's figures are the roll up to the take-off stop (planner/plan.h), shorter
  // than the polyline: its duration over its length is the speed, not its duration.
  const double length = formats::PolylineLength(in.waypoints);
  const double plan_length = in.length_m > 0 ? in.length_m : length;
  const double plan_speed_mps = in.duration_s > 0 && plan_length > 0 ? plan_length / in.duration_s : r.p.wheel_speed_mps;
  spec.nominal_duration_s =
      std::max({1.0, length / plan_speed_mps, length / r.p.wheel_speed_mps, length / r.s.wheel_warm_start_speed_mps});
  spec.knots = WheelKnotCount(r.s, spec.nominal_duration_s, length);
  spec.end_rotors_vertical = i + 1 < r.plan.segments.size() && r.plan.segments[i + 1].mode == Mode::kTakeoff;
  if (r.inputs.ground) spec.slope = GroundSlope(*r.inputs.ground, in.waypoints, r.p.wheel.wheel_radius_m);
  // The obstacles beside the path, as far as a knot reaches: the corridor, and the
  // take-off stop's window back along the last piece.
  std::optional<GroundObstacles> beside;
  if (r.inputs.field) {
    const double reach_m = r.p.corridor_half_width_m + 2 * M_PI * r.p.wheel.wheel_radius_m + 0.1;
    beside.emplace(*r.inputs.field, in.waypoints, BodyBandOf(r.p), reach_m);
    spec.obstacles = &*beside;
  }
  WheelSolution ws = SolveWheel(r.p, spec, r.s);
  const SolveResult solved = std::move(ws.solved);
  if (!Succeeded(solved.status) || solved.worst) *contact = ContactCause(r, spec);
  seg->variables = ws.variables;
  seg->constraints = ws.constraints;
  seg->wheel = std::move(ws.knots);
  seg->duration_s = seg->wheel->duration_s;
  seg->predicted_energy_j = WheelEnergy(r.p, *seg->wheel);
  join->yaw_rad = seg->wheel->x.back()[WheelIndex::kYaw];
  join->wheel_end = Eigen::Vector2d(seg->wheel->x.back()[WheelIndex::kX], seg->wheel->x.back()[WheelIndex::kY]);
  return solved;
}

// The flight problem of segment i: from where the last one ended (on the ground: at rest
// where the wheels stopped), through the plan's waypoints as COM positions.
FlightSpec FlightSpecOf(const Refinement& r, size_t i, Join* join) {
  const formats::PlanSegment& in = r.plan.segments[i];
  FlightSpec spec;
  if (!join->in_air) {
    dynamics::AerialState<double> x0 = dynamics::HoverState(r.p.aerial, Eigen::Vector3d::Zero(), join->yaw_rad);
    // Where the wheels stopped (a take-off stop may lie a little before the plan's point).
    Eigen::Vector3d centre = in.waypoints.front();
    if (join->wheel_end) centre.head<2>() = *join->wheel_end;
    x0.segment<3>(AerialIndex::kPosition) = dynamics::ComFromCentre(r.p.aerial, centre, AttitudeOf(x0));
    join->last_air = x0;
    join->in_air = true;
  }
  spec.start = join->last_air;
  // The plan's waypoints name the centre: the COM path is theirs at the level attitude.
  const dynamics::Mat3<double> level =
      dynamics::RotationFromQuaternion<double>(dynamics::QuaternionFromYawPitchRoll(join->yaw_rad, 0, 0).normalized());
  spec.waypoints.push_back(spec.start.segment<3>(AerialIndex::kPosition));
  // A take-off climbs from where the wheels stopped: its path moves with the stop.
  Eigen::Vector3d shift = Eigen::Vector3d::Zero();
  if (in.mode == Mode::kTakeoff && join->wheel_end) shift.head<2>() = *join->wheel_end - in.waypoints.front().head<2>();
  for (size_t w = 1; w < in.waypoints.size(); ++w) {
    spec.waypoints.push_back(dynamics::ComFromCentre(r.p.aerial, in.waypoints[w], level) + shift);
  }
  const double length = (in.waypoints.back() - in.waypoints.front()).norm();
  const double speed = in.mode == Mode::kAir ? r.p.air_speed_mps : 0.4;
  spec.nominal_duration_s = std::max(1.5, length / speed);
  spec.knots = FlightKnotCount(r.s, spec.nominal_duration_s);
  spec.clearance_from_plan = in.mode != Mode::kAir;
  spec.end_level = i + 1 < r.plan.segments.size() && r.plan.segments[i + 1].mode == Mode::kLanding;
  if (in.mode == Mode::kLanding) {
    spec.end_vz_min_mps = -r.p.landing_descent_mps;
    spec.max_descent_mps = r.p.landing_descent_mps;  // the onboard landing law's descent
    spec.max_ascent_mps = 0.1;
  }
  if (in.mode == Mode::kTakeoff) spec.max_ascent_mps = r.s.max_takeoff_climb_mps;
  return spec;
}

// Segment i in the air (take-off, air, landing); a take-off first holds for the onboard
// transition and spin-up.
SolveResult RefineFlight(const Refinement& r, size_t i, Join* join, RefinedSegment* seg) {
  const formats::PlanSegment& in = r.plan.segments[i];
  const FlightSpec spec = FlightSpecOf(r, i, join);
  if (in.mode == Mode::kTakeoff) {
    seg->hold_s = r.p.takeoff_align_s + r.p.takeoff_spinup_s;
  }
  const FlightProblem fp(r.p, spec, r.s, r.obstacles);
  const SolveResult solved = Solve(fp.problem(), r.s.solver);
  seg->variables = fp.problem().num_variables();
  seg->constraints = fp.problem().num_constraints();
  seg->flight = fp.Decode(solved.z);
  seg->duration_s = seg->flight->duration_s;
  const dynamics::AerialParams<double>& aerial = r.p.aerial;
  const double hover_w =
      dynamics::AerialElectricalPower(aerial, r.p.power, dynamics::HoverState(aerial, Eigen::Vector3d::Zero()));
  seg->predicted_energy_j =
      FlightEnergy(r.p, *seg->flight) +
      (seg->hold_s > 0 ? r.p.takeoff_align_s * r.p.power.IdlePower() + r.p.takeoff_spinup_s * hover_w : 0.0);
  join->last_air = seg->flight->x.back();
  join->yaw_rad = dynamics::YawPitchRollFromQuaternion(join->last_air.segment<4>(AerialIndex::kQuaternion))[0];
  if (in.mode == Mode::kLanding) join->in_air = false;
  return solved;
}

// The failure of a segment whose solve did not succeed or left a constraint violated;
// a wheel segment's contact cause, when there is one, is its binding limit.
RefineFailure FailureOf(const RefinedSegment& seg, const SolveResult& solved,
                        const std::optional<ContactShortfall>& contact) {
  RefineFailure f;
  f.segment = seg.index;
  f.mode = seg.mode;
  f.status = Succeeded(solved.status) ? SolveStatus::kFailed : solved.status;
  std::ostringstream m;
  m << "segment " << seg.index << " (" << ToString(seg.mode) << "): " << ToString(f.status) << " after "
    << solved.iterations << " iterations";
  if (contact) {
    f.limit = contact->limit();
    f.t_s = seg.t0_s + contact->t_s;
    m << "; binding limit: " << contact->Describe(seg.t0_s) << " (the segment solved without the contact limits)";
  } else if (solved.worst) {
    f.limit = solved.worst->constraint + " (" + solved.worst->row.what + ")";
    if (solved.worst->row.knot) {
      const std::vector<double>& t = seg.flight ? seg.flight->t_s : seg.wheel->t_s;
      f.t_s = seg.t0_s + t.at(*solved.worst->row.knot);
    }
    m << "; worst violated: " << ViolationText(*solved.worst);
    if (f.t_s) m << " at t = " << *f.t_s << " s";
  }
  f.message = m.str();
  return f;
}

}  // namespace

RefineResult RefinePlan(const OcpParams& p, const formats::Plan& plan, const RefineInputs& inputs,
                        const OcpSettings& s, const RefineProgress& progress) {
  CheckRefinable(plan, "");
  const NoObstacles open_air;
  std::optional<MapObstacles> map_obstacles;
  if (inputs.field) map_obstacles.emplace(*inputs.field);
  const Obstacles& obstacles = map_obstacles ? static_cast<const Obstacles&>(*map_obstacles) : open_air;
  const Refinement r{p, plan, inputs, s, obstacles};
  RefineResult result;
  result.failure = ThrustFailure(r);
  if (result.failure) return result;
  Trajectory& traj = result.trajectory;
  Join join;
  join.yaw_rad = StartYaw(plan);
  for (size_t i = 0; i < plan.segments.size(); ++i) {
    RefinedSegment seg;
    seg.index = static_cast<int>(i);
    seg.mode = plan.segments[i].mode;
    seg.plan_waypoints = plan.segments[i].waypoints;
    std::optional<ContactShortfall> contact;
    const SolveResult solved =
        seg.mode == Mode::kWheel ? RefineWheel(r, i, &join, &seg, &contact) : RefineFlight(r, i, &join, &seg);
    seg.t0_s = join.clock_s + seg.hold_s;
    seg.status = solved.status;
    seg.iterations = solved.iterations;
    seg.solve_time_s = solved.solve_time_s;
    join.clock_s = seg.t0_s + seg.duration_s;
    if (progress) progress(seg);
    if (!Succeeded(solved.status) || solved.worst) {
      result.failure = FailureOf(seg, solved, contact);
      traj.segments.push_back(std::move(seg));
      return result;
    }
    traj.predicted_energy_j += seg.predicted_energy_j;
    traj.segments.push_back(std::move(seg));
  }
  traj.duration_s = join.clock_s;
  return result;
}

RefineResult RefinePlan(const robot::Robot& robot, const formats::Plan& plan, const RefineInputs& inputs,
                        const OcpSettings& settings, const RefineProgress& progress) {
  return RefinePlan(OcpParamsFromRobot(robot), plan, inputs, settings, progress);
}

}  // namespace capsule::ocp
