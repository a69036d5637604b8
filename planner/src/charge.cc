#include "capsule/planner/charge.h"

#include "capsule/dynamics/battery.h"

namespace capsule::planner {

namespace {

// The point at `fraction` of the length along `w`.
Eigen::Vector3d PointAlong(const std::vector<Eigen::Vector3d>& w, double fraction) {
  double left = fraction * formats::PolylineLength(w);
  for (std::size_t k = 1; k < w.size(); ++k) {
    const double piece = (w[k] - w[k - 1]).norm();
    if (left <= piece && piece > 0) return w[k - 1] + (left / piece) * (w[k] - w[k - 1]);
    left -= piece;
  }
  return w.empty() ? Eigen::Vector3d::Zero() : w.back();
}

}  // namespace

PlanCharge ChargeAlongPlan(const robot::Battery& b, const std::vector<formats::PlanSegment>& segments) {
  PlanCharge c;
  c.capacity_energy_j = dynamics::EnergyBetweenJ(b, 0, b.capacity_ah);
  c.usable_energy_j = dynamics::UsableEnergyJ(b);
  c.reserve_fraction = b.reserve_fraction;
  const double reserve_ah = dynamics::ReserveChargeAh(b);
  double q = b.capacity_ah, t = 0;
  for (std::size_t i = 0; i < segments.size(); ++i) {
    const formats::PlanSegment& s = segments[i];
    const double power_w = s.duration_s > 0 ? s.energy_j / s.duration_s : 0.0;
    const double after = dynamics::ChargeAfter(b, q, power_w, s.duration_s);
    if (!c.reserve_reached && after < reserve_ah) {
      const double f = q > after ? (q - reserve_ah) / (q - after) : 0.0;
      c.reserve_reached = ReserveReached{i, PointAlong(s.waypoints, f), t + f * s.duration_s};
    }
    q = after;
    t += s.duration_s;
    c.state_of_charge_end.push_back(q / b.capacity_ah);
  }
  if (q < reserve_ah) c.missing_energy_j = dynamics::EnergyBetweenJ(b, q, reserve_ah);
  return c;
}

}  // namespace capsule::planner
