// Conditioning step 3: the blind band under observed floors and inferred floors under
// free space that has no support (conditioning.h; docs/maps.md, "Conditioning").
//
// Every run of observed free voxels in a column has a bottom, its lowest voxel k_f. A
// bottom right above an occupied voxel, or with at most the blind band of unknown
// between them, stands on an observed floor, unless that voxel has free space right
// under it (a ceiling seen from below); a bottom with free space under its unknown gap
// is a hole's business (hole_closing.cc); the others have no support. Bottoms over a
// ceiling seen from below or over such a gap that form a flat layer wider than the hole
// size stand on a slab nobody saw (FindSlabs) and have no support either. So a column
// may hold several levels (a ground floor, a first floor, a roof), each conditioned on
// its own.
#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <deque>
#include <limits>
#include <utility>

#include "conditioning_steps.h"

namespace capsule::maps::conditioning {
namespace {

constexpr int kNone = std::numeric_limits<int>::min();
constexpr int kFour[4][2] = {{1, 0}, {-1, 0}, {0, 1}, {0, -1}};
// Radius of the neighbourhood whose lower boundary of observed free space gives an
// inferred floor its height [m]: wide enough to reach the depth camera's ground rays
// across the strips that only a lidar's plane observed between survey lanes, narrow
// enough that terrain is a plane across it to well under a voxel (a 15 degree hill
// whose grade changes over 10 m bends away from its tangent plane by about 5 mm).
constexpr double kFloorWindowM = 0.5;
// The share of a slab's columns (those that are not observed floors) in which rays from
// below hit its underside, at least: a slab is a surface and stops the rays that reach
// it, a flat gap between two ray fans in open air stops none (FindSlabs).
constexpr double kSlabSeenFromBelow = 0.4;
// Samples per axis of that neighbourhood at most (the window is strided beyond).
constexpr int kWindowSamples = 11;

// What lies under a bottom's unknown gap.
enum class Under : std::uint8_t {
  kFloor,    // an occupied voxel at most the band below: an observed floor
  kCeiling,  // an occupied voxel with free space right under it: seen from below
  kFreeGap,  // free space: the gap is a hole or a slab nobody saw
  kNothing,  // nothing observed (or an occupied voxel more than the band below)
};

// One bottom of a run of observed free voxels.
struct Bottom {
  int i = 0, j = 0;
  int lowest_free = kNone;  // k_f
  int gap = 0;              // unknown voxels right under k_f
  Under under = Under::kNothing;
  bool slab = false;        // over a slab nobody saw (FindSlabs)
  bool capped_low = false;  // its free run ends in an occupied voxel below the robot's room
  int floor_top = kNone;    // the first voxel above an observed floor (kNone: unsupported)
  int region = -1;          // of unsupported bottoms
};

class FloorInference {
 public:
  FloorInference(const GroundRules& ground_rules, VoxelGrid* grid, std::vector<std::uint8_t>* marks,
                 ConditioningReport* report)
      : rules_(ground_rules.conditioning),
        grid_(grid),
        marks_(marks),
        report_(report),
        r_(grid->resolution_m()),
        max_step_m_(ground_rules.max_step_m),
        band_voxels_(static_cast<int>(std::floor(ground_rules.conditioning.blind_band_m / grid->resolution_m() + 1e-6))),
        join_voxels_(static_cast<int>(
            std::floor((ground_rules.max_step_m + grid->resolution_m()) / grid->resolution_m() + 1e-6))),
        hole_voxels_(std::max(1, static_cast<int>(std::floor(ground_rules.conditioning.max_hole_m / grid->resolution_m() +
                                                               1e-6)))),
        window_voxels_(std::max(1, static_cast<int>(std::lround(kFloorWindowM / grid->resolution_m())))),
        window_stride_(std::max(1, (2 * window_voxels_ + 1 + kWindowSamples - 1) / kWindowSamples)),
        robot_room_m_(ground_rules.robot_height_m + ground_rules.clearance_margin_m) {}

  void Run() {
    ScanColumns();
    if (rules_.floor == FloorMode::kNone || report_->unsupported_columns == 0) return;
    GrowGridForFloor();
    if (rules_.floor == FloorMode::kHeight) {
      FloorAtHeight();
    } else {
      InferRegions();
    }
  }

 private:
  std::size_t Col(int i, int j) const { return static_cast<std::size_t>(j) * grid_->nx() + i; }

  // The bottoms of column (i, j): [first_[c], first_[c + 1]).
  std::pair<std::size_t, std::size_t> BottomsOf(int i, int j) const {
    const std::size_t c = Col(i, j);
    return {first_[c], first_[c + 1]};
  }

  // Whether the free run from kf up ends in an occupied voxel so low that even with the
  // whole blind band under it the run could not hold the robot (robot height + margin):
  // a ray through a floor's lower voxels, the gap under a threshold. A floor under such
  // a run would be a surface no robot stands on, and a false step beside the floor above.
  bool CappedBelowRobot(const Voxel* col, int kf, int nz) const {
    int top = kf;
    while (top < nz && col[top] == Voxel::kFree) ++top;
    if (top >= nz || col[top] != Voxel::kOccupied) return false;
    return (top - kf) * r_ + rules_.blind_band_m < robot_room_m_;
  }

  // Finds every bottom and what lies under its unknown gap; takes the flat layers of
  // them for unseen slabs (FindSlabs); fills the band above observed floors.
  void ScanColumns() {
    const int nx = grid_->nx(), ny = grid_->ny(), nz = grid_->nz();
    std::vector<Bottom> found;
    std::vector<std::size_t> first(static_cast<std::size_t>(nx) * ny + 1, 0);
    std::vector<bool> any_free(static_cast<std::size_t>(nx) * ny, false);
    for (int j = 0; j < ny; ++j) {
      for (int i = 0; i < nx; ++i) {
        first[Col(i, j)] = found.size();
        const Voxel* col = grid_->Column(i, j);
        for (int kf = 0; kf < nz; ++kf) {
          if (col[kf] != Voxel::kFree || (kf > 0 && col[kf - 1] == Voxel::kFree)) continue;
          any_free[Col(i, j)] = true;
          int ko = kf - 1;
          while (ko >= 0 && col[ko] == Voxel::kUnknown) --ko;  // below k_f: unknown, then occupied or free
          Bottom b;
          b.i = i;
          b.j = j;
          b.lowest_free = kf;
          b.gap = kf - ko - 1;
          b.capped_low = CappedBelowRobot(col, kf, nz);
          if (ko < 0) {
            b.under = Under::kNothing;
          } else if (col[ko] == Voxel::kFree) {
            // A gap between free runs: a hole's business unless it may be a slab.
            if (b.gap < 2 || b.gap > hole_voxels_) continue;
            b.under = Under::kFreeGap;
          } else if (ko > 0 && col[ko - 1] == Voxel::kFree && b.gap >= 1 && b.gap <= hole_voxels_) {
            b.under = Under::kCeiling;  // an occupied voxel seen from below
          } else {
            b.under = b.gap <= band_voxels_ ? Under::kFloor : Under::kNothing;
          }
          found.push_back(b);
        }
      }
    }
    first.back() = found.size();
    bottoms_ = std::move(found);
    first_ = std::move(first);
    FindSlabs();
    // Settles each bottom: an observed floor (band filled), unsupported, or dropped.
    std::vector<Bottom> kept;
    std::vector<std::size_t> kept_first(first_.size(), 0);
    for (int j = 0; j < ny; ++j) {
      for (int i = 0; i < nx; ++i) {
        kept_first[Col(i, j)] = kept.size();
        if (!any_free[Col(i, j)]) continue;
        ++report_->free_columns;
        bool unsupported = false;
        Voxel* col = grid_->MutableColumn(i, j);
        const auto [lo, hi] = BottomsOf(i, j);
        for (std::size_t n = lo; n < hi; ++n) {
          Bottom b = bottoms_[n];
          if (b.under == Under::kCeiling && !b.slab) b.under = b.gap <= band_voxels_ ? Under::kFloor : Under::kNothing;
          if (b.under == Under::kFreeGap && !b.slab) continue;
          if (b.under == Under::kFloor) {
            const int ko = b.lowest_free - b.gap - 1;
            b.floor_top = ko + 1;
            if (b.gap > 0) {
              std::fill(col + ko + 1, col + b.lowest_free, Voxel::kFree);
              report_->blind_band_voxels += b.gap;
              if (!((*marks_)[Col(i, j)] & kMarkBlindBand)) ++report_->blind_band_columns;
              (*marks_)[Col(i, j)] |= kMarkBlindBand;
            }
          } else {
            unsupported = true;
          }
          kept.push_back(b);
        }
        ++(unsupported ? report_->unsupported_columns : report_->observed_floor_columns);
      }
    }
    kept_first.back() = kept.size();
    bottoms_ = std::move(kept);
    first_ = std::move(kept_first);
  }

  // Unseen slabs: bottoms over a ceiling seen from below (free space under an occupied
  // voxel, unknown above it) or over a gap of 2 or more unknown voxels, at most the hole
  // size, between free runs, join into layers (4-neighbours whose k_f differ by at most
  // the step threshold), with the observed floors beside them at those heights (a
  // slab's top seen here and there). A layer whose unknown part extends further than
  // the hole size on both axes, and whose underside rays from below hit in at least kSlabSeenFromBelow
  // of its other columns, is a slab: the ground filter leaves a floor's top voxel
  // unknown and rays from below hit a slab's underside where they reach it, while
  // between two ray fans in open air a flat unknown layer that wide is hit nowhere.
  // Its bottoms have no observed support: a floor is inferred under them. The other
  // layers keep the reading they had (a ceiling within the band under free space is an
  // observed floor, a gap between free runs a hole).
  void FindSlabs() {
    const int nx = grid_->nx(), ny = grid_->ny();
    std::vector<int> layer(bottoms_.size(), -1);
    std::vector<std::size_t> members;
    int next = 0;
    for (std::size_t b0 = 0; b0 < bottoms_.size(); ++b0) {
      const Under u0 = bottoms_[b0].under;
      if (layer[b0] >= 0 || (u0 != Under::kCeiling && u0 != Under::kFreeGap)) continue;
      layer[b0] = next;
      members.assign(1, b0);
      int lo_i = bottoms_[b0].i, hi_i = lo_i, lo_j = bottoms_[b0].j, hi_j = lo_j;
      for (std::size_t q = 0; q < members.size(); ++q) {
        const Bottom& b = bottoms_[members[q]];
        if (b.under != Under::kFloor) {  // the extent of the layer's unknown part
          lo_i = std::min(lo_i, b.i);
          hi_i = std::max(hi_i, b.i);
          lo_j = std::min(lo_j, b.j);
          hi_j = std::max(hi_j, b.j);
        }
        for (const auto& d : kFour) {
          const int ii = b.i + d[0], jj = b.j + d[1];
          if (ii < 0 || jj < 0 || ii >= nx || jj >= ny) continue;
          const auto [lo, hi] = BottomsOf(ii, jj);
          for (std::size_t n = lo; n < hi; ++n) {
            if (layer[n] >= 0 || bottoms_[n].under == Under::kNothing) continue;
            if (std::abs(bottoms_[n].lowest_free - b.lowest_free) > join_voxels_) continue;
            layer[n] = next;
            members.push_back(n);
          }
        }
      }
      ++next;
      if (hi_i - lo_i + 1 <= hole_voxels_ || hi_j - lo_j + 1 <= hole_voxels_) continue;
      std::size_t seen_below = 0, unseen = 0;
      for (const std::size_t m : members) {
        seen_below += bottoms_[m].under == Under::kCeiling;
        unseen += bottoms_[m].under == Under::kFreeGap;
      }
      if (seen_below < kSlabSeenFromBelow * (seen_below + unseen)) continue;
      ++report_->slab_layers;
      for (const std::size_t m : members) {
        Bottom& b = bottoms_[m];
        if (b.under == Under::kFloor) continue;
        b.slab = true;
        ++report_->slab_bottoms;
      }
    }
  }

  // The lowest floor voxel must lie inside the grid: adds layers below when needed.
  void GrowGridForFloor() {
    int lowest = std::numeric_limits<int>::max();
    for (const Bottom& b : bottoms_) {
      if (b.floor_top == kNone) lowest = std::min(lowest, b.lowest_free);
    }
    int needed = band_voxels_ + 1 - lowest;
    if (rules_.floor == FloorMode::kHeight) {
      const int floor_k = static_cast<int>(std::lround(rules_.floor_height_m / r_)) - grid_->min_index()[2];
      needed = std::max(needed, 1 - floor_k);
    }
    if (needed <= 0) return;
    const std::array<int, 3> min_index{grid_->min_index()[0], grid_->min_index()[1], grid_->min_index()[2] - needed};
    const std::array<int, 3> size{grid_->nx(), grid_->ny(), grid_->nz() + needed};
    VoxelGrid taller(r_, min_index, size);
    for (int j = 0; j < grid_->ny(); ++j) {
      for (int i = 0; i < grid_->nx(); ++i) {
        std::copy(grid_->Column(i, j), grid_->Column(i, j) + grid_->nz(), taller.MutableColumn(i, j) + needed);
      }
    }
    *grid_ = std::move(taller);
    for (Bottom& b : bottoms_) {
      b.lowest_free += needed;
      if (b.floor_top != kNone) b.floor_top += needed;
    }
    report_->floor_layers_added = static_cast<std::size_t>(needed);
  }

  // Puts the floor under bottom b with its top face at index k_top (<= k_f) and frees
  // the band above it (not under a run capped too low for the robot: it still takes
  // part in its region's plane). Returns whether it did.
  bool AddFloor(const Bottom& b, int k_top) {
    if (b.capped_low) {
      ++report_->capped_bottoms;
      return false;
    }
    k_top = std::clamp(k_top, b.lowest_free - band_voxels_, b.lowest_free);
    if (k_top < 1) return false;
    Voxel* col = grid_->MutableColumn(b.i, b.j);
    if (col[k_top - 1] == Voxel::kFree) return false;  // observed free space stays free
    col[k_top - 1] = Voxel::kOccupied;
    for (int k = k_top; k < b.lowest_free; ++k) {
      if (col[k] == Voxel::kUnknown) {
        col[k] = Voxel::kFree;
        ++report_->floor_voxels_free;
      }
    }
    std::uint8_t& mark = (*marks_)[Col(b.i, b.j)];
    if (!(mark & kMarkInferredFloor)) ++report_->floor_columns;
    mark |= kMarkInferredFloor;
    return true;
  }

  double FloorHeight(int k_top) const { return (grid_->min_index()[2] + k_top) * r_; }

  // --floor Z: every unsupported bottom within the band above Z.
  void FloorAtHeight() {
    const int k_top = static_cast<int>(std::lround(rules_.floor_height_m / r_)) - grid_->min_index()[2];
    FloorRegion region;
    region.min_height_m = region.max_height_m = FloorHeight(k_top);
    region.plane = {0, 0, rules_.floor_height_m};
    for (const Bottom& b : bottoms_) {
      if (b.floor_top != kNone) continue;
      if (b.lowest_free < k_top || b.lowest_free - k_top > band_voxels_) continue;
      if (AddFloor(b, k_top)) Extend(&region, b.i, b.j);
    }
    if (region.columns > 0) report_->regions.push_back(region);
  }

  void Extend(FloorRegion* region, int i, int j) const {
    const double x = grid_->CentreOf(0, i), y = grid_->CentreOf(1, j);
    if (region->columns == 0) {
      region->min_xy_m = {x, y};
      region->max_xy_m = {x, y};
    }
    region->min_xy_m = {std::min(region->min_xy_m[0], x), std::min(region->min_xy_m[1], y)};
    region->max_xy_m = {std::max(region->max_xy_m[0], x), std::max(region->max_xy_m[1], y)};
    ++region->columns;
  }

  // The unsupported bottoms joined into regions (4-neighbour columns whose k_f differ by
  // at most the step threshold), each with its floor.
  void InferRegions() {
    const int nx = grid_->nx(), ny = grid_->ny();
    std::vector<std::size_t> members;
    int next_region = 0;
    for (std::size_t b0 = 0; b0 < bottoms_.size(); ++b0) {
      if (bottoms_[b0].region >= 0 || bottoms_[b0].floor_top != kNone) continue;
      const int id = next_region++;
      members.clear();
      std::deque<std::size_t> queue{b0};
      bottoms_[b0].region = id;
      while (!queue.empty()) {
        const std::size_t m = queue.front();
        queue.pop_front();
        members.push_back(m);
        const Bottom& b = bottoms_[m];
        for (const auto& d : kFour) {
          const int ii = b.i + d[0], jj = b.j + d[1];
          if (ii < 0 || jj < 0 || ii >= nx || jj >= ny) continue;
          const auto [lo, hi] = BottomsOf(ii, jj);
          for (std::size_t n = lo; n < hi; ++n) {
            Bottom& nb = bottoms_[n];
            if (nb.region >= 0 || nb.floor_top != kNone) continue;
            if (std::abs(nb.lowest_free - b.lowest_free) > join_voxels_) continue;
            nb.region = id;
            queue.push_back(n);
          }
        }
      }
      FloorRegion region = FloorUnder(members);
      if (region.columns > 0) report_->regions.push_back(region);
    }
    std::stable_sort(report_->regions.begin(), report_->regions.end(),
                     [](const FloorRegion& a, const FloorRegion& b) { return a.columns > b.columns; });
  }

  // d: the median height of the region's k_f above the observed floors beside it
  // (those between one voxel above and the band below), clamped to [0, band]; 0 with
  // none. Returns it in voxels and the number of samples.
  std::pair<int, std::size_t> OffsetOf(const std::vector<std::size_t>& members) const {
    std::vector<int> gaps;
    for (const std::size_t m : members) {
      const Bottom& b = bottoms_[m];
      for (const auto& d : kFour) {
        const int ii = b.i + d[0], jj = b.j + d[1];
        if (ii < 0 || jj < 0 || ii >= grid_->nx() || jj >= grid_->ny()) continue;
        const auto [lo, hi] = BottomsOf(ii, jj);
        for (std::size_t n = lo; n < hi; ++n) {
          if (bottoms_[n].floor_top == kNone) continue;
          const int gap = b.lowest_free - bottoms_[n].floor_top;
          if (gap >= -1 && gap <= band_voxels_ + 1) gaps.push_back(gap);
        }
      }
    }
    if (gaps.empty()) return {0, 0};
    std::nth_element(gaps.begin(), gaps.begin() + gaps.size() / 2, gaps.end());
    return {std::clamp(gaps[gaps.size() / 2], 0, band_voxels_), gaps.size()};
  }

  // The floor height under bottom b [m]: the lower boundary of the observed free space
  // around it, as a plane. Samples within kFloorWindowM: the k_f of the bottoms of b's
  // region (the floor lies at or below them) and the observed floors at heights b's
  // floor could have (between one voxel above its k_f and the band below). The least
  // squares plane is fitted, samples more than half a voxel above it are dropped and the
  // plane refitted until none is; its height at b's column. Too few samples, or all on
  // a line: b's own k_f.
  double LowerBoundaryAt(const Bottom& b) const {
    samples_.clear();
    const int w = window_voxels_, s = window_stride_;
    for (int dj = -w; dj <= w; dj += s) {
      for (int di = -w; di <= w; di += s) {
        if (di * di + dj * dj > w * w) continue;
        const int ii = b.i + di, jj = b.j + dj;
        if (ii < 0 || jj < 0 || ii >= grid_->nx() || jj >= grid_->ny()) continue;
        const auto [lo, hi] = BottomsOf(ii, jj);
        for (std::size_t n = lo; n < hi; ++n) {
          const Bottom& nb = bottoms_[n];
          int k = kNone;
          if (nb.region == b.region) {
            k = nb.lowest_free;
          } else if (nb.floor_top != kNone && nb.floor_top <= b.lowest_free + 1 &&
                     nb.floor_top >= b.lowest_free - band_voxels_ - 1) {
            k = nb.floor_top;
          }
          if (k != kNone) samples_.emplace_back(di * r_, dj * r_, FloorHeight(k));
        }
      }
    }
    const double own = FloorHeight(b.lowest_free);
    for (int pass = 0; pass < 8; ++pass) {
      if (samples_.size() < 3) return own;
      Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
      Eigen::Vector3d rhs = Eigen::Vector3d::Zero();
      for (const auto& p : samples_) {
        const Eigen::Vector3d row(p.x(), p.y(), 1.0);
        A += row * row.transpose();
        rhs += row * p.z();
      }
      if (std::abs(A.determinant()) < 1e-12 * std::pow(A.trace(), 3)) return own;
      const Eigen::Vector3d q = A.ldlt().solve(rhs);
      const std::size_t before = samples_.size();
      samples_.erase(std::remove_if(samples_.begin(), samples_.end(),
                                    [&](const Eigen::Vector3d& p) {
                                      return p.z() - (q[0] * p.x() + q[1] * p.y() + q[2]) > 0.5 * r_;
                                    }),
                     samples_.end());
      if (samples_.size() == before) return q[2];
    }
    return own;
  }

  // The floor under one region (conditioning.h, step 3): each bottom's floor on the lower
  // boundary of the free space around it, d below it. A bottom at most max_step_m above
  // that boundary is the floor's own relief (a 3 cm tile beside 0 cm ones), which a
  // plane cannot show and the robot rolls over: its floor lies d below its own k_f.
  FloorRegion FloorUnder(const std::vector<std::size_t>& members) {
    FloorRegion region;
    std::vector<Eigen::Vector3d> lowest_free;
    for (const std::size_t m : members) {
      const Bottom& b = bottoms_[m];
      lowest_free.emplace_back(grid_->CentreOf(0, b.i), grid_->CentreOf(1, b.j), FloorHeight(b.lowest_free));
    }
    const auto [offset_voxels, samples] = OffsetOf(members);
    region.floor_samples = samples;
    region.offset_m = offset_voxels * r_;
    FitPlane(lowest_free, &region);
    region.planar = members.size() >= 3 && region.plane_rms_m <= r_;
    for (const std::size_t m : members) {
      const Bottom& b = bottoms_[m];
      const double own = FloorHeight(b.lowest_free), boundary = LowerBoundaryAt(b);
      const double z = own - boundary <= max_step_m_ ? own : boundary;
      const int k_top = static_cast<int>(std::lround((z - region.offset_m) / r_)) - grid_->min_index()[2];
      if (!AddFloor(b, k_top)) continue;
      const double h = FloorHeight(std::clamp(k_top, b.lowest_free - band_voxels_, b.lowest_free));
      if (region.columns == 0) region.min_height_m = region.max_height_m = h;
      region.min_height_m = std::min(region.min_height_m, h);
      region.max_height_m = std::max(region.max_height_m, h);
      Extend(&region, b.i, b.j);
    }
    return region;
  }

  // The least-squares plane through points (W), its slope and RMS residual.
  static void FitPlane(const std::vector<Eigen::Vector3d>& floor, FloorRegion* region) {
    if (floor.size() < 3) return;
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    for (const auto& p : floor) mean += p;
    mean /= static_cast<double>(floor.size());
    Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
    Eigen::Vector3d b = Eigen::Vector3d::Zero();
    for (const auto& p : floor) {
      const Eigen::Vector3d row(p.x() - mean.x(), p.y() - mean.y(), 1.0);
      A += row * row.transpose();
      b += row * p.z();
    }
    if (std::abs(A.determinant()) < 1e-12) return;
    const Eigen::Vector3d q = A.ldlt().solve(b);
    double rss = 0;
    for (const auto& p : floor) rss += std::pow(p.z() - (q[0] * (p.x() - mean.x()) + q[1] * (p.y() - mean.y()) + q[2]), 2);
    region->plane = {q[0], q[1], q[2] - q[0] * mean.x() - q[1] * mean.y()};
    region->slope_deg = std::atan(std::hypot(q[0], q[1])) * 180.0 / M_PI;
    region->plane_rms_m = std::sqrt(rss / floor.size());
  }

  const ConditioningRules& rules_;
  VoxelGrid* grid_;
  std::vector<std::uint8_t>* marks_;
  ConditioningReport* report_;
  const double r_;
  const double max_step_m_;  // relief within it of the lower boundary is the floor's own
  const int band_voxels_;
  const int join_voxels_;    // the step threshold in voxels: joins bottoms into regions
  const int hole_voxels_;    // max_hole_m in voxels (at least 1)
  const int window_voxels_;  // kFloorWindowM in voxels
  const int window_stride_;
  const double robot_room_m_;  // robot height + clearance margin
  std::vector<Bottom> bottoms_;      // column by column, lowest first
  std::vector<std::size_t> first_;   // per column, its first bottom; one past the end last
  mutable std::vector<Eigen::Vector3d> samples_;  // LowerBoundaryAt's, kept to reuse the memory
};

}  // namespace

void InferFloor(const GroundRules& rules, VoxelGrid* grid, std::vector<std::uint8_t>* marks,
                ConditioningReport* report) {
  FloorInference(rules, grid, marks, report).Run();
}

}  // namespace capsule::maps::conditioning
