// The rules that decide where the robot may roll and where it may fly, and how a map is
// conditioned before either is decided: the maps module's own parameters, filled from
// the robot file by FromRobot().
#pragma once

#include <array>

#include "capsule/maps/voxel_grid.h"
#include "capsule/robot/robot.h"

namespace capsule::maps {

// Unobserved space when rolling (robot file maps.unknown_space_roll):
//   kObstacle  it blocks: no support surface under it, and a clearance that ends in it
//              makes the cell unknown;
//   kHeadRoom  it never holds the robot up and never counts as ground beside it, but
//              the clearance above a surface runs through it up to the next occupied
//              voxel (the space above observed free space that a sensor never looked
//              into, e.g. above a 2D lidar's plane);
//   kFree      it is free everywhere, also as the space above an occupied voxel.
enum class RollUnknown { kObstacle, kHeadRoom, kFree };
const char* ToString(RollUnknown policy);
const char* ToString(UnknownPolicy policy);

// What the conditioning stage does with a map before the ground model and the distance
// field see it (conditioning.h; docs/maps.md, "Conditioning").
enum class FloorMode {
  kAuto,    // infer a floor under observed free space that has no support under it
  kNone,    // never add a floor
  kHeight,  // a floor at floor_height_m under free space that has no support
};
const char* ToString(FloorMode mode);  // "auto", "none", "height"

// Filled from the robot file's maps.* (FromRobot), like GroundRules.
struct ConditioningRules {
  FloorMode floor = FloorMode::kAuto;
  double floor_height_m = 0;   // with FloorMode::kHeight, z in W [m]
  // Height above the floor that the mapping sensor never observed (a lidar mounted
  // 0.2 m up never sees the first 0.2 m): the inferred floor lies this far below the
  // lowest observed free voxel when nothing observed says otherwise, and unknown space
  // between a floor and the lowest observed free voxel above it counts as free when it
  // is at most this high [m] (maps.sensor_blind_band_m).
  double blind_band_m = 0;
  // Unknown pockets with observed free space on every side whose extent is at most this
  // on every axis count as free [m] (maps.max_hole_m; 0: off).
  double max_hole_m = 0;
  // Point maps (no free voxel at all): every occupied voxel grows into a ball of this
  // radius [m] (0: off). Also applied to maps with free space when set.
  double inflate_m = 0;
  // The map's frame to W: p_W = scale R p_map + translation, R = Rz(yaw) Ry(pitch) Rx(roll).
  double scale = 1;
  std::array<double, 3> rpy_deg{};
  std::array<double, 3> translation_m{};

  bool HasTransform() const;
};

// No defaults of their own: every value comes from the robot file (FromRobot).
struct GroundRules {
  double max_slope_deg = 0;         // maps.max_slope_deg: steepest plane the footprint may stand on
  double max_step_m = 0;            // maps.max_step_m: highest step between neighbouring cells
  // The robot seen from above, any yaw: a disc of radius max(length, width) / 2 [m].
  double footprint_radius_m = 0;
  double robot_height_m = 0;        // body box height (z_B) [m]
  double robot_length_m = 0;        // body box length (x_B) [m]
  double robot_width_m = 0;         // body box width (y_B, along the axle) [m]
  double clearance_margin_m = 0;    // maps.clearance_margin_m: above the robot on the ground, around it in the air [m]
  RollUnknown unknown_roll = RollUnknown::kObstacle;      // maps.unknown_space_roll: the ground model's policy
  UnknownPolicy unknown_fly = UnknownPolicy::kObstacle;   // maps.unknown_space_fly: the distance field's policy
  ConditioningRules conditioning;
};

// robot.maps.* and robot.geometry.size_m = [length, width, height].
GroundRules FromRobot(const robot::Robot& robot);

}  // namespace capsule::maps
