// Reading and writing OctoMap files, and what a map file holds.
//
// Reads OctoMap `.bt` (binary OcTree: two bits a child, occupied/free/unknown/inner)
// and `.ot` (full OcTree or ColorOcTree: a log-odds float, [a colour,] a child bit mask
// a node) with liboctomap, then expands the tree into a dense VoxelGrid over the
// bounding box of its known leaves (voxel_grid.h). A leaf is occupied when
// OctoMap's isNodeOccupied() says so (log-odds >= the tree's occupancy threshold).
//
// Before any byte reaches OctoMap's reader (which trusts its input: a truncated or
// corrupt stream makes it read uninitialised bytes or recurse past the tree depth),
// the header and the whole node stream are walked and checked here: every node
// complete, no inner node below depth 16, no byte left over, the header's node count
// equal to the nodes found, a finite log-odds in `.ot`. Every rejection is a
// MapFileError whose message names the file and what is wrong with it.
//
// Writing (mapgen) goes the other way: grid -> OcTree with uniform blocks merged into
// the largest aligned octree node, written by OctoMap's writeBinary().
#pragma once

#include <array>
#include <cstddef>
#include <stdexcept>
#include <string>

#include "capsule/formats/input_error.h"
#include "capsule/maps/voxel_grid.h"

namespace capsule::maps {

// A map file that cannot be used; what() names the file and the reason.
class MapFileError : public InputError {
 public:
  using InputError::InputError;
};

enum class MapFormat { kBinaryBt, kFullOt };

struct MapInfo {
  std::string origin;            // the file name (or what the bytes came from)
  std::string tree_type;         // "OcTree" or "ColorOcTree"
  double resolution_m = 0;
  std::array<double, 3> min_m{};  // bounding box of the known (free or occupied) leaves
  std::array<double, 3> max_m{};
  std::size_t tree_nodes = 0;     // every node of the octree (inner and leaves)
  std::size_t occupied_leaves = 0;
  std::size_t free_leaves = 0;
  double occupied_volume_m3 = 0;
  double free_volume_m3 = 0;
  double unknown_volume_m3 = 0;  // inside the bounding box
  std::array<int, 3> grid_size{};  // voxels of the dense grid on x, y, z

  std::string Summary() const;   // a few lines for people
};

struct LoadedMap {
  MapInfo info;
  VoxelGrid grid;
};

// Largest dense grid LoadMap builds (one byte a voxel); larger maps are rejected.
constexpr std::size_t kMaxGridVoxels = std::size_t{2} << 30;

// Reads `path` (.bt or .ot, chosen by the file's first line). Throws MapFileError, also
// when the dense grid would exceed `max_grid_voxels`.
LoadedMap LoadMap(const std::string& path, std::size_t max_grid_voxels = kMaxGridVoxels);
// The same from bytes in memory; `origin` names them in messages.
LoadedMap LoadMapFromBytes(const std::string& bytes, const std::string& origin,
                           std::size_t max_grid_voxels = kMaxGridVoxels);

// Writes `grid` as an OctoMap binary OcTree (.bt), atomically. Unknown voxels are left
// out. Throws MapFileError for a grid .bt cannot hold, formats::OutputError when the
// file cannot be written.
void WriteMapBt(const VoxelGrid& grid, const std::string& path);
// The .bt file's bytes.
std::string MapToBtBytes(const VoxelGrid& grid);

}  // namespace capsule::maps
