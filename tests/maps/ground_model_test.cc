// The ground model against the known geometry of the scenario maps (docs/maps.md) and
// the real indoor map geb079.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <queue>
#include <set>
#include <vector>

#include "capsule/maps/ground_model.h"
#include "capsule/maps/map_file.h"
#include "capsule/maps/map_models.h"
#include "capsule/maps/scenarios.h"
#include "capsule/robot/robot_file.h"
#include "support/shared_data.h"

namespace capsule::maps {
namespace {

GroundRules DefaultRules() { return FromRobot(robot::LoadRobot("")); }

// Through the file format, as a user gets it.
VoxelGrid Scenario(const std::string& name, ScenarioOptions o = {}) {
  return LoadMapFromBytes(MapToBtBytes(MakeScenario(name, o)), name).grid;
}

const Surface& OnlySurface(const GroundModel& g, double x, double y) {
  const auto ids = g.SurfacesAt(x, y);
  EXPECT_EQ(ids.size(), 1u) << "at " << x << ", " << y;
  return g.surface(ids.at(0));
}

// Surfaces reachable from `start` over the connectivity graph.
std::set<std::uint32_t> Reachable(const GroundModel& g, SurfaceId start) {
  std::set<std::uint32_t> seen{start.value};
  std::queue<SurfaceId> q;
  q.push(start);
  while (!q.empty()) {
    const NeighbourList n = g.Neighbours(q.front());
    q.pop();
    for (int e = 0; e < n.count; ++e) {
      if (seen.insert(n.edges[e].to.value).second) q.push(n.edges[e].to);
    }
  }
  return seen;
}

TEST(GroundRules, FilledFromTheRobotFile) {
  const GroundRules r = DefaultRules();
  EXPECT_DOUBLE_EQ(r.max_slope_deg, 12.0);
  EXPECT_DOUBLE_EQ(r.max_step_m, 0.03);
  EXPECT_DOUBLE_EQ(r.footprint_radius_m, 0.24);  // half the 0.48 m width
  EXPECT_DOUBLE_EQ(r.robot_height_m, 0.28);
  EXPECT_EQ(r.unknown_roll, RollUnknown::kHeadRoom);
  EXPECT_EQ(r.unknown_fly, UnknownPolicy::kObstacle);
  EXPECT_EQ(r.conditioning.floor, FloorMode::kAuto);
  EXPECT_DOUBLE_EQ(r.conditioning.blind_band_m, 0.2);
}

TEST(GroundModel, InclineSlopeCliffAndConnectivity) {
  const VoxelGrid grid = Scenario("incline_cliff");  // 0.05 m
  const GroundModel g(grid, DefaultRules());
  // Ramp from x = 3 to 8.671 at 10 degrees: every cell whose fit window (0.5 m) lies on
  // the ramp reads 10 +- 0.5 degrees, and the ramp is traversable.
  std::vector<double> slopes;
  for (double x = 3.6; x < 8.0; x += 0.05) {
    for (double y = 1.0; y < 3.0; y += 0.25) {
      const Surface& s = OnlySurface(g, x, y);
      slopes.push_back(s.slope_deg);
      EXPECT_NEAR(s.slope_deg, 10.0, 0.75) << "x " << x;
      EXPECT_EQ(s.cell_class, CellClass::kTraversable) << "x " << x;
      const double xc = g.PointOf(g.SurfacesAt(x, y)[0]).x();  // column centre
      EXPECT_NEAR(s.height_m, (xc - 3) * std::tan(10 * M_PI / 180), 0.05 / 2 + 1e-6);
    }
  }
  std::sort(slopes.begin(), slopes.end());
  EXPECT_NEAR(slopes[slopes.size() / 2], 10.0, 0.5);
  double mean = 0;
  for (double s : slopes) mean += s / slopes.size();
  EXPECT_NEAR(mean, 10.0, 0.5);
  // Flat start and platform.
  EXPECT_NEAR(OnlySurface(g, 1.5, 2.0).slope_deg, 0.0, 1e-6);
  EXPECT_NEAR(OnlySurface(g, 10.0, 2.0).height_m, 1.0, 1e-6);
  // The cliff at x = 11 to the cell: the last platform column is x 10.95..11.0.
  EXPECT_NEAR(OnlySurface(g, 10.975, 2.0).height_m, 1.0, 1e-6);
  EXPECT_NEAR(OnlySurface(g, 11.025, 2.0).height_m, 0.0, 1e-6);
  // The footprint (radius 0.24 m) must stay on the platform: traversable up to
  // x = 11 - 0.2, a drop ("step") within it; below the cliff the wall is in the way.
  // (The footprint is the columns whose centres lie within 0.24 m: 4 columns each side.)
  EXPECT_EQ(OnlySurface(g, 10.775, 2.0).cell_class, CellClass::kTraversable);
  EXPECT_EQ(OnlySurface(g, 10.825, 2.0).cell_class, CellClass::kStep);
  EXPECT_EQ(OnlySurface(g, 10.975, 2.0).cell_class, CellClass::kStep);
  EXPECT_EQ(OnlySurface(g, 11.025, 2.0).cell_class, CellClass::kNoClearance);
  EXPECT_EQ(OnlySurface(g, 11.275, 2.0).cell_class, CellClass::kTraversable);
  // Map border: the footprint leaves the map (unknown beyond) within 0.24 m of y = 0.
  EXPECT_EQ(OnlySurface(g, 5.0, 0.125).cell_class, CellClass::kUnknown);

  // Roll from the start up onto the platform, never down the cliff.
  const auto start = g.SurfaceUnder({1.0, 2.0, 0.14}, 0.5);
  ASSERT_TRUE(start.has_value());
  const auto reach = Reachable(g, *start);
  const auto platform = g.SurfaceUnder({10.0, 2.0, 1.2}, 0.5);
  const auto beyond = g.SurfaceUnder({13.0, 2.0, 0.2}, 0.5);
  ASSERT_TRUE(platform && beyond);
  EXPECT_TRUE(reach.count(platform->value));
  EXPECT_FALSE(reach.count(beyond->value));
  // The edges up the ramp carry its grade.
  const auto mid = g.SurfaceUnder({6.0, 2.0, 0.6}, 0.5);
  ASSERT_TRUE(mid.has_value());
  const NeighbourList n = g.Neighbours(*mid);
  ASSERT_EQ(n.count, 8);
  bool saw_uphill = false;
  for (int e = 0; e < n.count; ++e) {
    const Eigen::Vector3d d = g.PointOf(n.edges[e].to) - g.PointOf(*mid);
    if (d.x() > 0 && std::abs(d.y()) < 1e-9) {
      saw_uphill = true;
      EXPECT_NEAR(n.edges[e].grade_deg, 10.0, 0.75);
    }
  }
  EXPECT_TRUE(saw_uphill);
}

TEST(GroundModel, VoxelisedSlopeAtCoarseResolution) {
  ScenarioOptions o;
  o.resolution_m = 0.1;
  const GroundModel g(Scenario("incline_cliff", o), DefaultRules());
  std::vector<double> slopes;
  for (double x = 4.1; x < 7.6; x += 0.1) slopes.push_back(OnlySurface(g, x, 2.05).slope_deg);
  std::sort(slopes.begin(), slopes.end());
  EXPECT_NEAR(slopes[slopes.size() / 2], 10.0, 0.5);
  EXPECT_GT(slopes.front(), 9.0);
  EXPECT_LT(slopes.back(), 11.0);
}

TEST(GroundModel, RoughTwoCentimetreBlocksPassEightCentimetreBlocksDoNot) {
  const GroundModel g(Scenario("rough"), DefaultRules());  // 0.01 m
  EXPECT_NEAR(g.step_threshold_m(), 0.04, 1e-12);
  int a_total = 0, a_ok = 0, b_total = 0, b_ok = 0;
  for (double x = 1.3; x < 2.7; x += 0.05) {
    for (double y = 0.55; y < 1.05; y += 0.05) {
      ++a_total;
      a_ok += OnlySurface(g, x, y).cell_class == CellClass::kTraversable;
    }
    for (double y = 1.95; y < 2.45; y += 0.05) {
      ++b_total;
      b_ok += OnlySurface(g, x, y).cell_class == CellClass::kTraversable;
    }
  }
  EXPECT_EQ(a_ok, a_total) << "2-3 cm field: every cell passable";
  EXPECT_EQ(b_ok, 0) << "8 cm field: no cell passable";
  // Per neighbour: a column next to an 8 cm tile edge sees the 8 cm rise.
  {
    bool saw_8cm = false;
    for (double x = 1.005; x < 2.0 && !saw_8cm; x += 0.01) {
      const auto id = g.SurfacesAt(x, 2.005).at(0);
      for (const NeighbourStep& n : g.NeighbourSteps(id)) {
        ASSERT_TRUE(n.to.has_value());
        if (std::abs(std::abs(n.dz_m) - 0.08) < 1e-6 && std::abs(n.step_m - 0.08) < 0.002) saw_8cm = true;
      }
    }
    EXPECT_TRUE(saw_8cm);
  }
  // Steps seen where they are: at most 3 cm in field A, 8 cm in field B.
  double max_a = 0, max_b = 0;
  for (double x = 1.05; x < 2.95; x += 0.01) {
    for (double y = 0.35; y < 1.25; y += 0.01) max_a = std::max<double>(max_a, OnlySurface(g, x, y).step_m);
    for (double y = 1.75; y < 2.65; y += 0.01) max_b = std::max<double>(max_b, OnlySurface(g, x, y).step_m);
  }
  EXPECT_NEAR(max_a, 0.03, 0.005);
  EXPECT_NEAR(max_b, 0.08, 0.005);
}

TEST(GroundModel, BuildingFloorsAreSeparateLevels) {
  const GroundModel g(Scenario("building"), DefaultRules());
  // Inside the building (x 6.3..17.7, y 3.3..12.7) away from the stairwell: the ground
  // floor at 0, the first floor at 3.3, the roof at 6.3.
  const auto ids = g.SurfacesAt(10.05, 8.05);
  ASSERT_EQ(ids.size(), 3u);
  EXPECT_NEAR(g.surface(ids[0]).height_m, 0.0, 1e-6);
  EXPECT_NEAR(g.surface(ids[1]).height_m, 3.3, 1e-6);
  EXPECT_NEAR(g.surface(ids[2]).height_m, 6.3, 1e-6);
  for (const auto id : ids) EXPECT_EQ(g.surface(id).cell_class, CellClass::kTraversable);
  EXPECT_NEAR(g.surface(ids[0]).clearance_m, 3.0, 1e-6);
  EXPECT_GT(g.summary().multi_level_columns, 10000u);
  // SurfaceUnder picks the floor a point stands on.
  EXPECT_EQ(g.SurfaceUnder({10.05, 8.05, 3.45}, 0.5)->value, ids[1].value);
  EXPECT_EQ(g.SurfaceUnder({10.05, 8.05, 0.15}, 0.5)->value, ids[0].value);
  EXPECT_FALSE(g.SurfaceUnder({10.05, 8.05, 2.0}, 0.5).has_value());
  // The stairs (0.3 m risers) are steps; the floors are not joined by rolling.
  const auto stair = g.SurfaceUnder({15.95, 12.1, 2.0}, 0.5);  // step 6 of 11, top 1.8 m
  ASSERT_TRUE(stair.has_value());
  EXPECT_NEAR(g.surface(*stair).height_m, 1.8, 1e-6);
  EXPECT_EQ(g.surface(*stair).cell_class, CellClass::kStep);
  const auto reach = Reachable(g, ids[0]);
  EXPECT_FALSE(reach.count(ids[1].value));
  // Out through the west door onto the ground outside.
  const auto outside = g.SurfaceUnder({3.0, 8.0, 0.15}, 0.5);
  ASSERT_TRUE(outside.has_value());
  EXPECT_TRUE(reach.count(outside->value));
}

TEST(GroundModel, WallGapAndCanyon) {
  const GroundModel wall(Scenario("wall"), DefaultRules());
  const auto west = wall.SurfaceUnder({5.0, 10.0, 0.15}, 0.5);
  const auto east = wall.SurfaceUnder({25.0, 10.0, 0.15}, 0.5);
  ASSERT_TRUE(west && east);
  EXPECT_TRUE(Reachable(wall, *west).count(east->value)) << "through the gap at y 17..18.5";
  // The wall top (2.5 m) is a surface, but 0.4 m is too narrow for the footprint.
  EXPECT_EQ(OnlySurface(wall, 14.25, 10.05).cell_class, CellClass::kStep);
  EXPECT_NEAR(OnlySurface(wall, 14.25, 10.05).height_m, 2.5, 1e-6);

  const GroundModel canyon(Scenario("canyon"), DefaultRules());
  EXPECT_EQ(OnlySurface(canyon, 5.05, 11.0).cell_class, CellClass::kTraversable);  // channel floor
  EXPECT_NEAR(OnlySurface(canyon, 5.05, 11.0).height_m, 0.0, 1e-6);
  EXPECT_NEAR(OnlySurface(canyon, 5.05, 2.0).height_m, 6.0, 1e-6);  // plateau
}

// A wall 0.3 m high and 0.4 m thick (x 2.8..3.2) across a flat 6 x 2 m map, at 0.1 and
// 0.2 m voxels. As an occupancy map holds it (every voxel the wall reaches is occupied:
// ceil(0.3 / r) voxels, a top at 0.3 m at 0.1 m and at 0.4 m at 0.2 m) it is a step at
// both resolutions: nothing rolls from x 1.5 to x 4.5. Cut to the voxels whose centres
// lie below 0.3 m it is one voxel, 0.2 m, at 0.2 m, and a one-voxel rise is below the
// step threshold T = max_step_m + r = 0.23 m there (docs/maps.md, "Resolution"): the
// ground rolls over it. That is the map's quantisation, not the rule's: at 0.2 m a
// 0.2 m rise cannot be told from a voxelised gentle slope.
VoxelGrid LowWallMap(double r, int wall_voxels) {
  auto cells = [r](double m) { return static_cast<int>(std::lround(m / r)); };
  const int nx = cells(6.0), ny = cells(2.0), floor_voxels = 2, nz = floor_voxels + cells(2.0);
  VoxelGrid g(r, {0, 0, -floor_voxels}, {nx, ny, nz});
  g.FillBox({0, 0, 0}, {nx, ny, floor_voxels}, Voxel::kOccupied);
  g.FillBox({0, 0, floor_voxels}, {nx, ny, nz}, Voxel::kFree);
  g.FillBox({cells(2.8), 0, floor_voxels}, {cells(3.2), ny, floor_voxels + wall_voxels}, Voxel::kOccupied);
  return g;
}

bool RollsAcross(const GroundModel& g) {
  const auto west = g.SurfaceUnder({1.5, 1.0, 0.1}, 0.3);
  const auto east = g.SurfaceUnder({4.5, 1.0, 0.1}, 0.3);
  EXPECT_TRUE(west && east);
  return west && east && Reachable(g, *west).count(east->value) > 0;
}

TEST(GroundModel, LowWallIsAStepAtCoarseResolutionAsAnOccupancyMapHoldsIt) {
  for (const double r : {0.1, 0.2}) {
    const int occupied = static_cast<int>(std::ceil(0.3 / r - 1e-9));  // 3, 2
    const GroundModel g(LowWallMap(r, occupied), DefaultRules());
    EXPECT_FALSE(RollsAcross(g)) << "r " << r;
    const Surface& top = OnlySurface(g, 3.0 + 0.5 * r, 1.0 + 0.5 * r);
    EXPECT_NEAR(top.height_m, occupied * r, 1e-6) << "r " << r;
    const Surface& before = OnlySurface(g, 2.8 - 0.5 * r, 1.0 + 0.5 * r);
    EXPECT_NE(before.cell_class, CellClass::kTraversable) << "r " << r;
    std::printf("r %.1f: wall top %.2f m, the cell before it %s, step %.3f m (T %.2f m)\n", r, top.height_m,
                ToString(before.cell_class), before.footprint_step_m, g.step_threshold_m());
  }
  // The wall cut to the voxels whose centres lie below 0.3 m: one voxel at 0.2 m.
  const GroundModel cut(LowWallMap(0.2, 1), DefaultRules());
  EXPECT_TRUE(RollsAcross(cut)) << "a 0.2 m rise is below T = 0.23 m at 0.2 m";
}

TEST(GroundModel, UnknownPolicyFree) {
  GroundRules rules = DefaultRules();
  rules.unknown_roll = RollUnknown::kFree;
  const GroundModel g(Scenario("incline_cliff"), rules);
  // Above the 3 m ceiling is unknown: free under this policy, so clearance is unbounded.
  EXPECT_TRUE(std::isinf(OnlySurface(g, 1.0, 2.0).clearance_m));
}

TEST(GroundModel, Geb079CorridorFloorIsTraversableWallsAreNot) {
  CAPSULE_SHARED_FILE_OR_SKIP(path, "maps/geb079.bt");
  const LoadedMap m = LoadMap(path);
  const GroundModel g(m.grid, DefaultRules());
  // The corridor runs along x from about -6 to 28 m between walls at |y| ~ 1.3 m; its
  // floor is at z 0 (one voxel lower, -0.08, at its west end).
  int samples = 0, floor = 0, traversable = 0;
  for (double x = -4.0; x < 27.0; x += 0.5) {
    for (double y = -0.6; y <= 0.6 + 1e-9; y += 0.3) {
      ++samples;
      const auto id = g.SurfaceUnder({x, y, 0.1}, 0.4);
      if (!id || std::abs(g.surface(*id).height_m) > 0.1) continue;
      ++floor;
      traversable += g.surface(*id).cell_class == CellClass::kTraversable;
    }
  }
  EXPECT_GT(floor, 0.95 * samples);
  EXPECT_GT(traversable, 0.85 * floor);
  // The walls: no traversable floor at |y| 1.3 .. 1.4 m anywhere along the corridor.
  int wall_samples = 0, wall_traversable = 0;
  for (double x = -4.0; x < 27.0; x += 0.25) {
    for (double y : {-1.4, -1.3, 1.3, 1.4}) {
      ++wall_samples;
      const auto id = g.SurfaceUnder({x, y, 0.1}, 0.4);
      wall_traversable += id && g.surface(*id).cell_class == CellClass::kTraversable;
    }
  }
  EXPECT_LT(wall_traversable, 0.02 * wall_samples);
}

// Corridor samples (every 0.25 m in x from -4 to 27 m, every 0.15 m in |y| <= 0.6 m)
// on the floor (abs(z) <= 0.1) and traversable there.
std::array<int, 2> Geb079CorridorFloorAndTraversable(const GroundModel& g) {
  int floor = 0, traversable = 0;
  for (double x = -4.0; x < 27.0; x += 0.25) {
    for (double y = -0.6; y <= 0.6 + 1e-9; y += 0.15) {
      const auto id = g.SurfaceUnder({x, y, 0.1}, 0.4);
      if (!id || std::abs(g.surface(*id).height_m) > 0.1) continue;
      ++floor;
      traversable += g.surface(*id).cell_class == CellClass::kTraversable;
    }
  }
  return {floor, traversable};
}

// Conditioning (floor, band, holes, tubes) takes nothing from the corridor's rolling:
// the free voxels under the floor at the door's threshold (x 11 .. 11.3 m, z -0.24 ..
// -0.16 m, unknown under them, the floor voxel right above) get no inferred floor,
// whose surface would read as a 0.24 m step under the footprints beside it.
TEST(GroundModel, Geb079ConditioningKeepsTheCorridorRollable) {
  CAPSULE_SHARED_FILE_OR_SKIP(path, "maps/geb079.bt");
  const GroundRules rules = DefaultRules();
  const GroundModel as_read(LoadMap(path).grid, rules);
  const LoadedMapModels conditioned = LoadMapModels(path, rules);
  const auto before = Geb079CorridorFloorAndTraversable(as_read);
  const auto after = Geb079CorridorFloorAndTraversable(conditioned.models.ground);
  std::printf("geb079 corridor samples: floor %d as read, %d conditioned; traversable %d as read, %d conditioned; "
              "%zu free runs capped too low for a floor, %zu tube voxels\n",
              before[0], after[0], before[1], after[1], conditioned.models.conditioning.report.capped_bottoms,
              conditioned.models.conditioning.report.tube_voxels);
  EXPECT_GE(after[0], before[0]);
  EXPECT_GE(after[1], before[1]);
  EXPECT_GT(conditioned.models.conditioning.report.capped_bottoms, 0u);
  // Both door-side cells stay traversable.
  for (const double x : {11.0, 11.25}) {
    const auto id = conditioned.models.ground.SurfaceUnder({x, 0.15, 0.1}, 0.4);
    ASSERT_TRUE(id) << x;
    EXPECT_EQ(conditioned.models.ground.surface(*id).cell_class, CellClass::kTraversable) << x;
  }
}

}  // namespace
}  // namespace capsule::maps
