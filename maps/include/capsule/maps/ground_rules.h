// The rules that decide where the robot may roll and where it may fly: the maps
// module's own parameters, filled from the robot file by FromRobot().
#pragma once

#include "capsule/maps/voxel_grid.h"
#include "capsule/robot/robot.h"

namespace capsule::maps {

struct GroundRules {
  double max_slope_deg = 12.0;      // steepest plane the footprint may stand on
  double max_step_m = 0.03;         // highest step between neighbouring cells
  // The robot seen from above, any yaw: a disc of radius max(length, width) / 2 [m].
  double footprint_radius_m = 0.24;
  double robot_height_m = 0.28;     // body box height (z_B) [m]
  double robot_length_m = 0.28;     // body box length (x_B) [m]
  double robot_width_m = 0.48;      // body box width (y_B, along the axle) [m]
  double clearance_margin_m = 0.05; // above the robot on the ground, around it in the air [m]
  UnknownPolicy unknown = UnknownPolicy::kObstacle;
};

// robot.maps.* and robot.geometry.size_m = [length, width, height].
GroundRules FromRobot(const robot::Robot& robot);

}  // namespace capsule::maps
