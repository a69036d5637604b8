// The lattice planner: A* and Dijkstra against brute-force enumeration of every simple
// path on tiny hand-built maps, edge costs against the cost model, and the lattice's
// geometric rules (clearance of air nodes, take-off only from traversable cells).
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <cmath>
#include <limits>
#include <map>
#include <set>
#include <vector>

#include "capsule/maps/distance_field.h"
#include "capsule/maps/ground_model.h"
#include "capsule/maps/map_models.h"
#include "capsule/planner/lattice.h"
#include "capsule/planner/mission.h"
#include "capsule/robot/robot_file.h"

namespace capsule::planner {
namespace {

using formats::Mode;
using formats::Plan;
using formats::PlanStatus;

// A small box at 0.1 m: ground z 0 (top of the voxel layer k = 0, z from -0.1), free up
// to the top, an optional ridge across all y at column ridge_i of height ridge_h_voxels.
maps::VoxelGrid TinyMap(int nx, int ny, int nz, int ridge_i, int ridge_h_voxels) {
  maps::VoxelGrid g(0.1, {0, 0, -1}, {nx, ny, nz});
  g.FillBox({0, 0, 0}, {nx, ny, 1}, maps::Voxel::kOccupied);
  g.FillBox({0, 0, 1}, {nx, ny, nz}, maps::Voxel::kFree);
  if (ridge_i >= 0) g.FillBox({ridge_i, 0, 1}, {ridge_i + 1, ny, 1 + ridge_h_voxels}, maps::Voxel::kOccupied);
  return g;
}

// Every node reachable from `start` and its edges.
std::map<NodeId, std::vector<LatticeEdge>> Graph(const Lattice& lattice, NodeId start) {
  std::map<NodeId, std::vector<LatticeEdge>> graph;
  std::vector<NodeId> todo{start};
  while (!todo.empty()) {
    const NodeId n = todo.back();
    todo.pop_back();
    if (graph.count(n)) continue;
    std::vector<LatticeEdge> e;
    lattice.Successors(n, &e);
    for (const auto& x : e) {
      if (!graph.count(x.to)) todo.push_back(x.to);
    }
    graph[n] = std::move(e);
  }
  return graph;
}

// Brute force: every simple path from n to goal, depth first. A partial path whose
// cost already reaches the best complete one is cut (costs are >= 0, so it cannot end
// cheaper): this is exhaustive enumeration with the obvious bound, no heuristic.
void Enumerate(const std::map<NodeId, std::vector<LatticeEdge>>& graph, NodeId n, NodeId goal, double cost,
               std::set<NodeId>* on_path, double* best, std::size_t* paths) {
  if (cost >= *best) return;
  if (n == goal) {
    *best = cost;
    ++*paths;
    return;
  }
  for (const auto& e : graph.at(n)) {
    if (on_path->count(e.to)) continue;
    on_path->insert(e.to);
    Enumerate(graph, e.to, goal, cost + e.cost, on_path, best, paths);
    on_path->erase(e.to);
  }
}

// A small robot (a 0.1 m box, so a 0.1 m capsule) so that a tiny map holds air nodes;
// unknown space free so that the map's edge does not wall it in.
maps::GroundRules SmallRules(const robot::Robot& robot) {
  maps::GroundRules r = maps::FromRobot(robot);
  r.robot_height_m = r.robot_length_m = r.robot_width_m = 0.1;
  r.footprint_radius_m = 0.05;
  r.clearance_margin_m = 0;
  r.unknown_roll = maps::RollUnknown::kFree;
  r.unknown_fly = maps::UnknownPolicy::kFree;
  return r;
}

struct Fixture {
  Fixture(const maps::VoxelGrid& grid, const robot::Robot& robot, const LatticeOptions& options)
      : ground(grid, SmallRules(robot)),
        field(grid, SmallRules(robot).unknown_fly),
        model(robot),
        lattice(ground, field, model, {}, options) {}
  maps::GroundModel ground;
  maps::DistanceField field;
  CostModel model;
  Lattice lattice;
  NodeId Wheel(double x, double y) const {
    const auto s = ground.SurfacesAt(x, y);
    EXPECT_FALSE(s.empty());
    return lattice.WheelNode(s.back());
  }
};

robot::Robot SmallRobot(const std::vector<std::string>& overrides = {}) { return robot::LoadRobot("", overrides); }

TEST(Lattice, EdgeCostsAreTheCostModel) {
  const maps::VoxelGrid grid = TinyMap(9, 7, 12, -1, 0);
  const Fixture f(grid, SmallRobot(), LatticeOptions{});
  const NodeId a = f.Wheel(0.45, 0.45);
  std::vector<LatticeEdge> edges;
  f.lattice.Successors(a, &edges);
  int wheel = 0, knight = 0, takeoff = 0;
  for (const auto& e : edges) {
    const Eigen::Vector3d pa = f.lattice.Position(a), pb = f.lattice.Position(e.to);
    EXPECT_NEAR(e.cost, f.model.Objective(f.model.Segment(e.mode, {pa, pb})), 1e-9);
    if (e.mode == Mode::kWheel) {
      ++wheel;
      const double d = (pb - pa).norm();
      if (d > 0.15) {
        ++knight;
        EXPECT_NEAR(d, 0.1 * std::sqrt(5.0), 1e-9);
      }
    } else if (e.mode == Mode::kTakeoff) {
      ++takeoff;
      EXPECT_TRUE(Lattice::IsAir(e.to));
      EXPECT_NEAR(pb.x(), pa.x(), 1e-9);
      EXPECT_GT(pb.z(), pa.z());
    }
  }
  EXPECT_EQ(wheel, 16);  // 16-connected on flat open ground
  EXPECT_EQ(knight, 8);
  EXPECT_EQ(takeoff, 1);  // column 4, 4 is on the stride-2 sub-lattice
  EXPECT_NEAR(f.lattice.Position(a).z(), 0.14, 1e-9);  // wheel radius above the ground
}

TEST(Lattice, AirNodesKeepTheirClearance) {
  const maps::VoxelGrid grid = TinyMap(9, 7, 12, 4, 4);
  const Fixture f(grid, SmallRobot(), LatticeOptions{});
  int valid = 0;
  for (int i = 0; i < 9; i += 2) {
    for (int j = 0; j < 7; j += 2) {
      for (int k = 0; k < 12; k += 2) {
        const NodeId n = f.lattice.AirNode(i, j, k);
        if (!f.lattice.AirValid(n)) continue;
        ++valid;
        EXPECT_GE(f.field.AtVoxel(i, j, k), f.lattice.air_clearance_m());
      }
    }
  }
  EXPECT_GT(valid, 10);
  EXPECT_FALSE(f.lattice.AirValid(f.lattice.AirNode(1, 0, 0)));  // off the sub-lattice
}

void CompareWithBruteForce(const maps::VoxelGrid& grid, const robot::Robot& robot, const LatticeOptions& options,
                           double xs, double xg, bool expect_flight) {
  const Fixture f(grid, robot, options);
  const NodeId s = f.Wheel(xs, 0.05), g = f.Wheel(xg, 0.05);
  const auto graph = Graph(f.lattice, s);
  ASSERT_TRUE(graph.count(g)) << "goal unreachable in the test map";
  double best = std::numeric_limits<double>::infinity();
  std::size_t paths = 0;
  std::set<NodeId> on_path{s};
  Enumerate(graph, s, g, 0.0, &on_path, &best, &paths);
  const SearchResult astar = ShortestPath(f.lattice, s, g, true);
  const SearchResult dijkstra = ShortestPath(f.lattice, s, g, false);
  ASSERT_EQ(astar.status, SearchStatus::kSolved);
  ASSERT_EQ(dijkstra.status, SearchStatus::kSolved);
  EXPECT_NEAR(astar.cost, best, 1e-9 * best) << graph.size() << " nodes, " << paths << " improving paths";
  EXPECT_NEAR(dijkstra.cost, best, 1e-9 * best);
  // The path's own cost is the sum of its edges, and the plan made of it prices the same
  // plus its take-off stop (plan.h).
  const Plan plan = PlanFromPath(f.lattice, f.model, astar);
  EXPECT_NEAR(plan.objective, best + TakeoffStopObjective(f.model, plan.segments), 1e-9 * best);
  const bool flies = std::count(astar.edge_modes.begin(), astar.edge_modes.end(), Mode::kTakeoff) > 0;
  EXPECT_EQ(flies, expect_flight);
  std::printf("brute force: %zu nodes, %zu improving paths, optimum %.6f J\n", graph.size(), paths, best);
}

TEST(Lattice, MatchesBruteForceRolling) {
  // 9 x 3 columns, stride 4: mostly wheel nodes, flight possible but dear.
  LatticeOptions o;
  o.air_stride = 4;
  CompareWithBruteForce(TinyMap(9, 3, 9, -1, 0), SmallRobot(), o, 0.15, 0.75, false);
}

TEST(Lattice, MatchesBruteForceOverARidge) {
  // A 0.3 m ridge across the map: the only way is take-off, flight, landing.
  LatticeOptions o;
  o.air_stride = 4;
  CompareWithBruteForce(TinyMap(9, 2, 13, 4, 3), SmallRobot(), o, 0.05, 0.85, true);
}

TEST(Lattice, MatchesBruteForceWithCheapFlight) {
  LatticeOptions o;
  o.air_stride = 4;
  CompareWithBruteForce(TinyMap(9, 2, 9, -1, 0), SmallRobot({"planning.air_power_factor=0.002", "planning.takeoff_align_s=0",
                                                             "planning.takeoff_spinup_s=0",
                                                             "planning.wheel_power_w=50"}),
                        o, 0.05, 0.85, true);
}

TEST(Lattice, NoPathIsAStatus) {
  LatticeOptions o;
  o.air_stride = 4;
  o.fly = false;
  const maps::VoxelGrid grid = TinyMap(9, 5, 13, 4, 3);
  const Fixture f(grid, SmallRobot(), o);
  const SearchResult r = ShortestPath(f.lattice, f.Wheel(0.05, 0.05), f.Wheel(0.85, 0.05));
  EXPECT_EQ(r.status, SearchStatus::kNoPath);
  EXPECT_GT(r.expanded, 5u);
}

// A room 6 x 3 x 3 m at 0.1 m split by a wall at x 3.0 .. 3.1 m from floor to ceiling,
// with a square window of `window_voxels` at y 1.5 m, z 1.45 m (its centre).
maps::VoxelGrid WallWithWindow(int window_voxels) {
  maps::VoxelGrid g(0.1, {0, 0, -1}, {60, 30, 31});
  g.FillBox({0, 0, 0}, {60, 30, 1}, maps::Voxel::kOccupied);
  g.FillBox({0, 0, 1}, {60, 30, 31}, maps::Voxel::kFree);
  g.FillBox({30, 0, 1}, {31, 30, 31}, maps::Voxel::kOccupied);
  const int j0 = 15 - window_voxels / 2, k0 = 15 - window_voxels / 2;
  g.FillBox({30, j0, k0}, {31, j0 + window_voxels, k0 + window_voxels}, maps::Voxel::kFree);
  return g;
}

MissionResult ThroughTheWall(const MissionPlanner& mp, NarrowPassages narrow) {
  MissionRequest r;
  r.start = {1, 1.5};
  r.goal = {5, 1.5};
  r.lattice.air_stride = DefaultAirStride(0.1);
  r.lattice.narrow_passages = narrow;
  r.compare_pure_flight = false;
  return mp.Run(r);
}

// A 0.9 m window: the robot's ball (0.58 m across) fits, but the field's distance at
// the window's centre, 0.5 m, is below the wide nodes' clearance (0.55 m at stride 2):
// only narrow nodes pass it, and the default searches them when the wide nodes fail.
TEST(Lattice, NarrowPassagesAreTheFallbackThroughAWindow) {
  const robot::Robot robot = SmallRobot();
  const MissionPlanner mp(maps::BuildMapModels(WallWithWindow(9), maps::FromRobot(robot)), robot, "window");
  const MissionResult off = ThroughTheWall(mp, NarrowPassages::kOff);
  EXPECT_EQ(off.plan.status, PlanStatus::kNoPath);
  EXPECT_EQ(off.search.status, SearchStatus::kNoPath);
  const MissionResult fallback = ThroughTheWall(mp, NarrowPassages::kFallback);
  ASSERT_EQ(fallback.plan.status, PlanStatus::kSolved) << fallback.tried;
  EXPECT_GT(fallback.plan.EnergyOf(Mode::kAir), 0);
  ASSERT_EQ(fallback.notes.size(), 1u);
  EXPECT_NE(fallback.notes[0].find("narrow passages"), std::string::npos) << fallback.notes[0];
  const MissionResult on = ThroughTheWall(mp, NarrowPassages::kOn);
  ASSERT_EQ(on.plan.status, PlanStatus::kSolved);
  EXPECT_DOUBLE_EQ(fallback.search.cost, on.search.cost);
  std::printf("0.9 m window: no path without narrow nodes; %.1f J with them (search %.1f J)\n",
              fallback.plan.total.energy_j, fallback.search.cost);
}

// A 1.9 m window: the wide nodes pass it, so the fallback never runs and the plan is
// the one without narrow nodes; with them always on it costs no more.
TEST(Lattice, NarrowPassagesFallbackLeavesAWidePathAlone) {
  const robot::Robot robot = SmallRobot();
  const MissionPlanner mp(maps::BuildMapModels(WallWithWindow(19), maps::FromRobot(robot)), robot, "window");
  const MissionResult off = ThroughTheWall(mp, NarrowPassages::kOff);
  const MissionResult fallback = ThroughTheWall(mp, NarrowPassages::kFallback);
  const MissionResult on = ThroughTheWall(mp, NarrowPassages::kOn);
  ASSERT_EQ(off.plan.status, PlanStatus::kSolved) << off.tried;
  ASSERT_EQ(fallback.plan.status, PlanStatus::kSolved);
  ASSERT_EQ(on.plan.status, PlanStatus::kSolved);
  EXPECT_EQ(fallback.search.cost, off.search.cost);
  EXPECT_EQ(fallback.search.expanded, off.search.expanded);
  EXPECT_EQ(fallback.plan.total.energy_j, off.plan.total.energy_j);
  EXPECT_TRUE(fallback.notes.empty());
  EXPECT_LE(on.search.cost, off.search.cost + 1e-9);
  std::printf("1.9 m window: %.1f J without narrow nodes and as a fallback, %.1f J with them always (search %.1f, "
              "%.1f J)\n",
              off.plan.total.energy_j, on.plan.total.energy_j, off.search.cost, on.search.cost);
}

}  // namespace
}  // namespace capsule::planner
