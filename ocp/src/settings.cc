#include "capsule/ocp/settings.h"

#include <algorithm>
#include <cmath>

namespace capsule::ocp {

OcpSettings SettingsFromRobot(const robot::Robot& r) {
  OcpSettings s;
  constexpr double kDeg = M_PI / 180;
  s.max_attitude_tilt_rad = r.control.aerial.max_tilt_deg * kDeg;
  s.max_body_rate_rad_s = r.control.aerial.max_rate_rad_s;
  s.clearance_m = std::max(r.geometry.size_m[0], r.geometry.size_m[1]) / 2 + r.maps.clearance_margin_m;
  s.max_touchdown_speed_mps = r.control.mode.landing_descent_mps;
  s.corridor_half_width_m =
      std::max(0.0, std::max(r.geometry.size_m[0], r.geometry.size_m[1]) / 2 - r.geometry.wheel_radius_m);
  s.max_pitch_rad = r.control.terrestrial.max_pitch_ref_deg * kDeg;
  s.time_weight_j_per_s = r.planning.time_weight_j_per_s;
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
