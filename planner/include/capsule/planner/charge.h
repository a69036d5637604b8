// The battery's state of charge along a plan (dynamics/battery.h): from a full battery,
// each segment drawn at its mean power (energy_j / duration_s, the cost model's) for its
// duration. A plan fits the battery when the charge at the goal stays above the reserve
// (battery.reserve_fraction of the capacity); otherwise the charge reaches the reserve in
// some segment, at the fraction of its duration where the linear interpolation of the
// charge crosses it, and the plan is short of the open-circuit energy between the reserve
// and the charge it would end with.
#pragma once

#include <Eigen/Core>

#include <cstddef>
#include <optional>
#include <vector>

#include "capsule/formats/plan.h"
#include "capsule/robot/robot.h"

namespace capsule::planner {

// Where the charge reaches the reserve.
struct ReserveReached {
  std::size_t segment = 0;                          // index of the segment
  Eigen::Vector3d p_W = Eigen::Vector3d::Zero();    // about where on its waypoints [m]
  double time_s = 0;                                // time into the plan [s]
};

struct PlanCharge {
  double capacity_energy_j = 0;             // the full battery's energy at open circuit
  double usable_energy_j = 0;               // down to the reserve
  double reserve_fraction = 0;
  std::vector<double> state_of_charge_end;  // per segment: charge / capacity at its end
  double missing_energy_j = 0;              // > 0 when the plan does not fit
  std::optional<ReserveReached> reserve_reached;
};

PlanCharge ChargeAlongPlan(const robot::Battery& battery, const std::vector<formats::PlanSegment>& segments);

}  // namespace capsule::planner
