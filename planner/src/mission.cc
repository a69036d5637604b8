#include "capsule/planner/mission.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <optional>
#include <sstream>
#include <utility>

#include "capsule/maps/collision.h"
#include "capsule/maps/ground_rules.h"
#include "air_pull_down.h"
#include "polyline.h"

namespace capsule::planner {

using formats::Mode;
using formats::Plan;
using formats::PlanStatus;

namespace {

std::string Coords(const std::vector<double>& c) {
  std::ostringstream os;
  os << "(";
  for (std::size_t i = 0; i < c.size(); ++i) os << (i ? ", " : "") << c[i];
  os << ")";
  return os.str();
}

// A segment of `mode` through `waypoints`, its figures left for PriceSegments.
formats::PlanSegment Unpriced(Mode mode, std::vector<Eigen::Vector3d> waypoints) {
  formats::PlanSegment s;
  s.mode = mode;
  s.waypoints = std::move(waypoints);
  return s;
}

// The models of the map `map_name`'s grid; a map without ground is a MapFileError that
// names the file.
maps::MapModels ModelsOfMap(const maps::VoxelGrid& grid, const robot::Robot& robot, const std::string& map_name) {
  try {
    return maps::BuildMapModels(grid, maps::FromRobot(robot));
  } catch (const maps::MapFileError& e) {
    throw maps::MapFileError("map file '" + map_name + "': " + e.what());
  }
}

// The cost model of the robot's planning values; values it cannot price with are a
// MissionInputError.
CostModel CostModelOf(const robot::Robot& robot) {
  try {
    return CostModel(robot);
  } catch (const std::invalid_argument& e) {
    throw MissionInputError(e.what());
  }
}

// Makes `other` (a comparison's cheaper plan) the plan, keeping the mission run's
// planner, map, ends and times.
void TakePlan(Plan other, Plan* plan) {
  other.planner = plan->planner;
  other.map = plan->map;
  other.start_W = plan->start_W;
  other.goal_W = plan->goal_W;
  other.planning_time_s = plan->planning_time_s;
  other.pure_flight_time_s = plan->pure_flight_time_s;
  *plan = std::move(other);
}

// Records the (shortened) pure flight `p` as the comparison. Shortcutting can make it
// cheaper than the shortened hybrid plan; it is a valid hybrid plan too, so the cheaper
// of the two becomes the plan.
void ComparePureFlight(Plan p, MissionResult* result) {
  result->pure_flight_objective = p.objective;
  result->pure_flight_total = p.total;
  if (result->plan.status != PlanStatus::kSolved || p.objective >= result->plan.objective) return;
  TakePlan(std::move(p), &result->plan);
}

bool Flies(const Plan& plan) {
  return std::any_of(plan.segments.begin(), plan.segments.end(),
                     [](const formats::PlanSegment& s) { return s.mode != formats::Mode::kWheel; });
}

// Keeps the pure roll `roll` when it costs less than the flying plan. The search decides
// on its edges' prices, the plan is priced as the robot will move it (the take-off stop,
// a roll shorter than a turn before a take-off, the shortening: PriceSegments), so a roll
// the search found dearer can be the cheaper plan; the two are compared at the plan's
// prices, and the cheaper kept.
void KeepCheaperRoll(Plan roll, MissionResult* result) {
  if (roll.objective >= result->plan.objective) return;
  std::ostringstream os;
  os << "rolling all the way costs less at the plan's prices (" << roll.total.energy_j << " J against "
     << result->plan.total.energy_j << " J for the path that flies, which the search preferred)";
  result->notes.push_back(os.str());
  TakePlan(std::move(roll), &result->plan);
}

}  // namespace

MissionPlanner::MissionPlanner(const maps::VoxelGrid& grid, const robot::Robot& robot, std::string map_name)
    : MissionPlanner(ModelsOfMap(grid, robot, map_name), robot, std::move(map_name)) {}

namespace {

maps::MapModels WithField(maps::MapModels models) {
  if (!models.field) throw std::invalid_argument("MissionPlanner: the map models hold no distance field");
  return models;
}

}  // namespace

MissionPlanner::MissionPlanner(maps::MapModels models, const robot::Robot& robot, std::string map_name)
    : models_(WithField(std::move(models))),
      ground_(models_.ground),
      field_(*models_.field),
      model_(CostModelOf(robot)),
      map_name_(std::move(map_name)) {}

std::string MissionPlanner::ColumnStory(double x_m, double y_m) const {
  const maps::VoxelGrid& g = models_.grid;
  const int i = g.CellOf(0, x_m), j = g.CellOf(1, y_m);
  bool free = false, occupied = false;
  const maps::Voxel* col = g.Column(i, j);
  for (int k = 0; k < g.nz(); ++k) {
    free |= col[k] == maps::Voxel::kFree;
    occupied |= col[k] == maps::Voxel::kOccupied;
  }
  std::string story = !free && !occupied ? "nothing in this column was observed"
                      : !occupied        ? "the column holds observed free space but nothing under it"
                      : !free            ? "the column holds occupied voxels with no open space above them"
                                         : "no occupied voxel there has open space above it";
  return story + "; " + models_.conditioning.report.Brief();
}

std::string MissionPlanner::InsideStory(const Eigen::Vector3d& p_W) const {
  const maps::VoxelGrid& g = models_.grid;
  const maps::Voxel v = g.StateOrUnknown(g.CellOf(0, p_W.x()), g.CellOf(1, p_W.y()), g.CellOf(2, p_W.z()));
  if (v == maps::Voxel::kOccupied) return "is inside an obstacle";
  if (v == maps::Voxel::kUnknown) {
    return std::string("is inside unobserved space (unknown voxels count as obstacles when flying: "
                       "maps.unknown_space_fly is ") +
           maps::ToString(models_.conditioning.report.unknown_fly) + ")";
  }
  return "";
}

Endpoint MissionPlanner::Resolve(const std::vector<double>& coords, const Lattice& lattice,
                                 const std::string& what) const {
  if (coords.size() != 2 && coords.size() != 3) {
    throw MissionInputError(what + " " + Coords(coords) + ": give X,Y or X,Y,Z");
  }
  for (double c : coords) {
    if (!std::isfinite(c)) throw MissionInputError(what + " " + Coords(coords) + ": not a finite coordinate");
  }
  const auto lo = models_.grid.min_m(), hi = models_.grid.max_m();
  std::ostringstream box;
  box << "[" << lo[0] << ", " << hi[0] << "] x [" << lo[1] << ", " << hi[1] << "] x [" << lo[2] << ", " << hi[2]
      << "] m";
  const auto col = ground_.ColumnAt(coords[0], coords[1]);
  const bool outside = !col || (coords.size() == 3 && (coords[2] < lo[2] || coords[2] > hi[2]));
  if (outside) throw MissionInputError(what + " " + Coords(coords) + " is outside the map " + box.str());
  if (coords.size() == 2) {
    const auto surfaces = ground_.SurfacesAt(coords[0], coords[1]);
    std::string classes;
    for (auto it = surfaces.rbegin(); it != surfaces.rend(); ++it) {
      const maps::Surface& s = ground_.surface(*it);
      if (s.cell_class == maps::CellClass::kTraversable) {
        return {lattice.WheelNode(*it), Mode::kWheel, lattice.Position(lattice.WheelNode(*it)), ""};
      }
      std::ostringstream c;
      c << (classes.empty() ? "" : ", ") << maps::ToString(s.cell_class) << " at z " << s.height_m;
      classes += c.str();
    }
    throw MissionInputError(what + " " + Coords(coords) + ": no traversable surface to roll on there (" +
                            (classes.empty() ? "no surface at all: " + ColumnStory(coords[0], coords[1])
                                             : "surfaces: " + classes) +
                            ")");
  }
  const Eigen::Vector3d p(coords[0], coords[1], coords[2]);
  if (field_.Distance(p) < 0) {
    const std::string inside = InsideStory(p);
    if (!inside.empty()) throw MissionInputError(what + " " + Coords(coords) + " " + inside);
  }
  // A snap by more than a voxel is worth saying, with how far and where to.
  auto snapped = [&](Endpoint e, const char* where) {
    const double d = (e.p_W - p).norm();
    if (d > ground_.resolution_m() * (1 + 1e-9)) {
      std::ostringstream os;
      os.precision(3);
      os << what << " " << Coords(coords) << " moved " << d << " m to (" << e.p_W.x() << ", " << e.p_W.y() << ", "
         << e.p_W.z() << "), " << where;
      e.note = os.str();
    }
    return e;
  };
  const auto under = ground_.SurfaceUnder(p, kSnapBelowM);
  if (under && ground_.surface(*under).cell_class == maps::CellClass::kTraversable) {
    return snapped({lattice.WheelNode(*under), Mode::kWheel, lattice.Position(lattice.WheelNode(*under)), ""},
                   "onto the traversable surface below it");
  }
  const double spacing = lattice.options().air_stride * ground_.resolution_m();
  if (const auto air = lattice.NearestAirNode(p, 2 * spacing)) {
    return snapped({*air, Mode::kAir, lattice.Position(*air), ""}, "the nearest air node that can be flown");
  }
  std::ostringstream os;
  os << what << " " << Coords(coords) << ": ";
  if (under) {
    os << "the surface below (z " << ground_.surface(*under).height_m << ") is "
       << maps::ToString(ground_.surface(*under).cell_class) << ", so the robot cannot roll there, and ";
  }
  os << "the air there is too close to obstacles to fly (clearance " << field_.Distance(p) << " m, flight needs "
     << lattice.air_clearance_m() << " m within " << 2 * spacing << " m)";
  if (field_.Distance(p) < 0) os << "; the point lies in a voxel next to an obstacle or unobserved space";
  throw MissionInputError(os.str());
}

void ShortenFlights(const maps::DistanceField& field, const Lattice& lattice, const CostModel& model,
                    const std::vector<QuietZone>& quiet, Plan* plan) {
  const maps::CollisionChecker checker(field, maps::RobotShape{0.0, lattice.robot_radius_m()});
  const Eigen::Quaterniond level = Eigen::Quaterniond::Identity();
  for (auto& seg : plan->segments) {
    if (seg.mode != Mode::kAir || seg.waypoints.size() < 3) continue;
    const auto& w = seg.waypoints;
    std::vector<Eigen::Vector3d> out{w.front()};
    std::size_t i = 0;
    while (i + 1 < w.size()) {
      std::size_t next = i + 1;
      for (std::size_t j = w.size() - 1; j > i + 1; --j) {
        std::vector<Eigen::Vector3d> old(w.begin() + i, w.begin() + j + 1);
        const double before = model.Objective(model.Segment(Mode::kAir, old));
        const double after = model.Objective(model.Segment(Mode::kAir, {w[i], w[j]}));
        if (after > before) continue;
        if (!quiet.empty() && !model.Quiet(Mode::kAir, w[i], w[j], quiet)) continue;
        if (checker.CheckSegment(w[i], level, w[j], level).status != maps::CollisionStatus::kFree) continue;
        next = j;
        break;
      }
      out.push_back(w[next]);
      i = next;
    }
    seg.waypoints = std::move(out);
  }
  PriceSegments(model, plan);
}

Plan PlanFromPath(const Lattice& lattice, const CostModel& model, const SearchResult& path) {
  Plan plan;
  plan.status = path.status == SearchStatus::kSolved ? PlanStatus::kSolved : PlanStatus::kNoPath;
  if (plan.status != PlanStatus::kSolved) return plan;
  plan.start_W = lattice.Position(path.nodes.front());
  plan.goal_W = lattice.Position(path.nodes.back());
  for (std::size_t k = 0; k + 1 < path.nodes.size(); ++k) {
    const Mode m = path.edge_modes[k];
    const Eigen::Vector3d a = lattice.Position(path.nodes[k]);
    const Eigen::Vector3d b = lattice.Position(path.nodes[k + 1]);
    const bool run = m == Mode::kWheel || m == Mode::kAir;
    if (run && !plan.segments.empty() && plan.segments.back().mode == m) {
      AppendMergingCollinear(&plan.segments.back().waypoints, b);
    } else {
      plan.segments.push_back(Unpriced(m, {a, b}));
    }
  }
  if (plan.segments.empty()) plan.segments.push_back(Unpriced(Mode::kWheel, {plan.start_W}));
  PriceSegments(model, &plan);
  return plan;
}

std::string MissionResult::Summary() const {
  std::ostringstream os;
  os.precision(4);
  for (const std::string& n : notes) os << "note: " << n << "\n";
  if (plan.status != PlanStatus::kSolved) {
    os << "no path: " << tried << "\n";
    return os.str();
  }
  os << "plan (" << plan.planner << ", " << plan.planning_time_s << " s";
  if (plan.pure_flight_time_s > 0) os << " + " << plan.pure_flight_time_s << " s for the pure-flight comparison";
  os << "): " << plan.segments.size() << " segments, "
     << plan.total.energy_j << " J, " << plan.total.duration_s << " s, " << plan.total.length_m << " m\n";
  for (const auto& s : plan.segments) {
    os << "  " << ToString(s.mode) << ": " << s.energy_j << " J, " << s.duration_s << " s, "
       << s.length_m << " m, from (" << s.waypoints.front().transpose() << ") to (" << s.waypoints.back().transpose()
       << ")\n";
  }
  os << "energy by mode: wheel " << plan.EnergyOf(Mode::kWheel) << " J, takeoff " << plan.EnergyOf(Mode::kTakeoff)
     << " J, air " << plan.EnergyOf(Mode::kAir) << " J, landing " << plan.EnergyOf(Mode::kLanding) << " J\n";
  if (pure_flight_total) {
    os << "a pure flight (take off at the start, fly, land at the goal) would cost " << pure_flight_total->energy_j
       << " J, " << pure_flight_total->duration_s << " s (" << pure_flight_total->energy_j / plan.total.energy_j
       << " x this plan)\n";
  } else {
    os << "a pure flight is not possible here\n";
  }
  return os.str();
}

namespace {

double SecondsSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

void CheckPlannerName(const std::string& planner) {
  if (planner == "lattice" || IsSamplingPlanner(planner)) return;
  std::string known;
  for (const auto& n : SamplingPlannerNames()) known += ", " + n;
  throw MissionInputError("unknown planner '" + planner + "' (known: lattice" + known + ")");
}

// Both endpoints must be quiet enough for every quiet zone.
void CheckEndpointsQuiet(const Lattice& lattice, const std::vector<QuietZone>& quiet, const Endpoint& start,
                         const Endpoint& goal) {
  for (const QuietZone& z : quiet) {
    for (const Endpoint* e : {&start, &goal}) {
      if (!lattice.Quiet(e->mode, e->p_W, e->p_W)) {
        std::ostringstream os;
        os << (e == &start ? "start" : "goal") << " is too loud for the quiet zone at (" << z.p_W.transpose()
           << ") limit " << z.limit_db << " dB";
        throw MissionInputError(os.str());
      }
    }
  }
}

std::vector<std::string> EndpointNotes(const Endpoint& start, const Endpoint& goal) {
  std::vector<std::string> notes;
  for (const Endpoint* e : {&start, &goal}) {
    if (!e->note.empty()) notes.push_back(e->note);
  }
  return notes;
}

// The lattice searches' options: with a time limit, a stop at t0 plus the limit (one
// deadline for the mission search and the pure flight's), asked every 20000 expansions.
SearchOptions LatticeSearchOptions(const std::optional<double>& time_limit_s,
                                   std::chrono::steady_clock::time_point t0) {
  SearchOptions so;
  if (time_limit_s) {
    const auto deadline = t0 + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                   std::chrono::duration<double>(*time_limit_s));
    so.progress_every = 20000;
    so.stop = [deadline] { return std::chrono::steady_clock::now() > deadline; };
  }
  return so;
}

// What the lattice search tried, for a search that found no path.
std::string LatticeTried(const SearchResult& search, const Lattice& lattice, const MissionRequest& request) {
  std::ostringstream os;
  os << (search.status == SearchStatus::kStopped ? "the lattice search hit the time limit" :
                                                   "the lattice holds no path")
     << " after expanding " << search.expanded << " nodes (rolling on traversable surfaces, 16-connected; "
     << "flying through air voxels with clearance >= " << lattice.air_clearance_m() << " m (>= "
     << lattice.narrow_clearance_m() << " m with each edge swept); take-off/landing rises <= "
     << request.lattice.max_rise_m << " m";
  if (!request.quiet.empty()) os << "; " << request.quiet.size() << " quiet zone(s)";
  os << ")";
  return os.str();
}

// The plan's planner, map and ends as requested (the snapped endpoints).
void LabelPlan(const MissionRequest& request, const std::string& map_name, const Endpoint& start,
               const Endpoint& goal, Plan* plan) {
  plan->planner = request.planner;
  plan->map = map_name;
  plan->start_W = start.p_W;
  plan->goal_W = goal.p_W;
}

// The search from start to goal on `lattice`. With narrow passages kFallback and no path
// on its wide nodes (the search exhausted, not stopped), again under the same options
// (one deadline) on the same lattice with narrow nodes, which `narrow` then holds; the
// result counts the expansions and time of both searches. Returns the lattice searched last.
const Lattice& SearchWithNarrowFallback(const Lattice& lattice, const maps::GroundModel& ground,
                                        const maps::DistanceField& field, const CostModel& model,
                                        const std::vector<QuietZone>& quiet, NodeId start, NodeId goal,
                                        const SearchOptions& options, std::optional<Lattice>* narrow,
                                        SearchResult* result) {
  *result = ShortestPath(lattice, start, goal, true, options);
  if (lattice.options().narrow_passages != NarrowPassages::kFallback || result->status != SearchStatus::kNoPath) {
    return lattice;
  }
  LatticeOptions with_narrow = lattice.options();
  with_narrow.narrow_passages = NarrowPassages::kOn;
  narrow->emplace(ground, field, model, quiet, with_narrow);
  SearchResult second = ShortestPath(**narrow, start, goal, true, options);
  second.expanded += result->expanded;
  second.time_s += result->time_s;
  second.memory_bytes = std::max(second.memory_bytes, result->memory_bytes);
  *result = std::move(second);
  return **narrow;
}

// The note for a mission that needed the narrow nodes.
std::string NarrowNote(const Lattice& wide, const Lattice& narrow) {
  std::ostringstream os;
  os << "no path with air nodes of clearance >= " << wide.air_clearance_m() << " m; planned again with narrow "
     << "passages (air voxels of clearance >= " << narrow.narrow_clearance_m() << " m, each edge swept)";
  return os.str();
}

}  // namespace

MissionResult MissionPlanner::Run(const MissionRequest& request,
                                  const std::function<void(const SearchProgress&)>& progress) const {
  CheckPlannerName(request.planner);
  const auto t0 = std::chrono::steady_clock::now();
  const Lattice lattice(ground_, field_, model_, request.quiet, request.lattice);
  const Endpoint start = Resolve(request.start, lattice, "start");
  const Endpoint goal = Resolve(request.goal, lattice, "goal");
  CheckEndpointsQuiet(lattice, request.quiet, start, goal);
  const std::vector<std::string> notes = EndpointNotes(start, goal);
  if (request.planner != "lattice") {
    MissionResult sampled = RunSampling(request, start, goal);
    sampled.notes = notes;
    return sampled;
  }
  HybridOptions world_options;
  world_options.max_rise_m = request.lattice.max_rise_m;
  const HybridWorld world(ground_, field_, model_, request.quiet, world_options);
  const SearchOptions limit = LatticeSearchOptions(request.time_limit_s, t0);
  SearchOptions so = limit;
  so.progress = progress;
  MissionResult result;
  result.notes = notes;
  std::optional<Lattice> narrow;
  const Lattice& searched = SearchWithNarrowFallback(lattice, ground_, field_, model_, request.quiet, start.node,
                                                     goal.node, so, &narrow, &result.search);
  if (narrow && result.search.status == SearchStatus::kSolved) result.notes.push_back(NarrowNote(lattice, *narrow));
  result.plan = PlanFromPath(searched, model_, result.search);
  if (request.shorten && result.plan.status == PlanStatus::kSolved) ShortenPlan(world, &result.plan);
  LabelPlan(request, map_name_, start, goal, &result.plan);
  if (result.search.status != SearchStatus::kSolved) result.tried = LatticeTried(result.search, searched, request);
  CompareRollingOnLattice(request, start, goal, limit, world, &result);
  result.plan.planning_time_s = SecondsSince(t0);
  if (request.compare_pure_flight) ComparePureFlightOnLattice(request, start, goal, limit, world, &result);
  return result;
}

void MissionPlanner::ComparePureFlightOnLattice(const MissionRequest& request, const Endpoint& start,
                                                const Endpoint& goal, const SearchOptions& options,
                                                const HybridWorld& world, MissionResult* result) const {
  LatticeOptions flight = request.lattice;
  flight.roll = false;
  flight.roll_near = {start.p_W, goal.p_W};
  flight.roll_near_radius_m = 1.5 * flight.air_stride * ground_.resolution_m();
  const Lattice air_only(ground_, field_, model_, request.quiet, flight);
  const auto tf = std::chrono::steady_clock::now();
  std::optional<Lattice> narrow;
  SearchResult r;
  const Lattice& searched =
      SearchWithNarrowFallback(air_only, ground_, field_, model_, request.quiet, start.node, goal.node, options,
                               &narrow, &r);
  result->plan.pure_flight_time_s = SecondsSince(tf);
  if (r.status != SearchStatus::kSolved) return;
  Plan p = PlanFromPath(searched, model_, r);
  if (request.shorten) ShortenPlan(world, &p);
  ComparePureFlight(std::move(p), result);
}

void MissionPlanner::CompareRollingOnLattice(const MissionRequest& request, const Endpoint& start,
                                             const Endpoint& goal, const SearchOptions& options,
                                             const HybridWorld& world, MissionResult* result) const {
  if (result->plan.status != PlanStatus::kSolved || !Flies(result->plan) || !request.lattice.fly) return;
  if (start.mode != formats::Mode::kWheel || goal.mode != formats::Mode::kWheel) return;
  LatticeOptions rolling = request.lattice;
  rolling.fly = false;
  const Lattice wheels_only(ground_, field_, model_, request.quiet, rolling);
  const SearchResult r = ShortestPath(wheels_only, start.node, goal.node, true, options);
  if (r.status == SearchStatus::kStopped) return;
  result->pure_roll_searched = true;
  if (r.status != SearchStatus::kSolved) return;
  Plan p = PlanFromPath(wheels_only, model_, r);
  if (request.shorten) ShortenPlan(world, &p);
  result->pure_roll_total = p.total;
  KeepCheaperRoll(std::move(p), result);
}

namespace {

// Shortens one wheel segment in place (see ShortenPlan).
void ShortenWheel(const HybridWorld& world, std::vector<Eigen::Vector3d>* waypoints) {
  const CostModel& model = world.model();
  const auto& w = *waypoints;
  if (w.size() < 3) return;
  std::vector<HybridState> st;
  for (const auto& p : w) st.push_back({p, Mode::kWheel});
  for (const auto& s : st) {
    if (!world.Valid(s)) return;
  }
  std::vector<Eigen::Vector3d> out{w.front()};
  std::vector<MotionPiece> best, trial;
  std::size_t i = 0;
  while (i + 1 < w.size()) {
    std::size_t next = i + 1;
    best.clear();
    double old_j = model.Objective(model.Piece(Mode::kWheel, w[i], w[i + 1]));
    for (std::size_t j = i + 2; j < w.size(); ++j) {
      old_j += model.Objective(model.Piece(Mode::kWheel, w[j - 1], w[j]));
      trial.clear();
      if (!world.Motion(st[i], st[j], &trial)) break;
      if (model.Objective(model.Segment(Mode::kWheel, trial.front().waypoints)) > old_j) break;
      next = j;
      best = trial;
    }
    if (best.empty()) {
      out.push_back(w[next]);
    } else {
      const auto& m = best.front().waypoints;
      out.insert(out.end(), m.begin() + 1, m.end());
    }
    i = next;
  }
  *waypoints = std::move(out);
}

// The greedy shortcut of air waypoints w: from waypoint i the farthest j whose straight
// flight is free and costs no more than the waypoints it replaces.
std::vector<Eigen::Vector3d> AirShortcuts(const HybridWorld& world, const std::vector<Eigen::Vector3d>& w) {
  const CostModel& model = world.model();
  std::vector<Eigen::Vector3d> out{w.front()};
  std::size_t i = 0;
  while (i + 1 < w.size()) {
    std::size_t next = i + 1;
    for (std::size_t j = w.size() - 1; j > i + 1; --j) {
      const std::vector<Eigen::Vector3d> old(w.begin() + i, w.begin() + j + 1);
      if (model.Objective(model.Piece(Mode::kAir, w[i], w[j])) > model.Objective(model.Segment(Mode::kAir, old))) {
        continue;
      }
      if (!world.FlightFree(w[i], w[j])) continue;
      next = j;
      break;
    }
    AppendMergingCollinear(&out, w[next]);
    i = next;
  }
  return out;
}

// Points added inside each air piece for a second try, so a shortcut may end part way
// along a piece (a climb that cuts the corner over an obstacle) rather than only at the
// search's corners. The greedy shortcut is not monotone in its candidates, so the
// cheaper of the two tries is kept.
constexpr int kAirPieceSplits = 5;

void ShortenAir(const HybridWorld& world, std::vector<Eigen::Vector3d>* waypoints) {
  const CostModel& model = world.model();
  const auto& w = *waypoints;
  if (w.size() < 3) return;
  std::vector<Eigen::Vector3d> dense{w.front()};
  for (std::size_t k = 1; k < w.size(); ++k) {
    for (int q = 1; q <= kAirPieceSplits; ++q) dense.push_back(w[k - 1] + (w[k] - w[k - 1]) * (double(q) / kAirPieceSplits));
  }
  std::vector<Eigen::Vector3d> coarse = AirShortcuts(world, w), fine = AirShortcuts(world, dense);
  const bool fine_cheaper =
      model.Objective(model.Segment(Mode::kAir, fine)) < model.Objective(model.Segment(Mode::kAir, coarse));
  *waypoints = fine_cheaper ? std::move(fine) : std::move(coarse);
  PullDownAir(world, waypoints);
  if (waypoints->size() >= 3) *waypoints = AirShortcuts(world, *waypoints);
}

}  // namespace

void ShortenPlan(const HybridWorld& world, Plan* plan) {
  if (plan->status != PlanStatus::kSolved) return;
  for (auto& seg : plan->segments) {
    if (seg.mode == Mode::kWheel) ShortenWheel(world, &seg.waypoints);
    if (seg.mode == Mode::kAir) ShortenAir(world, &seg.waypoints);
  }
  PriceSegments(world.model(), plan);
}

Plan PlanFromPieces(const CostModel& model, const std::vector<MotionPiece>& pieces) {
  Plan plan;
  plan.status = PlanStatus::kSolved;
  for (const auto& p : pieces) plan.segments.push_back(Unpriced(p.mode, p.waypoints));
  if (!plan.segments.empty()) {
    plan.start_W = plan.segments.front().waypoints.front();
    plan.goal_W = plan.segments.back().waypoints.back();
  }
  PriceSegments(model, &plan);
  return plan;
}

MissionResult MissionPlanner::RunSampling(const MissionRequest& request, const Endpoint& start,
                                          const Endpoint& goal) const {
  const auto t0 = std::chrono::steady_clock::now();
  HybridOptions ho;
  ho.max_rise_m = request.lattice.max_rise_m;
  const HybridWorld world(ground_, field_, model_, request.quiet, ho);
  const HybridState s{start.p_W, start.mode};
  const HybridState g{goal.p_W, goal.mode};
  for (const auto* e : {&s, &g}) {
    if (!world.Valid(*e)) {
      std::ostringstream os;
      os << (e == &s ? "start" : "goal") << " (" << e->p_W.transpose() << ") is not a valid "
         << (e->mode == Mode::kWheel ? "rolling" : "flying") << " state (flight needs clearance "
         << world.robot_radius_m() + world.margin_m() << " m)";
      throw MissionInputError(os.str());
    }
  }
  SamplingOptions so = request.sampling;
  so.planner = request.planner;
  if (request.time_limit_s) so.time_limit_s = *request.time_limit_s;
  // One time limit for both searches (an iteration budget applies to each).
  const double flight_share = request.compare_pure_flight ? std::clamp(request.pure_flight_share, 0.0, 0.9) : 0.0;
  const double total_s = so.time_limit_s;
  so.time_limit_s = total_s * (1 - flight_share);
  MissionResult result;
  result.sampling = PlanSampling(world, s, g, so);
  const SamplingResult& sr = *result.sampling;
  std::vector<MotionPiece> pieces;
  if (sr.status == SamplingStatus::kSolved && PathPieces(world, sr.states, &pieces)) {
    result.plan = PlanFromPieces(model_, pieces);
    if (request.shorten) ShortenPlan(world, &result.plan);
  } else {
    std::ostringstream os;
    os << "the OMPL planner " << request.planner << " found no path: " << sr.message << " (rolling on traversable "
       << "surfaces; flying with clearance >= " << world.robot_radius_m() + world.margin_m()
       << " m; take-off/landing rises <= " << ho.max_rise_m << " m";
    if (!request.quiet.empty()) os << "; " << request.quiet.size() << " quiet zone(s)";
    os << ")";
    result.tried = os.str();
  }
  LabelPlan(request, map_name_, start, goal, &result.plan);
  result.plan.planning_time_s = SecondsSince(t0);
  if (request.compare_pure_flight) {
    HybridOptions fo = ho;
    fo.roll = false;
    fo.takeoff_only = {start.p_W, goal.p_W};
    const HybridWorld air(ground_, field_, model_, request.quiet, fo);
    SamplingOptions po = so;
    po.progress = {};
    po.refine_share = 0;  // no wheel runs to bend in a pure flight
    po.time_limit_s = std::max(0.0, total_s - SecondsSince(t0));
    const auto tf = std::chrono::steady_clock::now();
    const SamplingResult fr = PlanSampling(air, s, g, po);
    result.plan.pure_flight_time_s = SecondsSince(tf);
    std::vector<MotionPiece> fp;
    if (fr.status == SamplingStatus::kSolved && PathPieces(air, fr.states, &fp)) {
      Plan p = PlanFromPieces(model_, fp);
      if (request.shorten) ShortenPlan(air, &p);
      ComparePureFlight(std::move(p), &result);
    }
  }
  return result;
}

}  // namespace capsule::planner
