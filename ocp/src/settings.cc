#include "capsule/ocp/settings.h"

#include <algorithm>
#include <cmath>

namespace capsule::ocp {

OcpSettings SettingsFromRobot(const robot::Robot& r) {
  OcpSettings s;
  s.time_weight_j_per_s = r.planning.time_weight_j_per_s;
  s.max_air_speed_mps = r.planning.max_air_speed_mps;
  s.max_climb_mps = r.planning.max_climb_mps;
  s.max_takeoff_climb_mps = r.planning.takeoff_climb_mps;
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

int WheelKnotCount(const OcpSettings& s, double nominal_duration_s) {
  return std::min(KnotCount(s, nominal_duration_s, s.wheel_knots_per_second), s.max_wheel_knots);
}

}  // namespace capsule::ocp
