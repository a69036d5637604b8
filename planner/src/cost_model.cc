#include "capsule/planner/cost_model.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "capsule/dynamics/flight_power.h"

namespace capsule::planner {

using formats::Mode;

FlightFigures FlightFiguresOf(const robot::Robot& robot) {
  const robot::Planning& p = robot.planning;
  if (!(p.max_air_speed_mps > 0) || !(p.max_climb_mps > 0) || !(p.takeoff_climb_mps > 0) || !(p.air_power_factor > 0)) {
    throw std::invalid_argument(
        "planning.max_air_speed_mps, max_climb_mps, takeoff_climb_mps and air_power_factor must be > 0");
  }
  const dynamics::FlightPower power(robot);
  const double f = p.air_power_factor;
  const double weight_n = robot.body.mass_kg * robot::kGravity;
  FlightFigures x;
  x.hover_power_w = f * power.Hover();
  x.cruise_speed_mps = power.CruiseSpeed(p.max_air_speed_mps);
  x.cruise_power_w = f * power.Level(x.cruise_speed_mps);
  x.cruise_j_per_m = x.cruise_power_w / x.cruise_speed_mps;
  x.takeoff_climb_mps = p.takeoff_climb_mps;
  x.max_climb_mps = p.max_climb_mps;
  x.climb_efficiency = weight_n * x.takeoff_climb_mps / (f * (power.Vertical(x.takeoff_climb_mps) - power.Hover()));
  x.landing_descent_mps = robot.control.mode.landing_descent_mps;
  x.landing_power_w = f * power.Vertical(-x.landing_descent_mps);
  x.accel_mps2 = robot::kGravity * std::tan(robot.control.aerial.max_tilt_deg * M_PI / 180);
  x.accel_power_w = f * power.Accelerating(x.accel_mps2);
  x.idle_power_w = power.idle_w();
  x.rest_to_rest_s = x.cruise_speed_mps / x.accel_mps2;
  x.rest_to_rest_j = x.rest_to_rest_s * (2 * x.accel_power_w - x.cruise_power_w);
  return x;
}

CostModel::CostModel(const robot::Robot& robot)
    : p_(robot.planning),
      f_(FlightFiguresOf(robot)),
      mass_kg_(robot.body.mass_kg),
      wheel_radius_m_(robot.geometry.wheel_radius_m),
      battery_(robot.battery) {
  if (!(p_.wheel_speed_mps > 0)) throw std::invalid_argument("planning.wheel_speed_mps must be > 0");
  if (!(p_.wheel_climb_efficiency > 0)) throw std::invalid_argument("planning.wheel_climb_efficiency must be > 0");
  if (p_.wheel_power_w < 0 || p_.time_weight_j_per_s < 0 || p_.takeoff_align_s < 0 || p_.takeoff_spinup_s < 0) {
    throw std::invalid_argument("planning powers, durations and time_weight_j_per_s must be >= 0");
  }
}

SegmentCost CostModel::Piece(Mode mode, const Eigen::Vector3d& a, const Eigen::Vector3d& b) const {
  SegmentCost c;
  c.length_m = (b - a).norm();
  const double rise = b.z() - a.z();
  const double climb = std::max(rise, 0.0);
  const double weight_n = mass_kg_ * robot::kGravity;
  if (mode == Mode::kWheel) {
    c.duration_s = c.length_m / p_.wheel_speed_mps;
    c.energy_j = c.length_m * p_.wheel_power_w / p_.wheel_speed_mps + weight_n * climb / p_.wheel_climb_efficiency;
    return c;
  }
  const double up_mps = mode == Mode::kTakeoff ? f_.takeoff_climb_mps : f_.max_climb_mps;
  const double down_mps = mode == Mode::kLanding ? f_.landing_descent_mps : f_.max_climb_mps;
  c.duration_s = std::max({c.length_m / f_.cruise_speed_mps, climb / up_mps, std::max(-rise, 0.0) / down_mps});
  const double power_w = mode == Mode::kLanding ? f_.landing_power_w : f_.cruise_power_w;
  c.energy_j = power_w * c.duration_s + weight_n * climb / f_.climb_efficiency;
  return c;
}

SegmentCost CostModel::Fixed(Mode mode) const {
  SegmentCost c;
  if (mode != Mode::kTakeoff && mode != Mode::kLanding) return c;
  c.duration_s = f_.rest_to_rest_s / 2;
  c.energy_j = f_.rest_to_rest_j / 2;
  if (mode == Mode::kTakeoff) {
    c.duration_s += p_.takeoff_align_s + p_.takeoff_spinup_s;
    c.energy_j += p_.takeoff_align_s * f_.idle_power_w + p_.takeoff_spinup_s * f_.hover_power_w;
  }
  return c;
}

SegmentCost CostModel::Segment(Mode mode, const std::vector<Eigen::Vector3d>& waypoints) const {
  SegmentCost total = Fixed(mode);
  for (std::size_t k = 1; k < waypoints.size(); ++k) {
    const SegmentCost c = Piece(mode, waypoints[k - 1], waypoints[k]);
    total.energy_j += c.energy_j;
    total.duration_s += c.duration_s;
    total.length_m += c.length_m;
  }
  return total;
}

double CostModel::ObjectivePerMetre(Mode mode) const {
  if (mode == Mode::kWheel) return (p_.wheel_power_w + p_.time_weight_j_per_s) / p_.wheel_speed_mps;
  return (std::min(f_.cruise_power_w, f_.landing_power_w) + p_.time_weight_j_per_s) / f_.cruise_speed_mps;
}

double CostModel::MaxClimbEfficiency() const { return std::max(p_.wheel_climb_efficiency, f_.climb_efficiency); }

double CostModel::NoiseAt1m(Mode mode) const {
  return mode == Mode::kWheel ? p_.wheel_noise_db_at_1m : p_.air_noise_db_at_1m;
}

double CostModel::MinDistance(Mode mode, const QuietZone& zone) const {
  return std::pow(10.0, (NoiseAt1m(mode) - zone.limit_db) / 20.0);
}

bool CostModel::Quiet(Mode mode, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                      const std::vector<QuietZone>& zones) const {
  for (const QuietZone& z : zones) {
    if (PointSegmentDistance(z.p_W, a, b) < MinDistance(mode, z)) return false;
  }
  return true;
}

double PointSegmentDistance(const Eigen::Vector3d& q, const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  const Eigen::Vector3d ab = b - a;
  const double len2 = ab.squaredNorm();
  const double t = len2 > 0 ? std::clamp((q - a).dot(ab) / len2, 0.0, 1.0) : 0.0;
  return (a + t * ab - q).norm();
}

}  // namespace capsule::planner
