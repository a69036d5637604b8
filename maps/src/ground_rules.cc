#include "capsule/maps/ground_rules.h"

#include <algorithm>

namespace capsule::maps {

GroundRules FromRobot(const robot::Robot& robot) {
  GroundRules r;
  r.max_slope_deg = robot.maps.max_slope_deg;
  r.max_step_m = robot.maps.max_step_m;
  r.robot_length_m = robot.geometry.size_m[0];
  r.robot_width_m = robot.geometry.size_m[1];
  r.robot_height_m = robot.geometry.size_m[2];
  r.footprint_radius_m = 0.5 * std::max(r.robot_length_m, r.robot_width_m);
  r.clearance_margin_m = robot.maps.clearance_margin_m;
  r.unknown = robot.maps.unknown_space == robot::UnknownSpace::kFree ? UnknownPolicy::kFree
                                                                    : UnknownPolicy::kObstacle;
  return r;
}

}  // namespace capsule::maps
