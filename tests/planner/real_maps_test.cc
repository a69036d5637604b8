// Planning on real-style maps (tests/support/real_maps.h: shipped scenarios scanned by a
// lidar at 0.2 m and a forward depth camera, no floor in the result) against the
// original maps, through the one map set-up (conditioning, then the models):
//   - at least 90 % of the original's traversable cells are traversable (a cell: a
//     surface of a column, matched by height within two voxels), at most 1 % of its
//     other cells become traversable;
//   - the lattice plan between the scenario tests' start and goal, with `capsule plan`'s
//     defaults, costs within 3 % of the plan on the original (the air layers lie at
//     fixed places of W, so the scanned grids, which begin lower, plan on the same
//     layers; AirLayers below: a grid that begins a voxel lower, same obstacles);
//   - a wall stays a wall and the cliff stays a drop: traversable surfaces of the real
//     map where the original has no surface near them (a floor inside a wall, at the
//     foot of the cliff) stay within the same 1 %;
//   - every planner returns within its time limit plus a margin on both maps, and on a
//     short straight roll, by the times the planner itself reports (planning_time_s +
//     pure_flight_time_s).
// One test a scenario (each scans its map once).
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "capsule/maps/map_file.h"
#include "capsule/maps/map_models.h"
#include "capsule/planner/mission.h"
#include "capsule/planner/sampling_planner.h"
#include "support/default_robot.h"
#include "support/real_maps.h"
#include "support/shared_data.h"

namespace capsule::planner {
namespace {

using test_support::DefaultRobot;
using test_support::RealScenario;

// The time limit of the limit checks and the margin over it: the set-up before the
// search, the work after the planner's own deadline (shortening, pricing, the pure
// flight's world) on a machine shared with other jobs (wall time), generously. A planner
// that never returns fails it all the same.
constexpr double kLimitS = 0.4;
constexpr double kMarginS = 3.0;

struct Cells {
  std::size_t traversable = 0, kept = 0;       // original traversable; of those, traversable in the real map
  std::size_t other = 0, became = 0;           // original not traversable; of those, traversable in the real map
  std::size_t invented = 0;  // traversable surfaces of the real map with no surface of the original near them
};

// Whether column (x, y) of `g` holds any surface within tol of h.
bool SurfaceNear(const maps::GroundModel& g, double x, double y, double h, double tol) {
  for (const maps::SurfaceId id : g.SurfacesAt(x, y)) {
    if (std::abs(g.surface(id).height_m - h) <= tol) return true;
  }
  return false;
}

// Whether column (x, y) of `g` holds a traversable surface within tol of h.
bool TraversableNear(const maps::GroundModel& g, double x, double y, double h, double tol) {
  for (const maps::SurfaceId id : g.SurfacesAt(x, y)) {
    const maps::Surface& s = g.surface(id);
    if (s.cell_class == maps::CellClass::kTraversable && std::abs(s.height_m - h) <= tol) return true;
  }
  return false;
}

Cells CompareCells(const maps::GroundModel& original, const maps::GroundModel& real) {
  Cells c;
  const double tol = 2 * original.resolution_m() + 1e-6;
  for (int j = 0; j < original.ny(); ++j) {
    for (int i = 0; i < original.nx(); ++i) {
      const double x = original.ColumnX(i), y = original.ColumnY(j);
      for (int k = 0; k < original.SurfaceCount(i, j); ++k) {
        const maps::SurfaceId id{original.FirstSurface(i, j).value + static_cast<std::uint32_t>(k)};
        const maps::Surface& s = original.surface(id);
        const bool now = TraversableNear(real, x, y, s.height_m, tol);
        if (s.cell_class == maps::CellClass::kTraversable) {
          ++c.traversable;
          c.kept += now;
        } else {
          ++c.other;
          c.became += now;
        }
      }
    }
  }
  // A floor inside a wall or at the foot of the cliff would be ground the original lacks.
  for (int j = 0; j < real.ny(); ++j) {
    for (int i = 0; i < real.nx(); ++i) {
      const double x = real.ColumnX(i), y = real.ColumnY(j);
      for (const maps::SurfaceId id : real.SurfacesAt(x, y)) {
        const maps::Surface& s = real.surface(id);
        if (s.cell_class == maps::CellClass::kTraversable && !SurfaceNear(original, x, y, s.height_m, tol)) {
          ++c.invented;
        }
      }
    }
  }
  return c;
}

// `capsule plan`'s request between the scenario's start and goal.
MissionRequest Request(const RealScenario& s, double resolution_m, const std::string& planner) {
  MissionRequest r;
  r.start = s.start;
  r.goal = s.goal;
  r.planner = planner;
  r.lattice.air_stride = DefaultAirStride(resolution_m);
  return r;
}

// Every planner on `mp` under kLimitS: the reported times stay within the margin.
// Returns the longest time a planner took.
double ExpectTimeLimitsHold(const MissionPlanner& mp, const RealScenario& s, const std::string& which) {
  std::vector<std::string> planners = SamplingPlannerNames();
  planners.push_back("lattice");
  double longest = 0;
  for (const std::string& name : planners) {
    MissionRequest r = Request(s, mp.ground().resolution_m(), name);
    r.time_limit_s = kLimitS;
    const MissionResult m = mp.Run(r);
    const double used = m.plan.planning_time_s + m.plan.pure_flight_time_s;
    std::printf("%s %s %s: %.3f s planning + %.3f s pure flight, %s\n", s.name.c_str(), which.c_str(), name.c_str(),
                m.plan.planning_time_s, m.plan.pure_flight_time_s, formats::ToString(m.plan.status));
    EXPECT_LE(used, kLimitS + kMarginS) << s.name << " " << which << " " << name;
    longest = std::max(longest, used);
  }
  return longest;
}

class RealMap : public ::testing::TestWithParam<RealScenario> {
 protected:
  void SetUp() override {
    const RealScenario& s = GetParam();
    const maps::GroundRules rules = maps::FromRobot(Robot());
    original_ = std::make_unique<MissionPlanner>(
        maps::BuildMapModels(maps::LoadMap(test_support::ScenarioPath(s.name)).grid, rules), Robot(), s.name);
    scan_ = test_support::ScanScenario(s, original_->models());
    std::printf("%s: %s\n", s.name.c_str(), scan_.Summary().c_str());
    maps::LoadedMap real = maps::LoadMapFromBytes(scan_.bt_bytes, s.name + " scanned");
    std::printf("%s", real.info.Summary().c_str());
    real_ = std::make_unique<MissionPlanner>(maps::BuildMapModels(std::move(real.grid), rules), Robot(),
                                             s.name + " scanned");
    std::printf("%s", real_->models().conditioning.report.Report().c_str());
  }

  // The robot file's defaults; the sensor's mount height as the blind band.
  robot::Robot Robot() const {
    robot::Robot r = DefaultRobot();
    r.maps.sensor_blind_band_m = GetParam().mount_height_m;
    return r;
  }

  std::unique_ptr<MissionPlanner> original_, real_;
  maps::ScanResult scan_;
};

TEST_P(RealMap, CellsPlanAndTimeLimits) {
  const RealScenario& s = GetParam();
  // The scan has no floor: no occupied voxel with observed free space right above it
  // under the path's own columns is required; the real map's conditioning inferred one.
  EXPECT_GT(real_->models().conditioning.report.floor_columns, 0u);

  const Cells c = CompareCells(original_->ground(), real_->ground());
  const double kept = static_cast<double>(c.kept) / c.traversable;
  const double became = c.other > 0 ? static_cast<double>(c.became) / c.other : 0.0;
  std::printf("%s: traversable kept %zu of %zu (%.1f %%), others made traversable %zu of %zu (%.2f %%), "
              "traversable where the original has no surface %zu\n",
              s.name.c_str(), c.kept, c.traversable, 100 * kept, c.became, c.other, 100 * became, c.invented);
  EXPECT_GE(kept, 0.90);
  EXPECT_LE(became, 0.01);
  EXPECT_LE(c.invented, 0.01 * c.other);

  // The lattice's defaults, as `capsule plan` uses them: the scanned grid begins at
  // another height (its lowest observed voxel, less the layers the floor needs), but the
  // air layers lie at the same heights of W on both.
  const MissionResult on_original = original_->Run(Request(s, original_->ground().resolution_m(), "lattice"));
  const MissionResult on_real = real_->Run(Request(s, real_->ground().resolution_m(), "lattice"));
  ASSERT_EQ(on_original.plan.status, formats::PlanStatus::kSolved);
  ASSERT_EQ(on_real.plan.status, formats::PlanStatus::kSolved) << on_real.tried;
  const double ratio = on_real.plan.total.energy_j / on_original.plan.total.energy_j;
  std::printf("%s: lattice plan %.1f J on the original, %.1f J on the real-style map (ratio %.4f)\n", s.name.c_str(),
              on_original.plan.total.energy_j, on_real.plan.total.energy_j, ratio);
  EXPECT_NEAR(ratio, 1.0, 0.03);

  const double longest =
      std::max(ExpectTimeLimitsHold(*original_, s, "original"), ExpectTimeLimitsHold(*real_, s, "scanned"));
  // The row of docs/maps.md's table of these figures (grep '^|' of this test's output).
  std::printf("| %s | %zu of %zu (%.1f %%) | %zu of %zu (%.2f %%) | %zu | %.1f | %.1f | %+.2f %% | %.2f |\n",
              s.name.c_str(), c.kept, c.traversable, 100 * kept, c.became, c.other, 100 * became, c.invented,
              on_original.plan.total.energy_j, on_real.plan.total.energy_j, 100 * (ratio - 1), longest);
}

// A short straight roll on flat ground: its first plan costs its own lower bound, so the
// informed set is empty (the case in which OMPL's ordered sampler, SORRT*'s, never
// returns to the termination condition and an uncapped rejection sampler, BIT*'s, never
// returns at all). Every planner under the limit, by its own reported times.
TEST(TimeLimit, ShortStraightRollOnEveryPlanner) {
  const robot::Robot& robot = DefaultRobot();
  const MissionPlanner mp(maps::BuildMapModels(maps::LoadMap(test_support::ScenarioPath("wall")).grid,
                                               maps::FromRobot(robot)),
                          robot, "wall");
  RealScenario s;
  s.name = "wall short roll";
  s.start = {5, 2};
  s.goal = {5.6, 2};
  ExpectTimeLimitsHold(mp, s, "original");
}

// geb079's corridor, (-4, 0) -> (26, 0), as a pure flight with the default lattice
// (air stride 3 at 0.08 m, narrow passages as a fallback). Its door at x 11.3 .. 11.65 m
// is 0.80 m wide at its narrowest (x 11.40 m, y -0.48 .. 0.32 m) under a 2.24 m lintel,
// and the robot at any yaw with its margin is a ball of R = 0.29 m (0.58 m across), so
// it fits with 0.11 m to spare on each side; but the field's free radius there is 0.40
// .. 0.43 m at voxel centres, less than the lattice's wide-node clearance R + (s + 1) r
// sqrt(3) / 2 (0.57 m at air stride 3), so the wide nodes alone hold no pure flight
// (narrow passages off). Narrow nodes (R + r sqrt(3) / 2 = 0.36 m, at every voxel
// centre, each edge swept) pass it: the fallback search finds the flight.
TEST(Geb079, CorridorPureFlightThroughTheDoorWithTheDefaults) {
  CAPSULE_SHARED_FILE_OR_SKIP(path, "maps/geb079.bt");
  const robot::Robot& robot = DefaultRobot();
  const MissionPlanner mp(maps::LoadMapModels(path, maps::FromRobot(robot)).models, robot, "geb079");
  MissionRequest r;
  r.start = {-4, 0};
  r.goal = {26, 0};
  r.planner = "lattice";
  r.lattice.air_stride = DefaultAirStride(mp.ground().resolution_m());
  ASSERT_EQ(r.lattice.air_stride, 3);
  ASSERT_EQ(r.lattice.narrow_passages, NarrowPassages::kFallback);
  const MissionResult defaults = mp.Run(r);
  ASSERT_EQ(defaults.plan.status, formats::PlanStatus::kSolved) << defaults.tried;
  ASSERT_TRUE(defaults.pure_flight_total.has_value());
  std::printf("geb079 corridor: plan %.1f J (%s), pure flight %.1f J, %.2f s (searched in %.2f s)\n",
              defaults.plan.total.energy_j, formats::ToString(defaults.plan.status),
              defaults.pure_flight_total->energy_j, defaults.pure_flight_total->duration_s,
              defaults.plan.pure_flight_time_s);
  // Some 30 m of flight at hover power at the least (plus take-off and landing).
  EXPECT_GT(defaults.pure_flight_total->energy_j, 30 / 2.0 * 480);
  EXPECT_GT(defaults.pure_flight_total->energy_j, defaults.plan.total.energy_j);

  r.lattice.narrow_passages = NarrowPassages::kOff;
  const MissionResult wide_only = mp.Run(r);
  std::printf("geb079 corridor, wide nodes only: pure flight %s\n",
              wide_only.pure_flight_total ? "found" : "not possible");
  EXPECT_FALSE(wide_only.pure_flight_total.has_value());
  // The rolling plan needs no narrow node, so it is the same either way.
  EXPECT_EQ(wide_only.plan.total.energy_j, defaults.plan.total.energy_j);
}

// incline_cliff and the same map on a grid that begins one voxel (0.05 m, a quarter of
// the 0.2 m air spacing) lower, the added layer solid like the floor above it: the
// air nodes lie at the same points of W (the same valid nodes, voxel for voxel), and
// the lattice plan (1, 2) -> (15, 2) costs the same to 1e-6 (the same obstacles, the
// same layers). With each grid's layers through its own first voxel instead
// (air_origin_W there) no valid air node of one is a node of the other.
TEST(AirLayers, FixedInWOnAGridThatBeginsLower) {
  const robot::Robot& robot = DefaultRobot();
  const maps::GroundRules rules = maps::FromRobot(robot);
  const maps::VoxelGrid a = maps::LoadMap(test_support::ScenarioPath("incline_cliff")).grid;
  const std::array<int, 3> mi = a.min_index(), n = a.size();
  maps::VoxelGrid b(a.resolution_m(), {mi[0], mi[1], mi[2] - 1}, {n[0], n[1], n[2] + 1});
  for (int j = 0; j < n[1]; ++j) {
    for (int i = 0; i < n[0]; ++i) {
      b.Set(i, j, 0, a.at(i, j, 0));
      for (int k = 0; k < n[2]; ++k) b.Set(i, j, k + 1, a.at(i, j, k));
    }
  }
  ASSERT_EQ(a.at(0, 0, 0), maps::Voxel::kOccupied);
  const MissionPlanner on_a(maps::BuildMapModels(a, rules), robot, "incline_cliff");
  const MissionPlanner on_b(maps::BuildMapModels(std::move(b), rules), robot, "incline_cliff 0.05 m lower");
  ASSERT_EQ(on_b.field().min_index()[2], on_a.field().min_index()[2] - 1);

  // Over the voxels (i, j, k) of a (k + 1 of b): the valid air nodes of a, those valid on
  // both, and those valid on one only.
  struct Counts {
    std::size_t valid = 0, shared = 0, mismatched = 0;
  };
  auto compare = [&](const LatticeOptions& oa, const LatticeOptions& ob) {
    const Lattice la(on_a.ground(), on_a.field(), on_a.model(), {}, oa);
    const Lattice lb(on_b.ground(), on_b.field(), on_b.model(), {}, ob);
    Counts c;
    for (int j = 0; j < n[1]; ++j) {
      for (int i = 0; i < n[0]; ++i) {
        for (int k = 0; k < n[2]; ++k) {
          const bool va = la.AirValid(la.AirNode(i, j, k)), vb = lb.AirValid(lb.AirNode(i, j, k + 1));
          c.valid += va;
          c.shared += va && vb;
          c.mismatched += va != vb;
        }
      }
    }
    return c;
  };
  LatticeOptions defaults;
  defaults.air_stride = DefaultAirStride(a.resolution_m());
  ASSERT_EQ(defaults.air_stride, 4);
  const Counts fixed = compare(defaults, defaults);
  std::printf("air layers fixed in W: %zu valid air nodes, %zu of them valid on the grid 0.05 m lower, %zu differ\n",
              fixed.valid, fixed.shared, fixed.mismatched);
  EXPECT_GT(fixed.valid, 1000u);
  EXPECT_EQ(fixed.shared, fixed.valid);
  EXPECT_EQ(fixed.mismatched, 0u);

  // The layers over the start's floor (z = 0): 0.525 m is a valid node, the lowest voxel
  // centre clear of the floor (0.507 m), and the layer below it, 0.325 m, is not.
  const Lattice la(on_a.ground(), on_a.field(), on_a.model(), {}, defaults);
  EXPECT_TRUE(la.NearestAirNode({1.025, 2.025, 0.525}, 0.01).has_value());
  EXPECT_FALSE(la.NearestAirNode({1.025, 2.025, 0.325}, 0.01).has_value());

  LatticeOptions own_a = defaults, own_b = defaults;
  auto first_centre = [](const maps::DistanceField& f) {
    const double r = f.resolution_m();
    return Eigen::Vector3d((f.min_index()[0] + 0.5) * r, (f.min_index()[1] + 0.5) * r, (f.min_index()[2] + 0.5) * r);
  };
  own_a.air_origin_W = first_centre(on_a.field());
  own_b.air_origin_W = first_centre(on_b.field());
  const Counts own = compare(own_a, own_b);
  std::printf("air layers through each grid's first voxel: %zu valid air nodes, %zu of them valid on the other\n",
              own.valid, own.shared);
  EXPECT_GT(own.valid, 1000u);
  EXPECT_EQ(own.shared, 0u);

  MissionRequest r;
  r.start = {1, 2};
  r.goal = {15, 2};
  r.planner = "lattice";
  r.lattice = defaults;
  const MissionResult plan_a = on_a.Run(r), plan_b = on_b.Run(r);
  ASSERT_EQ(plan_a.plan.status, formats::PlanStatus::kSolved);
  ASSERT_EQ(plan_b.plan.status, formats::PlanStatus::kSolved);
  std::printf("incline_cliff lattice plan %.3f J, on the grid 0.05 m lower %.3f J\n", plan_a.plan.total.energy_j,
              plan_b.plan.total.energy_j);
  EXPECT_NEAR(plan_b.plan.total.energy_j, plan_a.plan.total.energy_j, 1e-6 * plan_a.plan.total.energy_j);
}

std::string Name(const ::testing::TestParamInfo<RealScenario>& info) { return info.param.name; }

INSTANTIATE_TEST_SUITE_P(Scenarios, RealMap, ::testing::ValuesIn(test_support::RealScenarios()), Name);

}  // namespace
}  // namespace capsule::planner
