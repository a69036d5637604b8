#include "capsule/mission/sim_adapters.h"

#include <stdexcept>

namespace capsule::mission {

std::optional<maps::SurfaceId> MapTerrain::Top(double x_m, double y_m) const {
  const std::vector<maps::SurfaceId> ids = ground_.SurfacesAt(x_m, y_m);
  if (ids.empty()) return std::nullopt;
  return ids.back();
}

double MapTerrain::Height(double x_m, double y_m) const {
  const auto s = Top(x_m, y_m);
  return s ? ground_.surface(*s).height_m : 0.0;
}

dynamics::Vec2<double> MapTerrain::Gradient(double x_m, double y_m) const {
  const auto s = Top(x_m, y_m);
  if (!s) return dynamics::Vec2<double>::Zero();
  const maps::Surface& surface = ground_.surface(*s);
  return dynamics::Vec2<double>(surface.gradient_x, surface.gradient_y);
}

std::optional<control::TrajectoryMode> TrajectoryModeFromName(const std::string& name) {
  if (name == "wheel") return control::TrajectoryMode::kWheel;
  if (name == "transition") return control::TrajectoryMode::kTransition;
  if (name == "takeoff") return control::TrajectoryMode::kTakeoff;
  if (name == "air") return control::TrajectoryMode::kAir;
  if (name == "landing") return control::TrajectoryMode::kLanding;
  return std::nullopt;
}

std::vector<control::TrajectorySetpoint> FollowerSetpoints(const ocp::TrajectoryFile& tf) {
  if (tf.setpoint_segment.size() != tf.setpoints.size()) {
    throw std::invalid_argument("trajectory: " + std::to_string(tf.setpoints.size()) + " setpoints but " +
                                std::to_string(tf.setpoint_segment.size()) + " segment indices");
  }
  std::vector<control::TrajectorySetpoint> out;
  out.reserve(tf.setpoints.size());
  for (size_t i = 0; i < tf.setpoints.size(); ++i) {
    const ocp::Setpoint& s = tf.setpoints[i];
    const auto mode = TrajectoryModeFromName(s.mode);
    if (!mode) {
      throw std::invalid_argument("trajectory setpoint " + std::to_string(i) + ": mode '" + s.mode +
                                  "' is none of wheel, transition, takeoff, air, landing");
    }
    control::TrajectorySetpoint c;
    c.t_s = s.t_s;
    c.mode = *mode;
    c.segment = tf.setpoint_segment[i];
    c.position_m = s.position_m;
    c.velocity_mps = s.velocity_mps;
    c.yaw_rad = s.yaw_rad;
    c.forward_speed_mps = s.forward_speed_mps;
    c.yaw_rate_rad_s = s.yaw_rate_rad_s;
    c.attitude_wxyz = s.attitude_wxyz;
    c.thrust_n = s.thrust_n;
    c.body_rates_rad_s = s.body_rates_rad_s;
    out.push_back(c);
  }
  return out;
}

}  // namespace capsule::mission
