#include "capsule/dynamics/flight_power.h"

#include <cmath>
#include <stdexcept>

#include "capsule/dynamics/golden_section.h"

namespace capsule::dynamics {

FlightPower::FlightPower(const robot::Robot& robot)
    : FlightPower(AerialParamsFromRobot(robot), PowerParamsFromRobot(robot)) {}

FlightPower::FlightPower(const AerialParams<double>& aerial, const PowerParams<double>& power)
    : aerial_(aerial), power_(power) {}

double FlightPower::Steady(const Eigen::Vector3d& v_W) const {
  const Eigen::Vector3d force_W =
      aerial_.mass_kg * aerial_.gravity_mps2 * Eigen::Vector3d::UnitZ() + aerial_.linear_drag_n_s_m * v_W;
  const double thrust_n = force_W.norm();
  const double inflow_mps = v_W.dot(force_W) / thrust_n;
  return power_.IdlePower() + 2 * RotorElectricalPower(aerial_.rotor, thrust_n / 2, inflow_mps);
}

double FlightPower::Accelerating(double accel_mps2) const {
  const double g = aerial_.gravity_mps2;
  const double thrust_n = aerial_.mass_kg * std::sqrt(g * g + accel_mps2 * accel_mps2);
  return power_.IdlePower() + 2 * RotorElectricalPower(aerial_.rotor, thrust_n / 2, 0.0);
}

double FlightPower::CruiseSpeed(double max_speed_mps) const {
  if (!(max_speed_mps > 0)) throw std::invalid_argument("FlightPower::CruiseSpeed: the speed limit must be > 0");
  // P_level(v) / v is unimodal on (0, inf) (header): golden-section search on
  // [v_max / 1000, v_max] to 1e-9 v_max.
  auto per_metre = [&](double v) { return Level(v) / v; };
  GoldenSectionRule rule;
  rule.min_width = 1e-9 * max_speed_mps;
  rule.tie_keeps_lower = true;
  const double best = GoldenSection(per_metre, max_speed_mps / 1000, max_speed_mps, rule).Middle();
  // The end point itself when the minimum lies at or beyond the limit.
  return per_metre(max_speed_mps) <= per_metre(best) ? max_speed_mps : best;
}

}  // namespace capsule::dynamics
