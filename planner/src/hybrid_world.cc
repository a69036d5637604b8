#include "capsule/planner/hybrid_world.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "world_rules.h"

namespace capsule::planner {

using formats::Mode;

namespace {

constexpr int kDirs[8][2] = {{1, 0}, {1, 1}, {0, 1}, {-1, 1}, {-1, 0}, {-1, -1}, {0, -1}, {1, -1}};
constexpr std::uint16_t kComputed = 1u << 8;
constexpr double kInf = std::numeric_limits<double>::infinity();
// A wheel state's z matches its surface within this [m] (heights are floats).
constexpr double kHeightTolM = 1e-4;

int DirIndex(int di, int dj) {
  for (int d = 0; d < 8; ++d) {
    if (kDirs[d][0] == di && kDirs[d][1] == dj) return d;
  }
  return -1;
}

bool Near(const Eigen::Vector3d& p, const std::vector<Eigen::Vector3d>& points) {
  for (const auto& q : points) {
    if ((p - q).norm() < 1e-6) return true;
  }
  return false;
}

}  // namespace

HybridWorld::HybridWorld(const maps::GroundModel& ground, const maps::DistanceField& field, const CostModel& model,
                         std::vector<QuietZone> quiet, const HybridOptions& options)
    : ground_(ground),
      field_(field),
      model_(model),
      quiet_(std::move(quiet)),
      options_(options),
      r_(field.resolution_m()) {
  robot_radius_m_ = RobotRadius(ground.rules());
  margin_m_ = r_ / 4;
  half_diag_m_ = r_ * std::sqrt(3.0) / 2;
  for (int a = 0; a < 3; ++a) {
    lower_m_[a] = field.min_index()[a] * r_;
    upper_m_[a] = (field.min_index()[a] + field.size()[a]) * r_;
  }
  for (std::uint32_t v = 0; v < ground.surface_count(); ++v) {
    const maps::SurfaceId id{v};
    if (ground.surface(id).cell_class != maps::CellClass::kTraversable) continue;
    traversable_.push_back(id);
  }
  const std::size_t n = ground.surface_count();
  joins_.reset(new std::atomic<std::uint16_t>[n]);
  rise_.reset(new std::atomic<double>[n]);
  for (std::size_t k = 0; k < n; ++k) {
    joins_[k].store(0, std::memory_order_relaxed);
    rise_[k].store(std::numeric_limits<double>::quiet_NaN(), std::memory_order_relaxed);
  }
}

const std::vector<maps::SurfaceId>& HybridWorld::edges() const {
  if (edges_done_) return edges_;
  // An edge: some neighbouring column holds no traversable surface within the step
  // threshold (+ one voxel for the slope) of this one's height; columns whose
  // footprint reaches past the map border (not traversable for that reason alone) do
  // not count. Heights and classes only, so it stays cheap on a 200 m map.
  const int border = static_cast<int>(std::ceil(robot_radius_m_ / r_)) + 1;
  const double tol = ground_.step_threshold_m() + r_;
  for (const maps::SurfaceId id : traversable_) {
    const auto c = ground_.ColumnOf(id);
    const double h = ground_.surface(id).height_m;
    for (int d = 0; d < 8; ++d) {
      const int i = c[0] + kDirs[d][0], j = c[1] + kDirs[d][1];
      if (i < border || j < border || i >= ground_.nx() - border || j >= ground_.ny() - border) continue;
      bool joined = false;
      const maps::SurfaceId first = ground_.FirstSurface(i, j);
      for (int q = 0; q < ground_.SurfaceCount(i, j) && !joined; ++q) {
        const maps::Surface& n = ground_.surface(maps::SurfaceId{first.value + static_cast<std::uint32_t>(q)});
        joined = n.cell_class == maps::CellClass::kTraversable && std::abs(n.height_m - h) <= tol;
      }
      if (!joined) {
        edges_.push_back(id);
        break;
      }
    }
  }
  edges_done_ = true;
  return edges_;
}

double HybridWorld::Clearance(const Eigen::Vector3d& p_W) const {
  const auto& s = field_.size();
  const auto& mi = field_.min_index();
  std::array<int, 3> i0;
  for (int a = 0; a < 3; ++a) {
    if (!(p_W[a] >= lower_m_[a] && p_W[a] <= upper_m_[a])) return -kInf;
    const double u = p_W[a] / r_ - mi[a] - 0.5;
    i0[a] = std::clamp(static_cast<int>(std::floor(u)), 0, std::max(0, s[a] - 2));
  }
  double best = -kInf;
  for (int di = 0; di < 2 && i0[0] + di < s[0]; ++di) {
    for (int dj = 0; dj < 2 && i0[1] + dj < s[1]; ++dj) {
      for (int dk = 0; dk < 2 && i0[2] + dk < s[2]; ++dk) {
        const int i = i0[0] + di, j = i0[1] + dj, k = i0[2] + dk;
        best = std::max(best, field_.AtVoxel(i, j, k) - (p_W - field_.Centre(i, j, k)).norm());
      }
    }
  }
  return best - half_diag_m_;
}

std::optional<maps::SurfaceId> HybridWorld::SurfaceOf(const HybridState& s) const {
  if (s.mode != Mode::kWheel) return std::nullopt;
  const auto col = ground_.ColumnAt(s.p_W.x(), s.p_W.y());
  if (!col) return std::nullopt;
  const int count = ground_.SurfaceCount((*col)[0], (*col)[1]);
  const maps::SurfaceId first = ground_.FirstSurface((*col)[0], (*col)[1]);
  for (int q = 0; q < count; ++q) {
    const maps::SurfaceId id{first.value + static_cast<std::uint32_t>(q)};
    const maps::Surface& sf = ground_.surface(id);
    if (sf.cell_class != maps::CellClass::kTraversable) continue;
    if (std::abs(static_cast<double>(sf.height_m) + model_.wheel_radius_m() - s.p_W.z()) < kHeightTolM) return id;
  }
  return std::nullopt;
}

HybridState HybridWorld::WheelState(maps::SurfaceId id, double x_m, double y_m) const {
  return {Eigen::Vector3d(x_m, y_m, static_cast<double>(ground_.surface(id).height_m) + model_.wheel_radius_m()),
          Mode::kWheel};
}

bool HybridWorld::Valid(const HybridState& s) const {
  if (s.mode == Mode::kWheel) {
    if (!options_.roll && !Near(s.p_W, options_.takeoff_only)) return false;
    if (!SurfaceOf(s)) return false;
  } else if (s.mode == Mode::kAir) {
    if (!options_.fly) return false;
    if (Clearance(s.p_W) < robot_radius_m_ + margin_m_) return false;
  } else {
    return false;
  }
  return QuietPiece(s.mode, s.p_W, s.p_W);
}

std::uint16_t HybridWorld::ForwardJoins(maps::SurfaceId id) const {
  std::uint16_t m = joins_[id.value].load(std::memory_order_relaxed);
  if (m & kComputed) return m;
  m = kComputed;
  // GroundModel::Neighbours' join rule (a traversable surface at a step within the
  // threshold, from a traversable one) from NeighbourSteps, which skips the edges'
  // grades (an atan each): the first walk over a 200 m map fills ~10^6 of these.
  if (ground_.surface(id).cell_class == maps::CellClass::kTraversable) {
    for (const maps::NeighbourStep& step : ground_.NeighbourSteps(id)) {
      if (!step.to || ground_.surface(*step.to).cell_class != maps::CellClass::kTraversable) continue;
      if (step.step_m > ground_.step_threshold_m()) continue;
      const int d = DirIndex(step.di, step.dj);
      if (d >= 0) m |= static_cast<std::uint16_t>(1u << d);
    }
  }
  joins_[id.value].store(m, std::memory_order_relaxed);
  return m;
}

std::optional<maps::SurfaceId> HybridWorld::Step(maps::SurfaceId from, int i, int j, int di, int dj) const {
  const int d = DirIndex(di, dj);
  if (d < 0 || !(ForwardJoins(from) & (1u << d))) return std::nullopt;
  const int ti = i + di, tj = j + dj;
  std::optional<maps::SurfaceId> to;
  if (ground_.SurfaceCount(ti, tj) == 1) {
    to = ground_.FirstSurface(ti, tj);
  } else {
    const maps::NeighbourList nl = ground_.Neighbours(from);
    for (int e = 0; e < nl.count; ++e) {
      const auto t = ground_.ColumnOf(nl.edges[e].to);
      if (t[0] == ti && t[1] == tj) to = nl.edges[e].to;
    }
  }
  if (!to || !(ForwardJoins(*to) & (1u << ((d + 4) % 8)))) return std::nullopt;
  return to;
}

template <typename Visit>
bool HybridWorld::WalkWheel(maps::SurfaceId sa, const HybridState& a, const Eigen::Vector2d& b_xy, double stop_t,
                            maps::SurfaceId* last, Visit&& visit) const {
  const auto c = ground_.ColumnOf(sa);
  int i = c[0], j = c[1];
  const double x0 = a.p_W.x(), y0 = a.p_W.y();
  const double dx = b_xy.x() - x0, dy = b_xy.y() - y0;
  const auto& mi = field_.min_index();
  const int sx = dx > 0 ? 1 : (dx < 0 ? -1 : 0);
  const int sy = dy > 0 ? 1 : (dy < 0 ? -1 : 0);
  double tx = sx == 0 ? kInf : ((mi[0] + i + (sx > 0 ? 1 : 0)) * r_ - x0) / dx;
  double ty = sy == 0 ? kInf : ((mi[1] + j + (sy > 0 ? 1 : 0)) * r_ - y0) / dy;
  const double ddx = sx == 0 ? kInf : r_ / std::abs(dx);
  const double ddy = sy == 0 ? kInf : r_ / std::abs(dy);
  const double end_t = std::min(1.0, stop_t);
  double t_in = 0;
  maps::SurfaceId cur = sa;
  for (;;) {
    const double t_out = std::min({tx, ty, 1.0});
    visit(cur, t_in, t_out);
    if (t_out >= end_t) break;
    int di = 0, dj = 0;
    if (std::abs(tx - ty) < 1e-12) {
      di = sx, dj = sy;
      tx += ddx, ty += ddy;
    } else if (tx < ty) {
      di = sx;
      tx += ddx;
    } else {
      dj = sy;
      ty += ddy;
    }
    const auto next = Step(cur, i, j, di, dj);
    if (!next) {
      *last = cur;
      return false;
    }
    cur = *next;
    i += di, j += dj;
    t_in = t_out;
  }
  *last = cur;
  return true;
}

double HybridWorld::TakeoffRise(maps::SurfaceId id) const {
  const double cached = rise_[id.value].load(std::memory_order_relaxed);
  if (!std::isnan(cached)) return cached;
  const auto col = ground_.ColumnOf(id);
  const double h = ground_.surface(id).height_m;
  const double z0 = h + model_.wheel_radius_m();
  const auto k = FirstTakeoffVoxel(field_, col[0], col[1], h, z0, options_.max_rise_m, robot_radius_m_,
                                   [&](int, const Eigen::Vector3d& c) {
                                     return Clearance(c) >= robot_radius_m_ + margin_m_;
                                   });
  const double rise = k ? field_.Centre(col[0], col[1], *k).z() - z0 : -1;
  rise_[id.value].store(rise, std::memory_order_relaxed);
  return rise;
}

bool HybridWorld::TakeoffAllowed(const HybridState& s) const {
  if (!options_.fly) return false;
  return options_.roll || Near(s.p_W, options_.takeoff_only);
}

std::optional<Eigen::Vector3d> HybridWorld::TakeoffPoint(const HybridState& s) const {
  if (!TakeoffAllowed(s)) return std::nullopt;
  const auto id = SurfaceOf(s);
  if (!id) return std::nullopt;
  const double rise = TakeoffRise(*id);
  if (rise < 0) return std::nullopt;
  // The rise was found at the column centre; off centre, go up voxel by voxel.
  for (double z = s.p_W.z() + rise; z - s.p_W.z() <= options_.max_rise_m + 1e-9; z += r_) {
    const Eigen::Vector3d t(s.p_W.x(), s.p_W.y(), z);
    if (Clearance(t) >= robot_radius_m_ + margin_m_) return t;
  }
  return std::nullopt;
}

bool HybridWorld::QuietPiece(Mode mode, const Eigen::Vector3d& a, const Eigen::Vector3d& b) const {
  return model_.Quiet(mode, a, b, quiet_);
}

bool HybridWorld::FlightFree(const Eigen::Vector3d& a_in, const Eigen::Vector3d& b_in) const {
  if (!QuietPiece(Mode::kAir, a_in, b_in)) return false;
  // Trace from the lexicographically smaller end so that a -> b and b -> a agree.
  const bool swap = std::lexicographical_compare(b_in.data(), b_in.data() + 3, a_in.data(), a_in.data() + 3);
  const Eigen::Vector3d& a = swap ? b_in : a_in;
  const Eigen::Vector3d& b = swap ? a_in : b_in;
  const double length = (b - a).norm();
  const Eigen::Vector3d u = length > 0 ? Eigen::Vector3d((b - a) / length) : Eigen::Vector3d::Zero();
  for (double t = 0;;) {
    const double c = Clearance(a + std::min(t, length) * u) - robot_radius_m_;
    if (c < margin_m_) return false;
    if (t >= length) return true;
    t += c;
  }
}

bool HybridWorld::Motion(const HybridState& a, const HybridState& b, std::vector<MotionPiece>* pieces) const {
  if (a.mode == Mode::kWheel && b.mode == Mode::kWheel) {
    if (!options_.roll) return false;
    const auto sa = SurfaceOf(a);
    const auto sb = SurfaceOf(b);
    if (!sa || !sb) return false;
    // Walk from the lexicographically smaller end so that a -> b and b -> a agree.
    const bool swap = std::lexicographical_compare(b.p_W.data(), b.p_W.data() + 3, a.p_W.data(), a.p_W.data() + 3);
    const HybridState& from = swap ? b : a;
    const HybridState& to = swap ? a : b;
    const Eigen::Vector2d to_xy = to.p_W.head<2>();
    const Eigen::Vector2d d_xy = to_xy - from.p_W.head<2>();
    maps::SurfaceId last = swap ? *sb : *sa;
    // Validity: every column the line crosses, joined step by step.
    struct Crossed {
      maps::SurfaceId s;
      double t_out;
    };
    std::vector<Crossed> crossed;
    const bool ok = WalkWheel(last, from, to_xy, 1.0, &last,
                              [&](maps::SurfaceId s, double, double t_out) { crossed.push_back({s, t_out}); });
    if (!ok || !(last == (swap ? *sa : *sb))) return false;
    // Waypoints: the line at the centre of every column along its major axis, at the
    // height of the column it crosses there (the lattice's 8-connected steps).
    std::vector<Eigen::Vector3d> pts{from.p_W};
    const int axis = std::abs(d_xy.x()) >= std::abs(d_xy.y()) ? 0 : 1;
    if (d_xy[axis] != 0) {
      const int i0 = ground_.ColumnOf(crossed.front().s)[axis], i1 = ground_.ColumnOf(crossed.back().s)[axis];
      const int step = d_xy[axis] > 0 ? 1 : -1;
      std::size_t q = 0;
      for (int i = i0 + step; (i1 - i) * step > 0; i += step) {
        const double c = axis == 0 ? ground_.ColumnX(i) : ground_.ColumnY(i);
        const double t = (c - from.p_W[axis]) / d_xy[axis];
        while (q + 1 < crossed.size() && crossed[q].t_out < t) ++q;
        const Eigen::Vector2d m = from.p_W.head<2>() + t * d_xy;
        pts.emplace_back(m.x(), m.y(), static_cast<double>(ground_.surface(crossed[q].s).height_m) + model_.wheel_radius_m());
      }
    }
    pts.push_back(to.p_W);
    if (swap) std::reverse(pts.begin(), pts.end());
    if (!quiet_.empty()) {
      for (std::size_t k = 1; k < pts.size(); ++k) {
        if (!QuietPiece(Mode::kWheel, pts[k - 1], pts[k])) return false;
      }
    }
    if (pieces) pieces->push_back({Mode::kWheel, std::move(pts)});
    return true;
  }
  if (a.mode == Mode::kWheel && b.mode == Mode::kAir) {
    const auto t = TakeoffPoint(a);
    if (!t || !QuietPiece(Mode::kTakeoff, a.p_W, *t) || !FlightFree(*t, b.p_W)) return false;
    if (pieces) {
      pieces->push_back({Mode::kTakeoff, {a.p_W, *t}});
      if ((b.p_W - *t).norm() > 0) pieces->push_back({Mode::kAir, {*t, b.p_W}});
    }
    return true;
  }
  if (a.mode == Mode::kAir && b.mode == Mode::kWheel) {
    const auto t = TakeoffPoint(b);
    if (!t || !QuietPiece(Mode::kLanding, *t, b.p_W) || !FlightFree(a.p_W, *t)) return false;
    if (pieces) {
      if ((a.p_W - *t).norm() > 0) pieces->push_back({Mode::kAir, {a.p_W, *t}});
      pieces->push_back({Mode::kLanding, {*t, b.p_W}});
    }
    return true;
  }
  if (a.mode == Mode::kAir && b.mode == Mode::kAir) {
    if (!options_.fly || !FlightFree(a.p_W, b.p_W)) return false;
    if (pieces) pieces->push_back({Mode::kAir, {a.p_W, b.p_W}});
    return true;
  }
  return false;
}

double HybridWorld::MotionCost(const HybridState& a, const HybridState& b) const {
  if (a.mode == Mode::kAir && b.mode == Mode::kAir) {
    return model_.Objective(model_.Piece(Mode::kAir, a.p_W, b.p_W));
  }
  std::vector<MotionPiece> pieces;
  // Invalid: a finite estimate (lazy planners price edges before checking them).
  if (!Motion(a, b, &pieces)) return LowerBound(a, b);
  double j = 0;
  for (const auto& p : pieces) j += model_.Objective(model_.Segment(p.mode, p.waypoints));
  return j;
}

double HybridWorld::LowerBound(const HybridState& a, const HybridState& b) const {
  double per_metre = std::min(model_.ObjectivePerMetre(Mode::kWheel), model_.ObjectivePerMetre(Mode::kAir));
  if (!options_.roll) per_metre = model_.ObjectivePerMetre(Mode::kAir);
  if (!options_.fly) per_metre = model_.ObjectivePerMetre(Mode::kWheel);
  double fixed = 0;
  if (a.mode == Mode::kWheel && b.mode == Mode::kAir) fixed = model_.Objective(model_.Fixed(Mode::kTakeoff));
  if (a.mode == Mode::kAir && b.mode == Mode::kWheel) fixed = model_.Objective(model_.Fixed(Mode::kLanding));
  // Every path climbs at least the net rise, at m g / eta in either mode.
  const double eta = model_.MaxClimbEfficiency();
  const double climb = model_.mass_kg() * robot::kGravity * std::max(b.p_W.z() - a.p_W.z(), 0.0) / eta;
  return per_metre * (b.p_W - a.p_W).norm() + fixed + climb;
}

HybridState HybridWorld::Interpolate(const HybridState& a, const HybridState& b, double t) const {
  if (t <= 0) return a;
  if (t >= 1) return b;
  if (a.mode == Mode::kWheel && b.mode == Mode::kWheel) {
    const Eigen::Vector2d xy = a.p_W.head<2>() + t * (b.p_W - a.p_W).head<2>();
    // Walk from the lexicographically smaller end (as Motion does), so that
    // Interpolate(a, b, t) and Interpolate(b, a, 1 - t) reach the same surface.
    const bool swap = std::lexicographical_compare(b.p_W.data(), b.p_W.data() + 3, a.p_W.data(), a.p_W.data() + 3);
    const HybridState& from = swap ? b : a;
    const HybridState& to = swap ? a : b;
    const auto sf = SurfaceOf(from);
    if (!sf) return {Eigen::Vector3d(xy.x(), xy.y(), a.p_W.z()), Mode::kWheel};
    maps::SurfaceId last = *sf;
    WalkWheel(*sf, from, to.p_W.head<2>(), swap ? 1 - t : t, &last, [](maps::SurfaceId, double, double) {});
    return WheelState(last, xy.x(), xy.y());
  }
  if (a.mode == Mode::kWheel) {
    const Eigen::Vector3d from = TakeoffPoint(a).value_or(a.p_W);
    return {from + t * (b.p_W - from), Mode::kAir};
  }
  if (b.mode == Mode::kWheel) {
    const Eigen::Vector3d to = TakeoffPoint(b).value_or(b.p_W);
    return {a.p_W + t * (to - a.p_W), Mode::kAir};
  }
  return {a.p_W + t * (b.p_W - a.p_W), Mode::kAir};
}

}  // namespace capsule::planner
