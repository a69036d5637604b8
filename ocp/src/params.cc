#include "capsule/ocp/params.h"

#include <algorithm>
#include <cmath>

#include "capsule/dynamics/flight_power.h"

namespace capsule::ocp {

OcpParams OcpParamsFromRobot(const robot::Robot& r) {
  constexpr double kDeg = M_PI / 180;
  const double footprint_radius_m = std::max(r.geometry.size_m[0], r.geometry.size_m[1]) / 2;
  OcpParams p;
  p.robot_name = r.name;
  p.aerial = dynamics::AerialParamsFromRobot(r);
  p.wheel = dynamics::WheelParamsFromRobot(r);
  p.power = dynamics::PowerParamsFromRobot(r);
  p.nominal_voltage_v = r.battery.nominal_voltage_v;
  p.tilt_limit_rad = r.servos.tilt_limit_deg * M_PI / 180;
  p.max_attitude_tilt_rad = r.control.aerial.max_tilt_deg * kDeg;
  p.max_body_rate_rad_s = r.control.aerial.max_rate_rad_s;
  p.landing_descent_mps = r.control.mode.landing_descent_mps;
  p.max_pitch_rad = r.control.terrestrial.max_pitch_ref_deg * kDeg;
  p.friction_coefficient = r.wheels.friction_coefficient;
  p.clearance_m = footprint_radius_m + r.maps.clearance_margin_m;
  p.corridor_half_width_m = std::max(0.0, footprint_radius_m - r.geometry.wheel_radius_m);
  p.max_step_m = r.maps.max_step_m;
  p.body_clear_height_m = r.geometry.size_m[2] + r.maps.clearance_margin_m;
  p.wheel_speed_mps = r.planning.wheel_speed_mps;
  p.air_speed_mps = dynamics::FlightPower(r).CruiseSpeed(r.planning.max_air_speed_mps);
  p.takeoff_align_s = r.planning.takeoff_align_s;
  p.takeoff_spinup_s = r.planning.takeoff_spinup_s;
  return p;
}

}  // namespace capsule::ocp
