// A picture of a plan (PNG, cairo): top-down, the ground model's highest surface per
// column (traversable green, not traversable red, no surface grey; brightness by
// height 0.45 + 0.55 (h - h_min) / (h_max - h_min)) with the path over it coloured by
// mode (wheel blue, air orange), take-off marked with a triangle up and landing with a
// triangle down, start a circle and goal a square; below it a side view: the robot
// centre's height over path length, same colours, with the ground height under the path.
#pragma once

#include <string>

#include "capsule/maps/ground_model.h"
#include "capsule/planner/plan.h"

namespace capsule::planner {

// Writes the picture atomically; throws formats::OutputError when `png_path` cannot be written.
void RenderPlanPng(const maps::GroundModel& ground, const formats::Plan& plan, const std::string& title,
                   const std::string& png_path);

}  // namespace capsule::planner
