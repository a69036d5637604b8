#include "capsule/ocp/settings.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace capsule::ocp {

OcpSettings SettingsFromRobot(const robot::Robot& r) {
  OcpSettings s;
  s.time_weight_j_per_s = r.planning.time_weight_j_per_s;
  s.max_air_speed_mps = r.planning.max_air_speed_mps;
  s.max_climb_mps = r.planning.max_climb_mps;
  s.max_takeoff_climb_mps = r.planning.takeoff_climb_mps;
  // The speed the planner prices rolling at is the energy-optimal one, the limit
  // (docs/ocp.md, "Wheel speed"); the servos cannot turn the wheels faster than their
  // no-load speed.
  const double wheel_top_mps = r.servos.speed_limit_rad_s * r.geometry.wheel_radius_m;
  if (!(r.planning.wheel_speed_mps > 0 && r.planning.wheel_speed_mps < wheel_top_mps)) {
    throw std::invalid_argument("planning.wheel_speed_mps must be in (0, servos.speed_limit_rad_s x geometry.wheel_radius_m = " +
                                std::to_string(wheel_top_mps) + " m/s)");
  }
  s.max_wheel_speed_mps = r.planning.wheel_speed_mps;
  return s;
}

namespace {
int KnotCount(const OcpSettings& s, double duration_s, double per_second) {
  return std::clamp(static_cast<int>(std::lround(duration_s * per_second)) + 1, s.min_knots, s.max_knots);
}
}  // namespace

int FlightKnotCount(const OcpSettings& s, double nominal_duration_s) {
  return KnotCount(s, nominal_duration_s, s.knots_per_second);
}

int WheelKnotCount(const OcpSettings& s, double nominal_duration_s, double length_m) {
  if (!(s.max_wheel_knot_spacing_m > 0)) throw std::invalid_argument("OcpSettings::max_wheel_knot_spacing_m must be > 0");
  const int by_time = std::min(KnotCount(s, nominal_duration_s, s.wheel_knots_per_second), s.max_wheel_knots);
  const int by_spacing = static_cast<int>(std::ceil(length_m / s.max_wheel_knot_spacing_m - 1e-9)) + 1;
  return std::max(by_time, by_spacing);
}

}  // namespace capsule::ocp
