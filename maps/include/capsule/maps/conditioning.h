// Map conditioning: turns the maps that real pipelines make (no floor under the free
// space, a blind band above the floor, holes in free space, sparse point maps, other
// frames) into what the ground model and the distance field need, and says what it
// assumed. Every map goes through it in BuildMapModels (map_models.h) before either
// model is built. The steps, in order (ConditioningRules in ground_rules.h; the rules,
// defaults and reasons in docs/maps.md, "Conditioning"):
//
//   1. transform   p_W = s R p_map + t (scale, roll/pitch/yaw, translation): the grid is
//                  resampled at s r, nearest voxel (exact for 90 degree turns);
//   2. point map   a map with no free voxel at all holds points only: every occupied voxel
//                  grows into a ball of radius inflate_m, and in every column the unknown
//                  voxels above its lowest occupied voxel count as free (a point map says
//                  nothing of free space; its lowest surface is the ground);
//   3. floor and   every run of observed free voxels in a column has a bottom k_f (a
//      blind band  column may hold several levels). An occupied voxel at most
//                  blind_band_m below it is an observed floor: the unknown between them
//                  becomes free (the sensor's blind band). A bottom with free space under
//                  its unknown gap is a hole's business. Otherwise the free space has no
//                  support under it. Bottoms over an occupied voxel seen from below (free
//                  space right under it) or over a gap of 2 voxels up to max_hole_m
//                  between free runs join into layers (with the observed floors beside
//                  them; 4-neighbours whose k_f differ by at most the step threshold); a
//                  layer wider than max_hole_m on both axes is a slab nobody saw from
//                  above (the ground filter leaves a floor's top voxel unknown), and its
//                  bottoms have no support either. Unsupported bottoms form regions (4-neighbours whose k_f
//                  differ by at most the step threshold, so a wall, which holds no free
//                  voxel at the sensor's height, keeps two rooms apart, and a drop keeps
//                  its levels apart). A bottom's floor lies d below the lower boundary of
//                  the observed free space within 0.5 m: the least-squares plane through
//                  its region's k_f and the observed floors at heights it could have, refitted
//                  without the samples more than half a voxel above it until none is (tilted
//                  on a slope, at the camera's ground rays where a lidar's plane alone
//                  observed a strip), and never above its own k_f nor more than the band
//                  below it; a k_f at most max_step_m above that plane is the floor's own
//                  relief and is used instead. d is the median height of the region's k_f above the observed
//                  floors beside it (those between one voxel above and the band below),
//                  clamped to [0, blind_band_m]; with none beside it d = 0. The floor is one
//                  occupied voxel, the band above it free, and never rises into observed
//                  free space. `floor` kHeight puts it at the given height instead (under
//                  bottoms at most the band above it), kNone adds none. Columns with no
//                  free voxel get no floor, so a drop never seen from below is never filled;
//                  nor does a free run that an occupied voxel caps less than the robot's
//                  height + margin above it, less the band (no robot stands there);
//   4. holes       unknown pockets (6-connected) whose every neighbour is observed free
//                  space and whose extent is at most max_hole_m on every axis become free;
//                  then tubes: an unknown voxel whose unknown run ends in observed free
//                  space at both ends within max_hole_m along two of the three axes
//                  becomes free, however long the tube (a scanner's blind core along its
//                  own path; runs measured on the grid the pockets left).
//
// Each step's findings go into the ConditioningReport; column_marks say, per column of
// the conditioned grid, which steps changed it (for the picture).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "capsule/maps/ground_rules.h"
#include "capsule/maps/voxel_grid.h"

namespace capsule::maps {

// Per column of the conditioned grid: what conditioning changed there (bit flags).
enum ColumnMark : std::uint8_t {
  kMarkInferredFloor = 1,  // an inferred floor voxel
  kMarkBlindBand = 2,      // unknown between an observed floor and free space made free
  kMarkClosedHole = 4,     // a closed hole's voxel
};

// One region of unsupported columns and the floor inferred under it.
struct FloorRegion {
  std::size_t columns = 0;                       // that got a floor
  std::array<double, 2> min_xy_m{}, max_xy_m{};  // bounding box of those columns in W
  double min_height_m = 0, max_height_m = 0;     // their floor heights (top face) [m]
  double offset_m = 0;             // d: the floor lies this far below the lowest free voxels
  std::size_t floor_samples = 0;   // observed floors beside the region that gave d (0: d = 0)
  // The least-squares plane z = plane[0] x + plane[1] y + plane[2] (W) through the
  // region's lowest free voxels, its slope and RMS residual; planar: RMS within a voxel
  // (a description: each floor follows the lower boundary around it).
  std::array<double, 3> plane{};
  double slope_deg = 0;
  double plane_rms_m = 0;
  bool planar = false;
};

struct ConditioningReport {
  ConditioningRules rules;
  RollUnknown unknown_roll = RollUnknown::kHeadRoom;
  UnknownPolicy unknown_fly = UnknownPolicy::kObstacle;
  // 1. transform
  bool transformed = false;
  std::array<int, 3> grid_size{};      // of the conditioned grid
  // 2. point map
  bool point_map = false;
  std::size_t inflated_voxels = 0;     // unknown or free voxels made occupied by inflation
  std::size_t point_map_free_voxels = 0;
  // 3. floor and blind band
  std::size_t free_columns = 0;         // columns with an observed free voxel
  std::size_t observed_floor_columns = 0;  // with an occupied voxel within the band below it
  std::size_t unsupported_columns = 0;  // without
  std::size_t slab_layers = 0;          // flat unknown layers under free space taken for unseen slabs
  std::size_t slab_bottoms = 0;         // the bottoms of free runs over them
  std::size_t capped_bottoms = 0;       // unsupported free runs too low for the robot: no floor
  std::size_t floor_columns = 0;        // that got an inferred floor
  std::size_t floor_voxels_free = 0;    // unknown voxels above inferred floors made free
  std::size_t floor_layers_added = 0;   // grid layers added below for the floor
  std::vector<FloorRegion> regions;     // largest first
  std::size_t blind_band_columns = 0;
  std::size_t blind_band_voxels = 0;
  // 4. holes
  std::size_t holes_found = 0;          // unknown pockets with free space on every side
  std::size_t holes_closed = 0;
  std::size_t hole_voxels = 0;
  std::size_t holes_too_large = 0;
  std::size_t tube_voxels = 0;          // unknown voxels enclosed along two axes made free
  double seconds = 0;                   // CPU time of the stage

  bool changed() const;
  // A few lines for people: each step, what it assumed and what it found.
  std::string Report() const;
  // One line: the steps that ran and what they found (for messages).
  std::string Brief() const;
};

struct ConditionedGrid {
  ConditioningReport report;
  std::vector<std::uint8_t> column_marks;  // nx ny of the conditioned grid, ColumnMark bits
};

// Conditions *grid in place (it may be replaced by a resampled or taller grid).
ConditionedGrid ConditionMap(const GroundRules& rules, VoxelGrid* grid);

}  // namespace capsule::maps
