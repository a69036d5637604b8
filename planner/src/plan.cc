#include "capsule/planner/plan.h"

#include <algorithm>
#include <cmath>

namespace capsule::planner {

SegmentCost PlanSegmentCost(const CostModel& model, const std::vector<formats::PlanSegment>& segments, size_t i) {
  using formats::Mode;
  const formats::PlanSegment& s = segments.at(i);
  SegmentCost c = model.Segment(s.mode, s.waypoints);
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
