#include "capsule/planner/plan.h"

#include <algorithm>
#include <cmath>
#include <optional>

#include "capsule/planner/charge.h"

namespace capsule::planner {

using formats::Mode;

namespace {

// The distance rolled is summed over chords of at most this much horizontal arc, so a
// voxel staircase's steps count by their net rise (the optimizer rolls on the ground's
// plane-fit slopes, not on the steps) and a path that zig-zags from cell to cell counts
// as the smoother line the optimizer rolls within its corridor.
constexpr double kSurfaceChordM = 0.5;

// The horizontal arc length at each waypoint.
std::vector<double> HorizontalArc(const std::vector<Eigen::Vector3d>& w) {
  std::vector<double> arc{0.0};
  for (size_t k = 1; k < w.size(); ++k) arc.push_back(arc.back() + (w[k] - w[k - 1]).head<2>().norm());
  return arc;
}

// The polyline's point at horizontal arc s; past the end, along the last horizontal
// direction.
Eigen::Vector3d PointAtArc(const std::vector<Eigen::Vector3d>& w, const std::vector<double>& arc, double s) {
  for (size_t k = 1; k < w.size(); ++k) {
    const double piece = arc[k] - arc[k - 1];
    if (s <= arc[k] && piece > 0) return w[k - 1] + std::max(0.0, (s - arc[k - 1]) / piece) * (w[k] - w[k - 1]);
  }
  Eigen::Vector3d dir(1, 0, 0);
  for (size_t k = w.size() - 1; k >= 1; --k) {
    const Eigen::Vector2d d = (w[k] - w[k - 1]).head<2>();
    if (d.norm() > 1e-9) {
      dir << d.normalized(), 0;
      break;
    }
  }
  return w.back() + (s - arc.back()) * dir;
}

// The take-off stop before take-off segment t, when a wheel segment precedes it.
std::optional<TakeoffStop> StopBefore(const CostModel& model, const std::vector<formats::PlanSegment>& segments,
                                      size_t t) {
  if (t == 0 || t >= segments.size() || segments[t].mode != Mode::kTakeoff || segments[t - 1].mode != Mode::kWheel) {
    return std::nullopt;
  }
  // A roll shorter than a turn stops where it began (no whole turn fits): the optimizer
  // takes off there, so the take-off rises at the roll's start and the flight is longer.
  return TakeoffStopOf(segments[t - 1].waypoints, model.wheel_radius_m());
}

// Segment i's waypoints as flown (plan.h, the take-off stop).
std::vector<Eigen::Vector3d> FlownWaypoints(const CostModel& model, const std::vector<formats::PlanSegment>& segments,
                                            size_t i) {
  const formats::PlanSegment& s = segments.at(i);
  if (s.mode == Mode::kWheel) {
    const std::optional<TakeoffStop> stop = StopBefore(model, segments, i + 1);
    return stop ? stop->wheel_waypoints : s.waypoints;
  }
  std::vector<Eigen::Vector3d> w = s.waypoints;
  if (s.mode == Mode::kTakeoff) {
    if (const std::optional<TakeoffStop> stop = StopBefore(model, segments, i)) {
      for (auto& p : w) p += stop->shift_W;
    }
  } else if (i > 0 && !w.empty()) {
    if (const std::optional<TakeoffStop> stop = StopBefore(model, segments, i - 1)) w.front() += stop->shift_W;
  }
  return w;
}

}  // namespace

TakeoffStop TakeoffStopOf(const std::vector<Eigen::Vector3d>& w, double wheel_radius_m) {
  TakeoffStop stop;
  if (w.empty()) return stop;
  const std::vector<double> arc = HorizontalArc(w);
  const double turn_m = 2 * M_PI * wheel_radius_m;
  double whole_surface_m = 0;
  for (double s0 = 0; s0 < arc.back(); s0 += kSurfaceChordM) {
    whole_surface_m += (PointAtArc(w, arc, std::min(s0 + kSurfaceChordM, arc.back())) - PointAtArc(w, arc, s0)).norm();
  }
  stop.turns = static_cast<int>(std::floor((whole_surface_m + kTakeoffStopAheadM) / turn_m));
  const double rolled_m = stop.turns * turn_m;
  // Walk the surface in chords until the wheels have rolled their n turns.
  double surface_m = 0, stop_arc = -1;
  for (double s0 = 0; s0 < arc.back() && stop_arc < 0; s0 += kSurfaceChordM) {
    const double s1 = std::min(s0 + kSurfaceChordM, arc.back());
    const double chord = (PointAtArc(w, arc, s1) - PointAtArc(w, arc, s0)).norm();
    if (surface_m + chord >= rolled_m) stop_arc = s0 + (chord > 0 ? (rolled_m - surface_m) / chord : 0.0) * (s1 - s0);
    surface_m += chord;
  }
  if (stop_arc < 0) stop_arc = arc.back() + (rolled_m - surface_m);  // at most the window's 5 cm ahead, on the flat
  const Eigen::Vector3d at = PointAtArc(w, arc, stop_arc);
  for (size_t k = 0; k < w.size() && arc[k] < stop_arc; ++k) stop.wheel_waypoints.push_back(w[k]);
  if (stop.wheel_waypoints.empty() || (at - stop.wheel_waypoints.back()).norm() > 1e-12) stop.wheel_waypoints.push_back(at);
  stop.shift_W << (at - w.back()).head<2>(), 0;
  return stop;
}

double TakeoffStopObjective(const CostModel& model, const std::vector<formats::PlanSegment>& segments) {
  double extra = 0;
  for (size_t i = 0; i < segments.size(); ++i) {
    extra += model.Objective(PlanSegmentCost(model, segments, i)) -
             model.Objective(model.Segment(segments[i].mode, segments[i].waypoints));
  }
  return extra;
}

SegmentCost PlanSegmentCost(const CostModel& model, const std::vector<formats::PlanSegment>& segments, size_t i) {
  const formats::PlanSegment& s = segments.at(i);
  SegmentCost c = model.Segment(s.mode, FlownWaypoints(model, segments, i));
  const double half_s = model.flight().rest_to_rest_s / 2, half_j = model.flight().rest_to_rest_j / 2;
  auto move = [&](double sign) {
    c.duration_s += sign * half_s;
    c.energy_j += sign * half_j;
  };
  if (s.mode == Mode::kTakeoff && i + 1 < segments.size() && segments[i + 1].mode == Mode::kAir) move(-1);
  if (s.mode == Mode::kLanding && i > 0 && segments[i - 1].mode == Mode::kAir) move(-1);
  if (s.mode == Mode::kAir) {
    if (i > 0 && segments[i - 1].mode == Mode::kTakeoff) move(+1);
    if (i + 1 < segments.size() && segments[i + 1].mode == Mode::kLanding) move(+1);
  }
  return c;
}

void PriceSegments(const CostModel& model, formats::Plan* plan) {
  SegmentCost total;
  for (size_t i = 0; i < plan->segments.size(); ++i) {
    formats::PlanSegment& s = plan->segments[i];
    const SegmentCost c = PlanSegmentCost(model, plan->segments, i);
    s.energy_j = c.energy_j;
    s.duration_s = c.duration_s;
    s.length_m = c.length_m;
    total.energy_j += c.energy_j;
    total.duration_s += c.duration_s;
    total.length_m += c.length_m;
  }
  plan->total = {total.energy_j, total.duration_s, total.length_m};
  plan->objective = model.Objective(total);
  const PlanCharge charge = ChargeAlongPlan(model.battery(), plan->segments);
  for (size_t i = 0; i < plan->segments.size(); ++i) plan->segments[i].state_of_charge_end = charge.state_of_charge_end[i];
  plan->battery = formats::PlanBattery{charge.capacity_energy_j, charge.usable_energy_j, charge.reserve_fraction,
                                       charge.state_of_charge_end.empty() ? 1.0 : charge.state_of_charge_end.back(),
                                       charge.missing_energy_j};
}

double PricingError(const CostModel& model, const formats::Plan& plan) {
  double worst = 0;
  auto rel = [](double a, double b) { return std::abs(a - b) / std::max(1.0, std::abs(b)); };
  for (size_t i = 0; i < plan.segments.size(); ++i) {
    const formats::PlanSegment& s = plan.segments[i];
    const SegmentCost c = PlanSegmentCost(model, plan.segments, i);
    worst = std::max({worst, rel(s.energy_j, c.energy_j), rel(s.duration_s, c.duration_s), rel(s.length_m, c.length_m)});
  }
  return worst;
}

}  // namespace capsule::planner
