#include "capsule/planner/lattice.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <queue>
#include <sstream>
#include <stdexcept>
#include <unordered_map>

#include "capsule/formats/enum_names.h"
#include "world_rules.h"

namespace capsule::planner {

using formats::Mode;

namespace {
constexpr NodeId kAirBit = NodeId{1} << 63;
const double kSqrt3 = std::sqrt(3.0);
}  // namespace

constexpr formats::EnumNames<NarrowPassages, 3> kNarrowPassagesNames{{
    {NarrowPassages::kOff, "off"}, {NarrowPassages::kFallback, "fallback"}, {NarrowPassages::kOn, "on"}}};

const char* ToString(NarrowPassages narrow) { return formats::NameOf(kNarrowPassagesNames, narrow, "?"); }

NarrowPassages ParseNarrowPassages(const std::string& text) {
  if (const std::optional<NarrowPassages> n = formats::ValueOf(kNarrowPassagesNames, text)) return *n;
  throw std::invalid_argument("narrow passages '" + text + "' unknown (known: " +
                              formats::NameList(kNarrowPassagesNames, "", ", ") + ")");
}

int DefaultAirStride(double resolution_m) { return std::max(1, static_cast<int>(std::lround(0.2 / resolution_m))); }

Lattice::Lattice(const maps::GroundModel& ground, const maps::DistanceField& field, const CostModel& model,
                 std::vector<QuietZone> quiet, const LatticeOptions& options)
    : ground_(ground),
      field_(field),
      model_(model),
      quiet_(std::move(quiet)),
      options_(options),
      resolution_m_(field.resolution_m()),
      sphere_(field, maps::RobotShape{0.0, RobotRadius(ground.rules())}) {
  if (options_.air_stride < 1) throw std::invalid_argument("lattice air_stride must be >= 1");
  if (!(options_.max_rise_m > 0)) throw std::invalid_argument("lattice max_rise_m must be > 0");
  robot_radius_m_ = RobotRadius(ground.rules());
  air_clearance_m_ = robot_radius_m_ + options_.air_stride * resolution_m_ * kSqrt3 / 2 + resolution_m_ * kSqrt3 / 2;
  narrow_clearance_m_ = narrow() ? robot_radius_m_ + resolution_m_ * kSqrt3 / 2 : air_clearance_m_;
  const Eigen::Vector3d origin_W = options_.air_origin_W.value_or(air_layer_origin_W());
  const int st = options_.air_stride;
  for (int a = 0; a < 3; ++a) {
    const int k = static_cast<int>(std::floor(origin_W[a] / resolution_m_)) - field.min_index()[a];
    air_phase_[a] = ((k % st) + st) % st;
  }
}

Eigen::Vector3d Lattice::air_layer_origin_W() const {
  return Eigen::Vector3d(0, 0, air_clearance_m_);
}

bool Lattice::OnAirLattice(int axis, int index) const {
  const int st = options_.air_stride;
  return ((index - air_phase_[axis]) % st + st) % st == 0;
}

NodeId Lattice::AirNode(int i, int j, int k) const {
  const auto& s = field_.size();
  return kAirBit | ((static_cast<NodeId>(j) * s[0] + i) * s[2] + k);
}

std::array<int, 3> Lattice::AirIndex(NodeId n) const {
  const auto& s = field_.size();
  NodeId v = n & ~kAirBit;
  const int k = static_cast<int>(v % s[2]);
  v /= s[2];
  const int i = static_cast<int>(v % s[0]);
  const int j = static_cast<int>(v / s[0]);
  return {i, j, k};
}

bool Lattice::AirValid(NodeId n) const { return AirClear(n, air_clearance_m_); }

bool Lattice::AirNarrow(NodeId n) const {
  if (!narrow() || !IsAir(n)) return false;
  const auto& s = field_.size();
  if ((n & ~kAirBit) >= static_cast<NodeId>(s[0]) * s[1] * s[2]) return false;
  const auto [i, j, k] = AirIndex(n);
  const double d = field_.AtVoxel(i, j, k);
  return d >= narrow_clearance_m_ && d < air_clearance_m_;
}

bool Lattice::AirFits(NodeId n) const { return AirValid(n) || AirNarrow(n); }

bool Lattice::AirClear(NodeId n, double threshold_m) const {
  if (!IsAir(n)) return false;
  const auto& s = field_.size();
  if ((n & ~kAirBit) >= static_cast<NodeId>(s[0]) * s[1] * s[2]) return false;
  const auto [i, j, k] = AirIndex(n);
  if (!OnAirLattice(0, i) || !OnAirLattice(1, j) || !OnAirLattice(2, k)) return false;
  return field_.AtVoxel(i, j, k) >= threshold_m;
}

bool Lattice::SweptFree(NodeId from, NodeId to) const {
  return sphere_.CheckSegment(Position(from), Eigen::Quaterniond::Identity(), Position(to),
                              Eigen::Quaterniond::Identity())
             .status == maps::CollisionStatus::kFree;
}

bool Lattice::WheelValid(NodeId n) const {
  if (IsAir(n) || n >= ground_.surface_count()) return false;
  return ground_.surface(maps::SurfaceId{static_cast<std::uint32_t>(n)}).cell_class == maps::CellClass::kTraversable;
}

Eigen::Vector3d Lattice::Position(NodeId n) const {
  if (IsAir(n)) {
    const auto [i, j, k] = AirIndex(n);
    return field_.Centre(i, j, k);
  }
  Eigen::Vector3d p = ground_.PointOf(maps::SurfaceId{static_cast<std::uint32_t>(n)});
  p.z() += model_.wheel_radius_m();
  return p;
}

std::optional<NodeId> Lattice::NearestAirNode(const Eigen::Vector3d& p_W, double radius_m) const {
  const auto& s = field_.size();
  const auto& mi = field_.min_index();
  const int st = options_.air_stride;
  std::array<int, 3> c;
  for (int a = 0; a < 3; ++a) {
    c[a] = static_cast<int>(std::floor(p_W[a] / resolution_m_)) - mi[a];
  }
  const int reach = static_cast<int>(std::ceil(radius_m / resolution_m_)) + st;
  std::optional<NodeId> best;
  double best_d = radius_m;
  // The first index on the sub-lattice at or after max(0, c - reach) on each axis.
  auto first = [&](int a) {
    int v = std::max(0, c[a] - reach);
    while (!OnAirLattice(a, v)) ++v;
    return v;
  };
  for (int i = first(0); i <= std::min(s[0] - 1, c[0] + reach); i += st) {
    for (int j = first(1); j <= std::min(s[1] - 1, c[1] + reach); j += st) {
      for (int k = first(2); k <= std::min(s[2] - 1, c[2] + reach); k += st) {
        const NodeId n = AirNode(i, j, k);
        const double d = (field_.Centre(i, j, k) - p_W).norm();
        if (d <= best_d && AirValid(n)) {
          best_d = d;
          best = n;
        }
      }
    }
  }
  return best;
}

double Lattice::heuristic_per_metre() const {
  if (!options_.roll) return model_.ObjectivePerMetre(Mode::kAir);
  if (!options_.fly) return model_.ObjectivePerMetre(Mode::kWheel);
  return std::min(model_.ObjectivePerMetre(Mode::kWheel), model_.ObjectivePerMetre(Mode::kAir));
}

bool Lattice::Quiet(Mode mode, const Eigen::Vector3d& a, const Eigen::Vector3d& b) const {
  return model_.Quiet(mode, a, b, quiet_);
}

std::optional<NodeId> Lattice::TakeoffNode(maps::SurfaceId w) const {
  const auto col = ground_.ColumnOf(w);
  if (!OnAirLattice(0, col[0]) || !OnAirLattice(1, col[1])) return std::nullopt;
  const double h = ground_.surface(w).height_m;
  const auto k = FirstTakeoffVoxel(field_, col[0], col[1], h, h + model_.wheel_radius_m(), options_.max_rise_m,
                                   robot_radius_m_, [&](int voxel, const Eigen::Vector3d&) {
                                     return OnAirLattice(2, voxel) && AirValid(AirNode(col[0], col[1], voxel));
                                   });
  if (!k) return std::nullopt;
  return AirNode(col[0], col[1], *k);
}

void Lattice::AddEdge(NodeId from, NodeId to, Mode mode, std::vector<LatticeEdge>* out) const {
  const Eigen::Vector3d a = Position(from);
  const Eigen::Vector3d b = Position(to);
  if (mode == Mode::kWheel && !RollAllowed(a, b)) return;
  if (!Quiet(mode, a, b)) return;
  out->push_back({to, mode, model_.Objective(model_.Segment(mode, {a, b}))});
}

bool Lattice::RollAllowed(const Eigen::Vector3d& a, const Eigen::Vector3d& b) const {
  if (options_.roll) return true;
  for (const auto& q : options_.roll_near) {
    if ((a - q).norm() <= options_.roll_near_radius_m && (b - q).norm() <= options_.roll_near_radius_m) return true;
  }
  return false;
}

void Lattice::WheelSuccessors(maps::SurfaceId w, std::vector<LatticeEdge>* out) const {
  const NodeId from = WheelNode(w);
  if (options_.roll || !options_.roll_near.empty()) {
    // The joined 8-neighbours, and their own joined neighbours (each asked once).
    const auto c = ground_.ColumnOf(w);
    const maps::NeighbourList nl = ground_.Neighbours(w);
    std::array<std::optional<maps::SurfaceId>, 9> near;  // index (dj + 1) * 3 + (di + 1)
    std::array<maps::NeighbourList, 9> near_lists;
    for (int e = 0; e < nl.count; ++e) {
      AddEdge(from, WheelNode(nl.edges[e].to), Mode::kWheel, out);
      const auto t = ground_.ColumnOf(nl.edges[e].to);
      const int idx = (t[1] - c[1] + 1) * 3 + (t[0] - c[0] + 1);
      near[idx] = nl.edges[e].to;
      near_lists[idx] = ground_.Neighbours(nl.edges[e].to);
    }
    auto joined = [&](int ci, int cj, int di, int dj) -> std::optional<maps::SurfaceId> {
      const int idx = (cj + 1) * 3 + (ci + 1);
      if (!near[idx]) return std::nullopt;
      const auto base = ground_.ColumnOf(*near[idx]);
      const maps::NeighbourList& l = near_lists[idx];
      for (int e = 0; e < l.count; ++e) {
        const auto t = ground_.ColumnOf(l.edges[e].to);
        if (t[0] - base[0] == di && t[1] - base[1] == dj) return l.edges[e].to;
      }
      return std::nullopt;
    };
    static constexpr int kKnight[8][2] = {{1, 2}, {-1, 2}, {1, -2}, {-1, -2}, {2, 1}, {-2, 1}, {2, -1}, {-2, -1}};
    for (const auto& m : kKnight) {
      const int di = m[0], dj = m[1];
      // The two cells the straight line crosses.
      int c1i, c1j, c2i, c2j;
      if (std::abs(dj) == 2) {
        c1i = 0, c1j = dj / 2, c2i = di, c2j = dj / 2;
      } else {
        c1i = di / 2, c1j = 0, c2i = di / 2, c2j = dj;
      }
      const auto b1 = joined(c1i, c1j, di - c1i, dj - c1j);
      const auto b2 = joined(c2i, c2j, di - c2i, dj - c2j);
      if (!b1 || !b2 || !(*b1 == *b2)) continue;
      AddEdge(from, WheelNode(*b1), Mode::kWheel, out);
    }
  }
  if (options_.fly) {
    if (const auto air = TakeoffNode(w)) AddEdge(from, *air, Mode::kTakeoff, out);
  }
}

void Lattice::AirSuccessors(NodeId n, std::vector<LatticeEdge>* out) const {
  const auto [i, j, k] = AirIndex(n);
  const auto& s = field_.size();
  const int st = options_.air_stride;
  const bool wide = AirValid(n);
  if (wide) {
    // Between two wide nodes the node clearance covers the edge.
    for (int dj = -st; dj <= st; dj += st) {
      for (int di = -st; di <= st; di += st) {
        for (int dk = -st; dk <= st; dk += st) {
          if (di == 0 && dj == 0 && dk == 0) continue;
          const int a = i + di, b = j + dj, c = k + dk;
          if (a < 0 || b < 0 || c < 0 || a >= s[0] || b >= s[1] || c >= s[2]) continue;
          const NodeId to = AirNode(a, b, c);
          if (AirValid(to)) AddEdge(n, to, Mode::kAir, out);
        }
      }
    }
  }
  if (narrow()) NarrowSuccessors(n, wide, out);
  if (!wide) return;  // take-off nodes are wide nodes
  // Landing: the traversable surfaces of this column whose take-off node is n.
  if (i < ground_.nx() && j < ground_.ny()) {
    const int count = ground_.SurfaceCount(i, j);
    const maps::SurfaceId first = ground_.FirstSurface(i, j);
    for (int q = 0; q < count; ++q) {
      const maps::SurfaceId w{first.value + static_cast<std::uint32_t>(q)};
      if (!WheelValid(WheelNode(w))) continue;
      const auto up = TakeoffNode(w);
      if (up && *up == n) AddEdge(n, WheelNode(w), Mode::kLanding, out);
    }
  }
}

void Lattice::NarrowSuccessors(NodeId n, bool wide, std::vector<LatticeEdge>* out) const {
  const auto [i, j, k] = AirIndex(n);
  const auto& s = field_.size();
  const int st = options_.air_stride;
  // A narrow node v has D(v) < air_clearance_m_, and D is 1-Lipschitz, so a wide node
  // farther than st r sqrt(3) into the wide space has none within st voxels.
  if (wide && field_.AtVoxel(i, j, k) >= air_clearance_m_ + st * resolution_m_ * kSqrt3) return;
  for (int dj = -st; dj <= st; ++dj) {
    for (int di = -st; di <= st; ++di) {
      for (int dk = -st; dk <= st; ++dk) {
        if (di == 0 && dj == 0 && dk == 0) continue;
        const int a = i + di, b = j + dj, c = k + dk;
        if (a < 0 || b < 0 || c < 0 || a >= s[0] || b >= s[1] || c >= s[2]) continue;
        const NodeId to = AirNode(a, b, c);
        const bool unit = std::abs(di) <= 1 && std::abs(dj) <= 1 && std::abs(dk) <= 1;
        // Wide to narrow within st voxels; narrow to wide within st voxels, or to its
        // narrow 26-neighbours.
        const bool candidate = wide ? AirNarrow(to) : (AirValid(to) || (unit && AirNarrow(to)));
        if (candidate && SweptFree(n, to)) AddEdge(n, to, Mode::kAir, out);
      }
    }
  }
}

void Lattice::Successors(NodeId n, std::vector<LatticeEdge>* out) const {
  if (IsAir(n)) {
    if (AirFits(n)) AirSuccessors(n, out);
  } else if (WheelValid(n)) {
    WheelSuccessors(maps::SurfaceId{static_cast<std::uint32_t>(n)}, out);
  }
}

constexpr formats::EnumNames<SearchStatus, 3> kSearchStatusNames{{
    {SearchStatus::kSolved, "solved"}, {SearchStatus::kNoPath, "no_path"}, {SearchStatus::kStopped, "stopped"}}};

const char* ToString(SearchStatus status) { return formats::NameOf(kSearchStatusNames, status, "?"); }

std::string SearchResult::Summary() const {
  std::ostringstream os;
  os << "lattice search " << ToString(status) << ": cost " << cost << " J, " << nodes.size() << " nodes on the path, "
     << expanded << " expanded, " << reached << " reached, ~" << memory_bytes / (1024.0 * 1024.0) << " MiB, "
     << time_s << " s";
  return os.str();
}

SearchResult ShortestPath(const Lattice& lattice, NodeId start, NodeId goal, bool use_heuristic,
                          const SearchOptions& options) {
  const auto t0 = std::chrono::steady_clock::now();
  struct Record {
    double g;
    NodeId parent;
    Mode mode;
    bool closed;
  };
  const Eigen::Vector3d goal_p = lattice.Position(goal);
  // Cheapest objective per metre of any mode: an admissible heuristic factor.
  const double per_metre = use_heuristic ? lattice.heuristic_per_metre() : 0.0;
  auto h = [&](NodeId n) { return per_metre * (lattice.Position(n) - goal_p).norm(); };
  std::unordered_map<NodeId, Record> rec;
  using Entry = std::pair<double, NodeId>;
  std::priority_queue<Entry, std::vector<Entry>, std::greater<Entry>> open;
  SearchResult result;
  rec[start] = {0.0, start, Mode::kWheel, false};
  open.push({h(start), start});
  std::vector<LatticeEdge> edges;
  std::size_t peak_open = 1;
  while (!open.empty()) {
    const auto [f, n] = open.top();
    open.pop();
    Record& r = rec[n];
    if (r.closed) continue;
    r.closed = true;
    ++result.expanded;
    if (n == goal) {
      result.status = SearchStatus::kSolved;
      result.cost = r.g;
      break;
    }
    if (options.progress && options.progress_every > 0 && result.expanded % options.progress_every == 0) {
      options.progress({result.expanded, f});
    }
    if (options.stop && options.stop_every > 0 && result.expanded % options.stop_every == 0 && options.stop()) {
      result.status = SearchStatus::kStopped;
      break;
    }
    const double g = r.g;
    edges.clear();
    lattice.Successors(n, &edges);
    for (const auto& e : edges) {
      const double ng = g + e.cost;
      auto it = rec.find(e.to);
      if (it == rec.end()) {
        rec.emplace(e.to, Record{ng, n, e.mode, false});
      } else if (it->second.closed || it->second.g <= ng) {
        continue;
      } else {
        it->second = Record{ng, n, e.mode, false};
      }
      open.push({ng + h(e.to), e.to});
    }
    peak_open = std::max(peak_open, open.size());
  }
  result.reached = rec.size();
  result.memory_bytes = rec.size() * (sizeof(std::pair<const NodeId, Record>) + 2 * sizeof(void*)) +
                        rec.bucket_count() * sizeof(void*) + peak_open * sizeof(Entry);
  if (result.status == SearchStatus::kSolved) {
    for (NodeId n = goal;; n = rec[n].parent) {
      result.nodes.push_back(n);
      if (n == start) break;
      result.edge_modes.push_back(rec[n].mode);
    }
    std::reverse(result.nodes.begin(), result.nodes.end());
    std::reverse(result.edge_modes.begin(), result.edge_modes.end());
  }
  result.time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return result;
}

}  // namespace capsule::planner
