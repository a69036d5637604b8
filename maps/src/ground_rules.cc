#include "capsule/maps/ground_rules.h"

#include <algorithm>
#include <string>

#include "capsule/formats/enum_names.h"

namespace capsule::maps {

constexpr formats::EnumNames<RollUnknown, 3> kRollUnknownNames{{
    {RollUnknown::kObstacle, "obstacle"}, {RollUnknown::kHeadRoom, "head_room"}, {RollUnknown::kFree, "free"}}};

const char* ToString(RollUnknown policy) { return formats::NameOf(kRollUnknownNames, policy, "?"); }

constexpr formats::EnumNames<FloorMode, 3> kFloorModeNames{
    {{FloorMode::kAuto, "auto"}, {FloorMode::kNone, "none"}, {FloorMode::kHeight, "height"}}};

const char* ToString(FloorMode mode) { return formats::NameOf(kFloorModeNames, mode, "?"); }

constexpr formats::EnumNames<UnknownPolicy, 2> kUnknownPolicyNames{
    {{UnknownPolicy::kObstacle, "obstacle"}, {UnknownPolicy::kFree, "free"}}};

const char* ToString(UnknownPolicy policy) { return formats::NameOf(kUnknownPolicyNames, policy, "free"); }

bool ConditioningRules::HasTransform() const {
  return scale != 1 || rpy_deg != std::array<double, 3>{} || translation_m != std::array<double, 3>{};
}

GroundRules FromRobot(const robot::Robot& robot) {
  GroundRules r;
  r.max_slope_deg = robot.maps.max_slope_deg;
  r.max_step_m = robot.maps.max_step_m;
  r.robot_length_m = robot.geometry.size_m[0];
  r.robot_width_m = robot.geometry.size_m[1];
  r.robot_height_m = robot.geometry.size_m[2];
  r.footprint_radius_m = 0.5 * std::max(r.robot_length_m, r.robot_width_m);
  r.clearance_margin_m = robot.maps.clearance_margin_m;
  switch (robot.maps.unknown_space_roll) {
    case robot::UnknownSpace::kObstacle: r.unknown_roll = RollUnknown::kObstacle; break;
    case robot::UnknownSpace::kHeadRoom: r.unknown_roll = RollUnknown::kHeadRoom; break;
    case robot::UnknownSpace::kFree: r.unknown_roll = RollUnknown::kFree; break;
  }
  r.unknown_fly =
      robot.maps.unknown_space_fly == robot::UnknownSpace::kFree ? UnknownPolicy::kFree : UnknownPolicy::kObstacle;
  ConditioningRules& c = r.conditioning;
  const std::string& floor = robot.maps.floor;
  if (floor == "auto") {
    c.floor = FloorMode::kAuto;
  } else if (floor == "none") {
    c.floor = FloorMode::kNone;
  } else {
    c.floor = FloorMode::kHeight;  // the robot file's validation checked the number
    c.floor_height_m = std::stod(floor);
  }
  c.blind_band_m = robot.maps.sensor_blind_band_m;
  c.max_hole_m = robot.maps.max_hole_m;
  c.inflate_m = robot.maps.inflate_m;
  c.scale = robot.maps.transform_scale;
  c.rpy_deg = robot.maps.transform_rpy_deg;
  c.translation_m = robot.maps.transform_translation_m;
  return r;
}

}  // namespace capsule::maps
