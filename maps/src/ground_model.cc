#include "capsule/maps/ground_model.h"

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include "capsule/formats/enum_names.h"
#include "capsule/maps/map_file.h"

namespace capsule::maps {
namespace {

constexpr double kRadToDeg = 180.0 / M_PI;
constexpr float kInf = std::numeric_limits<float>::infinity();
constexpr double kSlopeWindowVoxels = 10.0;
const double kFitConeTan = std::tan(30.0 * M_PI / 180.0);

// A disc of columns as rows (cheap to clip at the map border), sampled every
// `stride` columns when it is wide.
struct Window {
  struct Row {
    int dj;
    int di0, di1;  // inclusive
  };
  int stride = 1;
  std::vector<Row> rows;

  Window(double radius_m, double r, int stride_in) : stride(stride_in) {
    const int reach = static_cast<int>(std::floor(radius_m / r + 1e-9));
    for (int dj = -reach; dj <= reach; dj += 1) {
      if (dj % stride != 0) continue;
      const double dy = dj * r;
      const double half = std::sqrt(std::max(0.0, radius_m * radius_m + 1e-12 - dy * dy));
      int w = static_cast<int>(std::floor(half / r + 1e-9));
      w -= w % stride;
      rows.push_back({dj, -w, w});
    }
  }

  // Calls f(ii, jj, di, dj) for the window's columns inside an nx x ny map.
  template <class F>
  void ForEach(int i, int j, int nx, int ny, F&& f) const {
    for (const Row& row : rows) {
      const int jj = j + row.dj;
      if (jj < 0 || jj >= ny) continue;
      int lo = row.di0;
      while (i + lo < 0) lo += stride;
      const int hi = std::min(row.di1, nx - 1 - i);
      for (int di = lo; di <= hi; di += stride) f(i + di, jj, di, row.dj);
    }
  }
  // Calls g(di, dj) for every offset, inside the map or not.
  template <class G>
  void ForEachOffset(G&& g) const {
    for (const Row& row : rows) {
      for (int di = row.di0; di <= row.di1; di += stride) g(di, row.dj);
    }
  }
};

// Why a footprint column has no surface near the reference height.
CellClass UnmatchedReason(const VoxelGrid& grid, int i, int j, double h_m, UnknownPolicy policy) {
  const int k = grid.CellOf(2, h_m + 0.5 * grid.resolution_m());  // the voxel just above h
  if (!grid.Contains(i, j, 0)) return CellClass::kUnknown;
  const Voxel v = grid.StateOrUnknown(i, j, k);
  if (v == Voxel::kOccupied) return CellClass::kNoClearance;
  if (v == Voxel::kUnknown && policy == UnknownPolicy::kObstacle) return CellClass::kUnknown;
  return CellClass::kStep;  // free space at h: the ground drops away
}

int Rank(CellClass c) {
  switch (c) {
    case CellClass::kUnknown: return 4;
    case CellClass::kNoClearance: return 3;
    case CellClass::kStep: return 2;
    case CellClass::kTooSteep: return 1;
    case CellClass::kTraversable: return 0;
  }
  return 0;
}

}  // namespace

constexpr formats::EnumNames<CellClass, 5> kCellClassNames{{
    {CellClass::kTraversable, "traversable"}, {CellClass::kTooSteep, "too_steep"}, {CellClass::kStep, "step"},
    {CellClass::kNoClearance, "no_clearance"}, {CellClass::kUnknown, "unknown"}}};

const char* ToString(CellClass c) { return formats::NameOf(kCellClassNames, c, "?"); }

std::string GroundSummary::Report() const {
  std::ostringstream s;
  s << "ground: " << surfaces << " surfaces in " << columns_with_ground << " of " << columns
    << " columns (" << multi_level_columns << " with several levels)\n";
  for (int c = 0; c < kCellClassCount; ++c) {
    s << "  " << ToString(static_cast<CellClass>(c)) << ": " << per_class[c] << "\n";
  }
  return s.str();
}

namespace {

// The sums of the least-squares plane z = h + c + a dx + b dy over a surface's fit window:
// offsets in cells (x, y) and metres (z) until Solve.
struct PlaneSums {
  double n = 0, sx = 0, sy = 0, sz = 0, sxx = 0, sxy = 0, syy = 0, sxz = 0, syz = 0, szz = 0;
};

// The plane fit's window and the tables that make it cheap: at least kSlopeWindowVoxels
// voxels in radius, since a plane fitted to heights quantised to r over a radius R has a
// slope error of about +-0.5 degree at R = 10 r and several degrees at R = 2.5 r; sampled
// so that about 10 samples span its radius.
class PlaneFitWindow {
 public:
  PlaneFitWindow(double footprint_radius_m, double r, int nx, int ny, const std::vector<std::uint32_t>& column_start,
                 const std::vector<Surface>& surfaces)
      : nx_(nx),
        ny_(ny),
        reach_(static_cast<int>(std::floor(std::max(footprint_radius_m, kSlopeWindowVoxels * r) / r + 1e-9))),
        window_(std::max(footprint_radius_m, kSlopeWindowVoxels * r), r, std::max(1, reach_ / 10)),
        column_start_(column_start) {
    // Height tolerance of the fit at each offset: r + d tan 30deg.
    tol_.resize(static_cast<std::size_t>(2 * reach_ + 1) * (2 * reach_ + 1));
    window_.ForEachOffset([&](int di, int dj) {
      tol_[TolIndex(di, dj)] = static_cast<float>(r + kFitConeTan * std::hypot(di * r, dj * r));
    });
    heights_.resize(surfaces.size());
    for (std::size_t s = 0; s < surfaces.size(); ++s) heights_[s] = surfaces[s].height_m;
    // Per column: its height when it has exactly one surface, else NaN; and per map row a
    // prefix count of the columns with several surfaces.
    single_height_.assign(static_cast<std::size_t>(nx_) * ny_, std::numeric_limits<float>::quiet_NaN());
    multi_prefix_.assign(static_cast<std::size_t>(ny_) * (nx_ + 1), 0);
    for (int j = 0; j < ny_; ++j) {
      for (int i = 0; i < nx_; ++i) {
        const std::size_t c = Col(i, j);
        const std::uint32_t count = column_start_[c + 1] - column_start_[c];
        if (count == 1) single_height_[c] = heights_[column_start_[c]];
        const std::size_t p = static_cast<std::size_t>(j) * (nx_ + 1) + i;
        multi_prefix_[p + 1] = multi_prefix_[p] + (count >= 2 ? 1 : 0);
      }
    }
  }

  // The sums over the window of the surface at height h in column (i, j): each column's
  // surface nearest in height to h if within r + d tan 30deg.
  PlaneSums Sums(int i, int j, double h) const {
    PlaneSums s;
    const float hf = static_cast<float>(h);
    for (const Window::Row& row : window_.rows) {
      const int jj = j + row.dj;
      if (jj < 0 || jj >= ny_) continue;
      int lo = row.di0;
      while (i + lo < 0) lo += window_.stride;
      const int hi = std::min(row.di1, nx_ - 1 - i);
      if (lo > hi) continue;
      const float* hrow = single_height_.data() + Col(i, jj);
      const float* trow = tol_.data() + TolIndex(0, row.dj);
      // Columns with one surface: branch-free (NaN marks the others and fails the test).
      float rn = 0, rsx = 0, rsz = 0, rsxx = 0, rsxz = 0, rszz = 0;
      for (int di = lo; di <= hi; di += window_.stride) {
        const float d = hrow[di] - hf;
        const bool ok = std::abs(d) <= trow[di];
        const float w = ok ? 1.0f : 0.0f;
        const float x = static_cast<float>(di);
        const float wd = ok ? d : 0.0f;
        rn += w; rsx += w * x; rsz += wd; rsxx += w * x * x; rsxz += x * wd; rszz += wd * wd;
      }
      // Columns with several surfaces: the nearest in height within the cone.
      const std::size_t row0 = static_cast<std::size_t>(jj) * (nx_ + 1);
      if (multi_prefix_[row0 + i + hi + 1] != multi_prefix_[row0 + i + lo]) {
        for (int di = lo; di <= hi; di += window_.stride) {
          const std::size_t cc = Col(i + di, jj);
          const std::uint32_t s0 = column_start_[cc], s1 = column_start_[cc + 1];
          if (s1 - s0 < 2) continue;
          float best = trow[di] + 1;
          for (std::uint32_t t = s0; t < s1; ++t) {
            const float d = heights_[t] - hf;
            if (std::abs(d) < std::abs(best)) best = d;
          }
          if (std::abs(best) > trow[di]) continue;
          const float x = static_cast<float>(di);
          rn += 1; rsx += x; rsz += best; rsxx += x * x; rsxz += x * best; rszz += best * best;
        }
      }
      const double y = row.dj;
      s.n += rn; s.sx += rsx; s.sz += rsz; s.sxx += rsxx; s.sxz += rsxz; s.szz += rszz;
      s.sy += y * rn; s.syy += y * y * rn; s.sxy += y * rsx; s.syz += y * rsz;
    }
    return s;
  }

 private:
  std::size_t Col(int i, int j) const { return static_cast<std::size_t>(j) * nx_ + i; }
  std::size_t TolIndex(int di, int dj) const {
    return static_cast<std::size_t>(dj + reach_) * (2 * reach_ + 1) + (di + reach_);
  }

  int nx_, ny_;
  int reach_;
  Window window_;
  const std::vector<std::uint32_t>& column_start_;
  std::vector<float> tol_;
  std::vector<float> heights_;
  std::vector<float> single_height_;
  std::vector<std::uint32_t> multi_prefix_;
};

// The plane through the sums (metres), its slope and roughness, into surf.
void SolvePlane(PlaneSums s, double r, Surface* surf) {
  s.sx *= r; s.sy *= r; s.sxx *= r * r; s.sxy *= r * r; s.syy *= r * r; s.sxz *= r; s.syz *= r;
  // Solve [sxx sxy sx; sxy syy sy; sx sy n] [a b c]' = [sxz syz sz]'.
  Eigen::Matrix3d A;
  A << s.sxx, s.sxy, s.sx, s.sxy, s.syy, s.sy, s.sx, s.sy, s.n;
  const Eigen::Vector3d rhs(s.sxz, s.syz, s.sz);
  double a = 0, b = 0, c0 = 0;
  if (s.n >= 3 && std::abs(A.determinant()) > 1e-12 * std::pow(r, 4) * s.n * s.n) {
    const Eigen::Vector3d x = A.ldlt().solve(rhs);
    a = x[0]; b = x[1]; c0 = x[2];
  } else if (s.n >= 1) {
    c0 = s.sz / s.n;
  }
  // Residual sum of squares sum (dz - a dx - b dy - c)^2, expanded into the sums.
  const double rss = std::max(0.0, s.szz - 2 * (a * s.sxz + b * s.syz + c0 * s.sz) + a * a * s.sxx +
                                       2 * a * b * s.sxy + b * b * s.syy + 2 * a * c0 * s.sx +
                                       2 * b * c0 * s.sy + c0 * c0 * s.n);
  surf->gradient_x = static_cast<float>(a);
  surf->gradient_y = static_cast<float>(b);
  surf->slope_deg = static_cast<float>(std::atan(std::hypot(a, b)) * kRadToDeg);
  surf->roughness_m = static_cast<float>(s.n > 0 ? std::sqrt(rss / s.n) : 0.0);
}

}  // namespace

// The constructor's steps, in order: surfaces and clearance column by column; the plane
// fit and the footprint's support and clearance; the steps to the 4 neighbours; the
// footprint step and the class.
class GroundModel::Builder {
 public:
  Builder(GroundModel& model, const VoxelGrid& grid)
      : m_(model),
        grid_(grid),
        r_(model.resolution_m_),
        support_policy_(model.rules_.unknown_roll == RollUnknown::kFree ? UnknownPolicy::kFree
                                                                        : UnknownPolicy::kObstacle),
        clearance_policy_(model.rules_.unknown_roll == RollUnknown::kObstacle ? UnknownPolicy::kObstacle
                                                                              : UnknownPolicy::kFree),
        // The footprint disc (every second column when it is more than 12 voxels wide: a
        // step shows in both columns beside it, so it cannot fall between samples).
        footprint_(model.rules_.footprint_radius_m, r_,
                   static_cast<int>(std::floor(model.rules_.footprint_radius_m / r_ + 1e-9)) > 12 ? 2 : 1) {}

  void Build() {
    FindSurfaces();
    if (m_.surfaces_.empty()) {
      throw MapFileError("map has no ground: no occupied voxel with open space above it");
    }
    FitPlanesAndSupport();
    ComputeSteps();
    Classify();
  }

 private:
  // 1. Surfaces and clearance, column by column.
  void FindSurfaces() {
    const int nz = grid_.nz();
    const std::size_t columns = static_cast<std::size_t>(m_.nx_) * m_.ny_;
    m_.column_start_.assign(columns + 1, 0);
    m_.column_known_.assign(columns, 0);
    for (int j = 0; j < m_.ny_; ++j) {
      for (int i = 0; i < m_.nx_; ++i) {
        const std::size_t c = m_.Col(i, j);
        m_.column_start_[c] = static_cast<std::uint32_t>(m_.surfaces_.size());
        const Voxel* col = grid_.voxels().data() + grid_.Index(i, j, 0);
        bool known = false;
        for (int k = 0; k < nz; ++k) {
          if (col[k] != Voxel::kUnknown) known = true;
          if (col[k] != Voxel::kOccupied) continue;
          const Voxel above = k + 1 < nz ? col[k + 1] : Voxel::kUnknown;
          if (VoxelGrid::Blocked(above, support_policy_)) continue;
          int run = 0;
          while (k + 1 + run < nz && !VoxelGrid::Blocked(col[k + 1 + run], clearance_policy_)) ++run;
          const bool reaches_top = k + 1 + run >= nz;
          Surface s{};
          s.height_m = static_cast<float>(grid_.CentreOf(2, k) + 0.5 * r_);
          s.clearance_m =
              reaches_top && clearance_policy_ == UnknownPolicy::kFree ? kInf : static_cast<float>(run * r_);
          const Voxel bound = reaches_top ? Voxel::kUnknown : col[k + 1 + run];
          clearance_ends_unknown_.push_back(bound == Voxel::kUnknown);
          m_.surfaces_.push_back(s);
        }
        m_.column_known_[c] = known;
      }
    }
    m_.column_start_[columns] = static_cast<std::uint32_t>(m_.surfaces_.size());
  }

  // 2. Plane fit and roughness over the fit window; support and clearance over the footprint.
  void FitPlanesAndSupport() {
    const PlaneFitWindow fit(m_.rules_.footprint_radius_m, r_, m_.nx_, m_.ny_, m_.column_start_, m_.surfaces_);
    support_class_.assign(m_.surfaces_.size(), 0);
    for (int j = 0; j < m_.ny_; ++j) {
      for (int i = 0; i < m_.nx_; ++i) {
        const std::size_t c = m_.Col(i, j);
        for (std::uint32_t s = m_.column_start_[c]; s < m_.column_start_[c + 1]; ++s) {
          Surface& surf = m_.surfaces_[s];
          const double h = surf.height_m;
          const PlaneSums sums = fit.Sums(i, j, h);
          const CellClass support = SupportClass(i, j, h);
          SolvePlane(sums, r_, &surf);
          support_class_[s] = static_cast<std::uint8_t>(support);
        }
      }
    }
  }

  // The worst class the footprint's columns give the surface at height h in (i, j): a
  // column without a surface near h, or too little clearance above the footprint.
  CellClass SupportClass(int i, int j, double h) const {
    const double needed_clearance = m_.rules_.robot_height_m + m_.rules_.clearance_margin_m;
    CellClass worst = CellClass::kTraversable;
    float min_clearance = kInf;
    bool clearance_unknown = false;
    footprint_.ForEachOffset([&](int di, int dj) {
      const int ii = i + di, jj = j + dj;
      std::optional<std::uint32_t> m;
      if (ii >= 0 && jj >= 0 && ii < m_.nx_ && jj < m_.ny_) m = m_.Match(ii, jj, h);
      if (!m) {
        const CellClass why = ii >= 0 && jj >= 0 && ii < m_.nx_ && jj < m_.ny_
                                  ? UnmatchedReason(grid_, ii, jj, h, support_policy_)
                                  : CellClass::kUnknown;
        if (Rank(why) > Rank(worst)) worst = why;
        return;
      }
      const Surface& t = m_.surfaces_[*m];
      if (t.clearance_m < min_clearance) {
        min_clearance = t.clearance_m;
        clearance_unknown = clearance_ends_unknown_[*m] != 0;
      }
    });
    if (min_clearance < needed_clearance) {
      const CellClass why = clearance_unknown ? CellClass::kUnknown : CellClass::kNoClearance;
      if (Rank(why) > Rank(worst)) worst = why;
    }
    return worst;
  }

  // 3. Steps to the 4 neighbours, against each surface's own plane.
  void ComputeSteps() {
    const int four[4][2] = {{1, 0}, {-1, 0}, {0, 1}, {0, -1}};
    for (int j = 0; j < m_.ny_; ++j) {
      for (int i = 0; i < m_.nx_; ++i) {
        const std::size_t c = m_.Col(i, j);
        for (std::uint32_t s = m_.column_start_[c]; s < m_.column_start_[c + 1]; ++s) {
          Surface& surf = m_.surfaces_[s];
          double step = 0;
          for (const auto& d : four) {
            const int ii = i + d[0], jj = j + d[1];
            if (ii < 0 || jj < 0 || ii >= m_.nx_ || jj >= m_.ny_) continue;
            const std::optional<std::uint32_t> m = m_.Match(ii, jj, surf.height_m);
            if (!m) continue;
            const double predicted = surf.gradient_x * d[0] * r_ + surf.gradient_y * d[1] * r_;
            step = std::max(step, std::abs(m_.surfaces_[*m].height_m - surf.height_m - predicted));
          }
          surf.step_m = static_cast<float>(step);
        }
      }
    }
  }

  // 4. Footprint step and the class, and the summary.
  void Classify() {
    GroundSummary& summary = m_.summary_;
    summary.columns = static_cast<std::size_t>(m_.nx_) * m_.ny_;
    for (int j = 0; j < m_.ny_; ++j) {
      for (int i = 0; i < m_.nx_; ++i) {
        const std::size_t c = m_.Col(i, j);
        const std::uint32_t count = m_.column_start_[c + 1] - m_.column_start_[c];
        if (count > 0) ++summary.columns_with_ground;
        if (count > 1) ++summary.multi_level_columns;
        for (std::uint32_t s = m_.column_start_[c]; s < m_.column_start_[c + 1]; ++s) {
          Surface& surf = m_.surfaces_[s];
          float worst_step = 0;
          footprint_.ForEach(i, j, m_.nx_, m_.ny_, [&](int ii, int jj, int, int) {
            const std::optional<std::uint32_t> m = m_.Match(ii, jj, surf.height_m);
            if (m) worst_step = std::max(worst_step, m_.surfaces_[*m].step_m);
          });
          surf.footprint_step_m = worst_step;
          CellClass cls = static_cast<CellClass>(support_class_[s]);
          auto raise = [&cls](CellClass why) {
            if (Rank(why) > Rank(cls)) cls = why;
          };
          if (worst_step > m_.step_threshold_m_) raise(CellClass::kStep);
          if (surf.slope_deg > m_.rules_.max_slope_deg) raise(CellClass::kTooSteep);
          surf.cell_class = cls;
          ++summary.per_class[static_cast<int>(cls)];
        }
      }
    }
    summary.surfaces = m_.surfaces_.size();
  }

  GroundModel& m_;
  const VoxelGrid& grid_;
  const double r_;
  // Unknown space as the space above an occupied voxel (whether it is ground) and as
  // the clearance above a surface (GroundRules::unknown_roll).
  const UnknownPolicy support_policy_;
  const UnknownPolicy clearance_policy_;
  const Window footprint_;
  std::vector<std::uint8_t> clearance_ends_unknown_;  // per surface: its clearance ends in unknown space
  std::vector<std::uint8_t> support_class_;           // per surface: the CellClass of step 2
};

GroundModel::GroundModel(const VoxelGrid& grid, const GroundRules& rules)
    : rules_(rules),
      resolution_m_(grid.resolution_m()),
      min_index_(grid.min_index()),
      nx_(grid.nx()),
      ny_(grid.ny()),
      match_window_m_(rules.footprint_radius_m + grid.resolution_m()),
      step_threshold_m_(rules.max_step_m + grid.resolution_m()) {
  Builder(*this, grid).Build();
}

std::optional<std::uint32_t> GroundModel::Match(int i, int j, double h_m) const {
  return Match(i, j, h_m, match_window_m_);
}

std::optional<std::uint32_t> GroundModel::Match(int i, int j, double h_m, double window_m) const {
  const std::size_t c = Col(i, j);
  std::optional<std::uint32_t> best;
  double best_d = window_m;
  for (std::uint32_t s = column_start_[c]; s < column_start_[c + 1]; ++s) {
    const double d = std::abs(surfaces_[s].height_m - h_m);
    if (d <= best_d) {
      best_d = d;
      best = s;
    }
  }
  return best;
}

std::optional<std::array<int, 2>> GroundModel::ColumnAt(double x_m, double y_m) const {
  const int i = static_cast<int>(std::floor(x_m / resolution_m_)) - min_index_[0];
  const int j = static_cast<int>(std::floor(y_m / resolution_m_)) - min_index_[1];
  if (i < 0 || j < 0 || i >= nx_ || j >= ny_) return std::nullopt;
  return std::array<int, 2>{i, j};
}

int GroundModel::SurfaceCount(int i, int j) const {
  const std::size_t c = Col(i, j);
  return static_cast<int>(column_start_[c + 1] - column_start_[c]);
}

SurfaceId GroundModel::FirstSurface(int i, int j) const { return {column_start_[Col(i, j)]}; }

std::vector<SurfaceId> GroundModel::SurfacesAt(double x_m, double y_m) const {
  std::vector<SurfaceId> out;
  const auto col = ColumnAt(x_m, y_m);
  if (!col) return out;
  const std::size_t c = Col((*col)[0], (*col)[1]);
  for (std::uint32_t s = column_start_[c]; s < column_start_[c + 1]; ++s) out.push_back({s});
  return out;
}

std::array<int, 2> GroundModel::ColumnOf(SurfaceId id) const {
  // column_start_ is sorted: the column is the last start <= id.
  const auto it = std::upper_bound(column_start_.begin(), column_start_.end(), id.value);
  const std::size_t c = static_cast<std::size_t>(it - column_start_.begin()) - 1;
  return {static_cast<int>(c % nx_), static_cast<int>(c / nx_)};
}

Eigen::Vector3d GroundModel::PointOf(SurfaceId id) const {
  const auto col = ColumnOf(id);
  return {ColumnX(col[0]), ColumnY(col[1]), surfaces_[id.value].height_m};
}

std::optional<SurfaceId> GroundModel::SurfaceUnder(const Eigen::Vector3d& p_W, double max_gap_m) const {
  const auto col = ColumnAt(p_W.x(), p_W.y());
  if (!col) return std::nullopt;
  const std::size_t c = Col((*col)[0], (*col)[1]);
  std::optional<SurfaceId> best;
  for (std::uint32_t s = column_start_[c]; s < column_start_[c + 1]; ++s) {
    const double h = surfaces_[s].height_m;
    if (h <= p_W.z() + 0.5 * resolution_m_ && p_W.z() - h <= max_gap_m) best = SurfaceId{s};
  }
  return best;
}

std::array<NeighbourStep, 8> GroundModel::NeighbourSteps(SurfaceId id) const {
  std::array<NeighbourStep, 8> out{};
  const Surface& s = surfaces_[id.value];
  const auto col = ColumnOf(id);
  int n = 0;
  for (int dj = -1; dj <= 1; ++dj) {
    for (int di = -1; di <= 1; ++di) {
      if (di == 0 && dj == 0) continue;
      NeighbourStep& step = out[n++];
      step.di = di;
      step.dj = dj;
      const int ii = col[0] + di, jj = col[1] + dj;
      if (ii < 0 || jj < 0 || ii >= nx_ || jj >= ny_) continue;
      const std::optional<std::uint32_t> m = Match(ii, jj, s.height_m);
      if (!m) continue;
      step.to = SurfaceId{*m};
      step.dz_m = surfaces_[*m].height_m - s.height_m;
      step.step_m = std::abs(step.dz_m - s.gradient_x * di * resolution_m_ - s.gradient_y * dj * resolution_m_);
    }
  }
  return out;
}

NeighbourList GroundModel::Neighbours(SurfaceId id) const {
  NeighbourList out;
  const Surface& s = surfaces_[id.value];
  if (s.cell_class != CellClass::kTraversable) return out;
  const auto col = ColumnOf(id);
  const double r = resolution_m_;
  for (int dj = -1; dj <= 1; ++dj) {
    for (int di = -1; di <= 1; ++di) {
      if (di == 0 && dj == 0) continue;
      const int ii = col[0] + di, jj = col[1] + dj;
      if (ii < 0 || jj < 0 || ii >= nx_ || jj >= ny_) continue;
      const std::optional<std::uint32_t> m = Match(ii, jj, s.height_m);
      if (!m) continue;
      const Surface& t = surfaces_[*m];
      if (t.cell_class != CellClass::kTraversable) continue;
      const double dx = di * r, dy = dj * r;
      const double dz = t.height_m - s.height_m;
      if (std::abs(dz - s.gradient_x * dx - s.gradient_y * dy) > step_threshold_m_) continue;
      const double dist = std::hypot(dx, dy);
      const double grade = (0.5 * (s.gradient_x + t.gradient_x) * dx + 0.5 * (s.gradient_y + t.gradient_y) * dy) / dist;
      out.edges[out.count++] = {SurfaceId{*m}, dz, dist, std::atan(grade) * kRadToDeg};
    }
  }
  return out;
}

}  // namespace capsule::maps
