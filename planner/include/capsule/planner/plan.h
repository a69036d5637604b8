// Pricing a plan (formats/plan.h, the type and its plan.json) with the mission cost
// model: each segment's energy, duration and length are CostModel::Segment of its
// waypoints (PlanSegmentCost), the totals their sums, the objective
// CostModel::Objective of the totals.
//
// The rest-to-rest part of a flight (cost_model.h) is carried by the search on the
// take-off and landing, half each; in a plan it goes to the air segment between them,
// which holds the acceleration and the braking (as the optimizer's air segment does).
// The totals are the same either way.
//
// The take-off stop: the rotors turn with the wheels (their tilt servos are the wheel
// drives), so the wheels stop for a take-off where both rotors stand vertical, a whole
// number of wheel turns from where the wheel segment began (the rotors stand vertical at
// the mission's start and after a landing). The optimizer (ocp/wheel.h) counts the
// turns as n = floor((L_s + 0.05 m) / (2 pi r)) from the segment's length along the
// surface L_s and rolls n turns, so the stop lies up to a turn before the planned
// take-off point; the take-off rises from the stop and the next flight segment flies
// from above it. The plan measures L_s over chords of the waypoints (plan.cc). A plan prices what is flown: the wheel
// segment up to the stop, the take-off and the next segment's first waypoint moved by
// the stop's shift. The search cannot know the wheels' angle (it depends on the whole
// run), so it leaves the stop out; TakeoffStopObjective is what the plan adds.
#pragma once

#include <cstddef>
#include <vector>

#include "capsule/formats/plan.h"
#include "capsule/planner/cost_model.h"

namespace capsule::planner {

// Where the wheels stop before a take-off (header).
struct TakeoffStop {
  std::vector<Eigen::Vector3d> wheel_waypoints;  // the wheel segment up to the stop, p_WA [m]
  Eigen::Vector3d shift_W = Eigen::Vector3d::Zero();  // stop - planned take-off point, horizontal [m]
  int turns = 0;                                  // n, wheel turns from the segment's start
};

// The optimizer's stop window ahead of the planned point (ocp/wheel.h, kTakeoffShiftAheadM).
constexpr double kTakeoffStopAheadM = 0.05;

// The stop of a wheel segment through `wheel_waypoints` (>= 1) followed by a take-off,
// for wheels of radius `wheel_radius_m`.
TakeoffStop TakeoffStopOf(const std::vector<Eigen::Vector3d>& wheel_waypoints, double wheel_radius_m);

// The plan's objective minus the search's for the same waypoints: what the take-off
// stops add (0 for a plan without a take-off after a wheel segment).
double TakeoffStopObjective(const CostModel& model, const std::vector<formats::PlanSegment>& segments);

// CostModel::Segment of segment i's waypoints as flown (the take-off stop, header), with
// the rest-to-rest halves moved from a take-off and a landing to the air segment next
// to them.
SegmentCost PlanSegmentCost(const CostModel& model, const std::vector<formats::PlanSegment>& segments, size_t i);

// Builds the segments' figures, the totals and the objective from the waypoints, and the
// state of charge along the plan (charge.h, the cost model's battery).
void PriceSegments(const CostModel& model, formats::Plan* plan);

// The largest relative disagreement between the segments' stored figures and
// PlanSegmentCost of their waypoints (0 when they agree exactly).
double PricingError(const CostModel& model, const formats::Plan& plan);

}  // namespace capsule::planner
