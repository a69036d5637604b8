// Pricing a plan (formats/plan.h, the type and its plan.json) with the mission cost
// model: each segment's energy, duration and length are CostModel::Segment of its
// waypoints (PlanSegmentCost), the totals their sums, the objective
// CostModel::Objective of the totals.
//
// The rest-to-rest part of a flight (cost_model.h) is carried by the search on the
// take-off and landing, half each; in a plan it goes to the air segment between them,
// which holds the acceleration and the braking (as the optimizer's air segment does).
// The totals are the same either way.
#pragma once

#include <cstddef>
#include <vector>

#include "capsule/formats/plan.h"
#include "capsule/planner/cost_model.h"

namespace capsule::planner {

// CostModel::Segment of segment i's waypoints, with the rest-to-rest halves moved from
// a take-off and a landing to the air segment next to them.
SegmentCost PlanSegmentCost(const CostModel& model, const std::vector<formats::PlanSegment>& segments, size_t i);

// Builds the segments' figures, the totals and the objective from the waypoints.
void PriceSegments(const CostModel& model, formats::Plan* plan);

// The largest relative disagreement between the segments' stored figures and
// PlanSegmentCost of their waypoints (0 when they agree exactly).
double PricingError(const CostModel& model, const formats::Plan& plan);

}  // namespace capsule::planner
