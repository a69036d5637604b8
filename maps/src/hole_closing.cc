// Conditioning step 4: unknown pockets inside observed free space (conditioning.h).
//
// A pocket is a 6-connected set of unknown voxels. It closes (becomes free) when every
// voxel next to it is observed free (none occupied, none outside the grid) and its
// bounding box is at most max_hole_m on every axis. The search visits each unknown
// voxel once: a search that meets an occupied voxel, the grid's border, a voxel of an
// earlier rejected pocket, or grows beyond the size stops, and everything it visited
// counts as rejected, so a later search that meets those voxels is rejected too.
//
// Then tubes: an unknown voxel whose run of unknown voxels along an axis ends in
// observed free space at both ends within max_hole_m is enclosed along that axis; one
// enclosed along two axes lies in a cross-section that free space surrounds, and becomes
// free whatever the tube's length (a scanner's blind core along its own path). All
// runs are measured on the grid as the pockets left it, so no closed voxel encloses
// another.
#include <algorithm>
#include <array>
#include <cmath>
#include <vector>

#include "conditioning_steps.h"

namespace capsule::maps::conditioning {
namespace {

enum class Pocket { kOpen, kTooLarge, kTouches };

class HoleCloser {
 public:
  HoleCloser(double max_hole_m, VoxelGrid* grid, std::vector<std::uint8_t>* marks, ConditioningReport* report)
      : grid_(grid),
        marks_(marks),
        report_(report),
        max_extent_(std::max(1, static_cast<int>(std::floor(max_hole_m / grid->resolution_m() + 1e-6)))),
        visited_(grid->voxel_count(), false),
        rejected_(grid->voxel_count(), false) {}

  void Run() {
    const int nx = grid_->nx(), ny = grid_->ny(), nz = grid_->nz();
    for (int j = 1; j + 1 < ny; ++j) {
      for (int i = 1; i + 1 < nx; ++i) {
        const Voxel* col = grid_->Column(i, j);
        for (int k = 1; k + 1 < nz; ++k) {
          if (col[k] != Voxel::kUnknown || visited_[grid_->Index(i, j, k)]) continue;
          // Only pockets that start beside free space can be holes; others are rejected
          // when a search from beside free space reaches them.
          if (col[k - 1] != Voxel::kFree && col[k + 1] != Voxel::kFree) continue;
          Search({i, j, k});
        }
      }
    }
  }

 private:
  void Search(const std::array<int, 3>& seed) {
    pocket_.clear();
    pocket_.push_back(seed);
    visited_[grid_->Index(seed[0], seed[1], seed[2])] = true;
    std::array<int, 3> lo = seed, hi = seed;
    Pocket verdict = Pocket::kOpen;
    static const int kSix[6][3] = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
    for (std::size_t q = 0; q < pocket_.size() && verdict == Pocket::kOpen; ++q) {
      const auto v = pocket_[q];
      for (const auto& d : kSix) {
        const int i = v[0] + d[0], j = v[1] + d[1], k = v[2] + d[2];
        if (!grid_->Contains(i, j, k)) {
          verdict = Pocket::kTouches;
          break;
        }
        const Voxel n = grid_->at(i, j, k);
        if (n == Voxel::kFree) continue;
        if (n == Voxel::kOccupied) {
          verdict = Pocket::kTouches;
          break;
        }
        const std::size_t idx = grid_->Index(i, j, k);
        if (rejected_[idx]) {
          verdict = Pocket::kTouches;
          break;
        }
        if (visited_[idx]) continue;
        visited_[idx] = true;
        pocket_.push_back({i, j, k});
        for (int a = 0; a < 3; ++a) {
          lo[a] = std::min(lo[a], pocket_.back()[a]);
          hi[a] = std::max(hi[a], pocket_.back()[a]);
          if (hi[a] - lo[a] + 1 > max_extent_) verdict = Pocket::kTooLarge;
        }
        if (verdict != Pocket::kOpen) break;
      }
    }
    if (verdict == Pocket::kOpen) {
      ++report_->holes_found;
      ++report_->holes_closed;
      for (const auto& v : pocket_) {
        grid_->Set(v[0], v[1], v[2], Voxel::kFree);
        (*marks_)[static_cast<std::size_t>(v[1]) * grid_->nx() + v[0]] |= kMarkClosedHole;
      }
      report_->hole_voxels += pocket_.size();
      return;
    }
    if (verdict == Pocket::kTooLarge) ++report_->holes_too_large;
    for (const auto& v : pocket_) rejected_[grid_->Index(v[0], v[1], v[2])] = true;
  }

  VoxelGrid* grid_;
  std::vector<std::uint8_t>* marks_;
  ConditioningReport* report_;
  const int max_extent_;
  std::vector<bool> visited_;
  std::vector<bool> rejected_;
  std::vector<std::array<int, 3>> pocket_;
};

// Marks in `enclosed` (one count a voxel, up to 2) the unknown voxels of every run along
// `axis` that has observed free voxels at both ends and at most max_extent voxels.
void CountEnclosedRuns(const VoxelGrid& grid, int axis, int max_extent, std::vector<std::uint8_t>* enclosed) {
  const std::array<int, 3> n = grid.size();
  const int a1 = (axis + 1) % 3, a2 = (axis + 2) % 3;
  std::array<int, 3> v{};
  for (int p = 0; p < n[a1]; ++p) {
    for (int q = 0; q < n[a2]; ++q) {
      v[a1] = p;
      v[a2] = q;
      int t = 0;
      while (t < n[axis]) {
        v[axis] = t;
        if (grid.at(v[0], v[1], v[2]) != Voxel::kUnknown) {
          ++t;
          continue;
        }
        const int begin = t;
        while (t < n[axis]) {
          v[axis] = t;
          if (grid.at(v[0], v[1], v[2]) != Voxel::kUnknown) break;
          ++t;
        }
        // The run is [begin, t): enclosed when both ends are inside the grid and free.
        bool free_ends = begin > 0 && t < n[axis] && t - begin <= max_extent;
        if (free_ends) {
          v[axis] = begin - 1;
          free_ends = grid.at(v[0], v[1], v[2]) == Voxel::kFree;
          v[axis] = t;
          free_ends = free_ends && grid.at(v[0], v[1], v[2]) == Voxel::kFree;
        }
        if (!free_ends) continue;
        for (int u = begin; u < t; ++u) {
          v[axis] = u;
          std::uint8_t& c = (*enclosed)[grid.Index(v[0], v[1], v[2])];
          c = static_cast<std::uint8_t>(std::min(2, c + 1));
        }
      }
    }
  }
}

}  // namespace

void CloseTubes(double max_hole_m, VoxelGrid* grid, std::vector<std::uint8_t>* marks, ConditioningReport* report) {
  if (!(max_hole_m > 0)) return;
  const int max_extent = std::max(1, static_cast<int>(std::floor(max_hole_m / grid->resolution_m() + 1e-6)));
  std::vector<std::uint8_t> enclosed(grid->voxel_count(), 0);
  for (int axis = 0; axis < 3; ++axis) CountEnclosedRuns(*grid, axis, max_extent, &enclosed);
  for (int j = 0; j < grid->ny(); ++j) {
    for (int i = 0; i < grid->nx(); ++i) {
      for (int k = 0; k < grid->nz(); ++k) {
        if (enclosed[grid->Index(i, j, k)] < 2) continue;
        grid->Set(i, j, k, Voxel::kFree);
        (*marks)[static_cast<std::size_t>(j) * grid->nx() + i] |= kMarkClosedHole;
        ++report->tube_voxels;
      }
    }
  }
}

void CloseHoles(double max_hole_m, VoxelGrid* grid, std::vector<std::uint8_t>* marks, ConditioningReport* report) {
  if (!(max_hole_m > 0)) return;
  HoleCloser(max_hole_m, grid, marks, report).Run();
}

}  // namespace capsule::maps::conditioning
