// The conditioning stage's steps (conditioning.h), one file each; internal to maps.
#pragma once

#include <cstdint>
#include <vector>

#include "capsule/maps/conditioning.h"
#include "capsule/maps/ground_rules.h"
#include "capsule/maps/voxel_grid.h"

namespace capsule::maps::conditioning {

// 1. The grid resampled into W (map_transform.cc).
VoxelGrid TransformGrid(const VoxelGrid& grid, const ConditioningRules& rules);

// 2. Whether the grid holds no free voxel; every occupied voxel grown into a ball of
// `radius_m` (returns the voxels made occupied); unknown above each column's lowest
// occupied voxel made free (returns how many) (map_transform.cc).
bool HasNoFreeVoxel(const VoxelGrid& grid);
std::size_t Inflate(double radius_m, VoxelGrid* grid);
std::size_t FreeAbovePoints(VoxelGrid* grid);

// 3. Blind band under observed floors and inferred floors under unsupported free space
// (floor_inference.cc): rules.conditioning, and the step threshold (max_step_m + r, joins
// columns into regions) and slope limit (how fast a floor falls away from an observed one).
void InferFloor(const GroundRules& rules, VoxelGrid* grid, std::vector<std::uint8_t>* marks,
                ConditioningReport* report);

// 4. Closes holes, then tubes (hole_closing.cc).
void CloseHoles(double max_hole_m, VoxelGrid* grid, std::vector<std::uint8_t>* marks, ConditioningReport* report);
void CloseTubes(double max_hole_m, VoxelGrid* grid, std::vector<std::uint8_t>* marks, ConditioningReport* report);

}  // namespace capsule::maps::conditioning
