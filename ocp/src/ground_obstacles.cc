#include "capsule/ocp/ground_obstacles.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "plan_height.h"

namespace capsule::ocp {
namespace {

constexpr double kInfSquared = 1e20;

// d[q] = min_p (q - p)^2 + f[p] over one line of n entries `stride` apart (Felzenszwalb
// and Huttenlocher's lower envelope of parabolas), in place.
void LowerEnvelope(double* f, int n, int stride, std::vector<double>* d, std::vector<int>* v, std::vector<double>* z) {
  d->resize(n);
  v->resize(n);
  z->resize(n + 1);
  int k = -1;
  for (int q = 0; q < n; ++q) {
    const double fq = f[q * stride];
    if (fq >= kInfSquared) continue;
    double s = -kInfSquared;
    while (k >= 0) {
      const int p = (*v)[k];
      s = ((fq + q * q) - (f[p * stride] + p * p)) / (2.0 * (q - p));
      if (s > (*z)[k]) break;
      --k;
    }
    ++k;
    (*v)[k] = q;
    (*z)[k] = k == 0 ? -kInfSquared : s;
    (*z)[k + 1] = kInfSquared;
  }
  for (int q = 0, j = 0; q < n; ++q) {
    if (k < 0) {
      (*d)[q] = kInfSquared;
      continue;
    }
    while ((*z)[j + 1] < q) ++j;
    const int p = (*v)[j];
    (*d)[q] = (q - p) * (q - p) + f[p * stride];
  }
  for (int q = 0; q < n; ++q) f[q * stride] = (*d)[q];
}

// Squared distance (in columns) from every column to the nearest column with site[c].
std::vector<double> SquaredDistanceToSites(const std::vector<char>& site, bool want, int nx, int ny) {
  std::vector<double> f(site.size());
  for (size_t c = 0; c < site.size(); ++c) f[c] = (site[c] != 0) == want ? 0.0 : kInfSquared;
  std::vector<double> d, z;
  std::vector<int> v;
  for (int i = 0; i < nx; ++i) LowerEnvelope(f.data() + static_cast<size_t>(i) * ny, ny, 1, &d, &v, &z);
  for (int j = 0; j < ny; ++j) LowerEnvelope(f.data() + j, nx, ny, &d, &v, &z);
  return f;
}

}  // namespace

GroundObstacles::GroundObstacles(const maps::DistanceField& field, const std::vector<Eigen::Vector3d>& plan_path_W,
                                 const BodyBand& band, double reach_m)
    : r_(field.resolution_m()), sub_(std::max(1, static_cast<int>(std::ceil(field.resolution_m() / kCellM - 1e-9)))) {
  if (plan_path_W.empty()) throw std::invalid_argument("GroundObstacles: empty plan path");
  Eigen::Vector2d lo = plan_path_W.front().head<2>(), hi = lo;
  for (const auto& p : plan_path_W) {
    lo = lo.cwiseMin(p.head<2>());
    hi = hi.cwiseMax(p.head<2>());
  }
  const double widen = reach_m + kMaxDistanceM + 2 * r_;
  // Map columns aligned with the field's: local column a is the field's column a + first[0].
  const std::array<int, 3>& min_index = field.min_index();
  const std::array<int, 3>& size = field.size();
  const int first[2] = {static_cast<int>(std::floor((lo[0] - widen) / r_)) - min_index[0],
                        static_cast<int>(std::floor((lo[1] - widen) / r_)) - min_index[1]};
  const int mx = static_cast<int>(std::ceil((hi[0] - lo[0] + 2 * widen) / r_)) + 1;
  const int my = static_cast<int>(std::ceil((hi[1] - lo[1] + 2 * widen) / r_)) + 1;
  origin_ = Eigen::Vector2d((min_index[0] + first[0]) * r_, (min_index[1] + first[1]) * r_);
  std::vector<char> column(static_cast<size_t>(mx) * my, 0);
  const bool outside_blocks = field.policy() == maps::UnknownPolicy::kObstacle;
  for (int a = 0; a < mx; ++a) {
    for (int b = 0; b < my; ++b) {
      const int i = a + first[0], j = b + first[1];
      char& blocked = column[static_cast<size_t>(a) * my + b];
      if (i < 0 || j < 0 || i >= size[0] || j >= size[1]) {
        blocked = outside_blocks;
        continue;
      }
      const double x = origin_[0] + (a + 0.5) * r_, y = origin_[1] + (b + 0.5) * r_;
      const double z_g = PlanHeightAt(plan_path_W, x, y) - band.wheel_radius_m;
      // Voxel k spans [(min_index + k) r, (min_index + k + 1) r].
      const int k_lo = std::max(0, static_cast<int>(std::floor((z_g + band.step_m) / r_)) - min_index[2] - 1);
      const int k_hi = std::min(size[2] - 1, static_cast<int>(std::ceil((z_g + band.height_m) / r_)) - min_index[2] + 1);
      for (int k = k_lo; k <= k_hi && !blocked; ++k) {
        const double bottom = (min_index[2] + k) * r_, top = bottom + r_;
        if (top > z_g + band.step_m + r_ && bottom < z_g + band.height_m && field.AtVoxel(i, j, k) < 0) blocked = 1;
      }
    }
  }
  // The field's cells: each map column split into sub_ x sub_.
  cell_m_ = r_ / sub_;
  nx_ = mx * sub_;
  ny_ = my * sub_;
  blocked_.resize(static_cast<size_t>(nx_) * ny_);
  for (int a = 0; a < nx_; ++a) {
    for (int b = 0; b < ny_; ++b) {
      blocked_[static_cast<size_t>(a) * ny_ + b] = column[static_cast<size_t>(a / sub_) * my + b / sub_];
    }
  }
  const std::vector<double> to_blocked = SquaredDistanceToSites(blocked_, true, nx_, ny_);
  const std::vector<double> to_free = SquaredDistanceToSites(blocked_, false, nx_, ny_);
  // Outside: at least D_c - s sqrt(2) / 2 from every blocked cell; inside: at most
  // D_free - s / 2 deep (a point is at most |p - c| - s / 2 from the square round c).
  value_.resize(blocked_.size());
  for (size_t c = 0; c < blocked_.size(); ++c) {
    const double d2 = blocked_[c] ? to_free[c] : to_blocked[c];
    const double reach = blocked_[c] ? cell_m_ / 2 : cell_m_ * std::sqrt(2.0) / 2;
    const double bound =
        d2 >= kInfSquared ? kMaxDistanceM : std::min(std::sqrt(d2) * cell_m_ - reach, kMaxDistanceM);
    value_[c] = blocked_[c] ? -bound : bound;
  }
}

bool GroundObstacles::Blocked(double x_m, double y_m) const {
  const int a = static_cast<int>(std::floor((x_m - origin_[0]) / cell_m_));
  const int b = static_cast<int>(std::floor((y_m - origin_[1]) / cell_m_));
  if (a < 0 || b < 0 || a >= nx_ || b >= ny_) return false;
  return blocked_[static_cast<size_t>(a) * ny_ + b] != 0;
}

double GroundObstacles::Distance(const Eigen::Vector3d& p_W, Eigen::Vector3d* gradient_W) const {
  std::array<int, 2> i0{};
  std::array<std::array<double, 4>, 2> w{}, dw{};
  std::array<bool, 2> inside{};
  for (int axis = 0; axis < 2; ++axis) {
    const int n = axis == 0 ? nx_ : ny_;
    const double u_free = (p_W[axis] - origin_[axis]) / cell_m_ - 0.5;
    const double u = std::clamp(u_free, 0.0, n - 1.0);
    inside[axis] = u == u_free;
    i0[axis] = std::min(static_cast<int>(std::floor(u)), n - 2);
    const double t = u - i0[axis], t2 = t * t, t3 = t2 * t;
    w[axis] = {(-t3 + 2 * t2 - t) / 2, (3 * t3 - 5 * t2 + 2) / 2, (-3 * t3 + 4 * t2 + t) / 2, (t3 - t2) / 2};
    dw[axis] = {(-3 * t2 + 4 * t - 1) / 2, (9 * t2 - 10 * t) / 2, (-9 * t2 + 8 * t + 1) / 2, (3 * t2 - 2 * t) / 2};
  }
  double d = 0, gx = 0, gy = 0;
  for (int a = 0; a < 4; ++a) {
    const int i = std::clamp(i0[0] - 1 + a, 0, nx_ - 1);
    for (int b = 0; b < 4; ++b) {
      const int j = std::clamp(i0[1] - 1 + b, 0, ny_ - 1);
      const double v = value_[static_cast<size_t>(i) * ny_ + j];
      d += w[0][a] * w[1][b] * v;
      gx += dw[0][a] * w[1][b] * v;
      gy += w[0][a] * dw[1][b] * v;
    }
  }
  if (gradient_W) *gradient_W = Eigen::Vector3d(inside[0] ? gx / cell_m_ : 0.0, inside[1] ? gy / cell_m_ : 0.0, 0);  // constant past the grid
  return d;
}

}  // namespace capsule::ocp
