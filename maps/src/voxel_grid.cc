#include "capsule/maps/voxel_grid.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace capsule::maps {

VoxelGrid::VoxelGrid(double resolution_m, const std::array<int, 3>& min_index,
                     const std::array<int, 3>& size)
    : resolution_m_(resolution_m), min_index_(min_index), size_(size) {
  if (!(resolution_m > 0) || !std::isfinite(resolution_m)) {
    throw std::invalid_argument("voxel grid: resolution must be positive, got " +
                                std::to_string(resolution_m));
  }
  for (int a = 0; a < 3; ++a) {
    if (size[a] <= 0) throw std::invalid_argument("voxel grid: empty extent on an axis");
  }
  voxels_.assign(static_cast<std::size_t>(size[0]) * size[1] * size[2], Voxel::kUnknown);
}

std::array<double, 3> VoxelGrid::min_m() const {
  return {min_index_[0] * resolution_m_, min_index_[1] * resolution_m_,
          min_index_[2] * resolution_m_};
}

std::array<double, 3> VoxelGrid::max_m() const {
  return {(min_index_[0] + size_[0]) * resolution_m_, (min_index_[1] + size_[1]) * resolution_m_,
          (min_index_[2] + size_[2]) * resolution_m_};
}

void VoxelGrid::FillBox(std::array<int, 3> lo, std::array<int, 3> hi, Voxel v) {
  for (int a = 0; a < 3; ++a) {
    lo[a] = std::max(lo[a], 0);
    hi[a] = std::min(hi[a], size_[a]);
    if (lo[a] >= hi[a]) return;
  }
  for (int j = lo[1]; j < hi[1]; ++j) {
    for (int i = lo[0]; i < hi[0]; ++i) {
      const std::size_t base = Index(i, j, 0);
      std::fill(voxels_.begin() + base + lo[2], voxels_.begin() + base + hi[2], v);
    }
  }
}

int VoxelGrid::CellOf(int axis, double x_m) const {
  return static_cast<int>(std::floor(x_m / resolution_m_)) - min_index_[axis];
}

}  // namespace capsule::maps
