// The hybrid world of the OMPL planner (hybrid_world.h): motion costs against the cost
// model, the admissible lower bound, the take-off point, surface following, the
// conservative flight check against brute-force distances to the blocked voxel cubes,
// path pieces that price exactly, a roll's climb over a voxelised slope, symmetric
// interpolation, and shortening that never costs more.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <cmath>
#include <limits>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "capsule/maps/distance_field.h"
#include "capsule/maps/ground_model.h"
#include "capsule/maps/map_file.h"
#include "capsule/planner/hybrid_world.h"
#include "capsule/planner/mission.h"
#include "capsule/planner/sampling_planner.h"
#include "capsule/planner/wheel_refine.h"
#include "capsule/robot/robot_file.h"

namespace capsule::planner {
namespace {

using formats::Mode;
using formats::Plan;
using formats::PlanStatus;

// 6 x 4 m at 0.1 m: ground top z 0, free above to z 2.9; a 1 m high wall x in [3, 3.2)
// over y in [0, 2) (a gap for y >= 2), and a 0.2 m step x >= 5 (a 0.2 m high plateau).
maps::VoxelGrid WorldMap() {
  maps::VoxelGrid g(0.1, {0, 0, -1}, {60, 40, 30});
  g.FillBox({0, 0, 0}, {60, 40, 1}, maps::Voxel::kOccupied);
  g.FillBox({0, 0, 1}, {60, 40, 30}, maps::Voxel::kFree);
  g.FillBox({30, 0, 1}, {32, 20, 11}, maps::Voxel::kOccupied);
  g.FillBox({50, 0, 1}, {60, 40, 3}, maps::Voxel::kOccupied);
  return g;
}

struct Fixture {
  explicit Fixture(maps::VoxelGrid g = WorldMap()) : grid(std::move(g)) {}

  maps::VoxelGrid grid;
  robot::Robot robot = robot::LoadRobot("");
  maps::GroundRules rules = [this] {
    maps::GroundRules r = maps::FromRobot(robot);
    r.unknown_roll = maps::RollUnknown::kFree;
    r.unknown_fly = maps::UnknownPolicy::kFree;
    return r;
  }();
  maps::GroundModel ground{grid, rules};
  maps::DistanceField field{grid, maps::UnknownPolicy::kFree};
  CostModel model{robot};
  HybridWorld world{ground, field, model, {}, HybridOptions{}};

  HybridState Wheel(double x, double y) const {
    const auto s = ground.SurfacesAt(x, y);
    return world.WheelState(s.back(), x, y);
  }

  // Calls check(a, b) for each valid motion among 400 random pairs of states (half on
  // the ground, half in the air); returns how many there were.
  template <class Check>
  int ForRandomValidMotions(unsigned seed, Check check) const {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> ux(0.3, 5.7), uy(0.3, 3.7), uz(0.5, 2.6), u(0, 1);
    auto pick = [&] {
      if (u(rng) < 0.5) return Wheel(ux(rng), uy(rng));
      return HybridState{Eigen::Vector3d(ux(rng), uy(rng), uz(rng)), Mode::kAir};
    };
    int checked = 0;
    for (int n = 0; n < 400; ++n) {
      const HybridState a = pick(), b = pick();
      if (!world.Valid(a) || !world.Valid(b) || !world.Motion(a, b)) continue;
      ++checked;
      check(a, b);
    }
    return checked;
  }
};

double SegmentsObjective(const CostModel& m, const std::vector<MotionPiece>& pieces) {
  double j = 0;
  for (const auto& p : pieces) j += m.Objective(m.Segment(p.mode, p.waypoints));
  return j;
}

TEST(HybridWorld, RollingOnFlatGroundIsTheCostModelOfTheStraightLine) {
  const Fixture f;
  const HybridState a = f.Wheel(0.83, 2.51), b = f.Wheel(2.37, 3.12);
  EXPECT_NEAR(a.p_W.z(), 0.14, 1e-9);  // ground z 0 + wheel radius
  ASSERT_TRUE(f.world.Valid(a));
  std::vector<MotionPiece> pieces;
  ASSERT_TRUE(f.world.Motion(a, b, &pieces));
  ASSERT_EQ(pieces.size(), 1u);
  EXPECT_EQ(pieces[0].mode, Mode::kWheel);
  const double j = f.model.Objective(f.model.Piece(Mode::kWheel, a.p_W, b.p_W));
  EXPECT_NEAR(f.world.MotionCost(a, b), j, 1e-9);
  EXPECT_NEAR(j, (b.p_W - a.p_W).norm() * 5.25 / 0.6, 1e-9);  // 8.75 J/m
  // Into the wall's columns: not a traversable walk.
  EXPECT_FALSE(f.world.Motion(f.Wheel(2.5, 1.0), {Eigen::Vector3d(3.5, 1.0, 0.14), Mode::kWheel}));
  EXPECT_FALSE(f.world.Motion(f.Wheel(2.5, 1.0), f.Wheel(3.5, 1.0)));
}

TEST(HybridWorld, AStepAboveTheRuleIsNeverRolledOverInEitherDirection) {
  const Fixture f;
  const HybridState low = f.Wheel(4.2, 3.0), high = f.Wheel(5.6, 3.0);
  EXPECT_NEAR(high.p_W.z(), 0.2 + 0.14, 1e-6);
  ASSERT_TRUE(f.world.Valid(low));
  ASSERT_TRUE(f.world.Valid(high));
  EXPECT_FALSE(f.world.Motion(low, high));
  EXPECT_FALSE(f.world.Motion(high, low));
}

TEST(HybridWorld, TakeoffRisesToTheFirstClearPointAndCostsTheFixedPartPlusTheRise) {
  const Fixture f;
  const HybridState a = f.Wheel(1.05, 3.05);
  const auto t = f.world.TakeoffPoint(a);
  ASSERT_TRUE(t.has_value());
  EXPECT_DOUBLE_EQ(t->x(), a.p_W.x());
  EXPECT_DOUBLE_EQ(t->y(), a.p_W.y());
  // The first voxel centre with clearance C >= R + r/4 = 0.315 m: at z 0.35,
  // C = 0.40 - 0.087 = 0.313 (too low); at z 0.45, C = 0.413.
  EXPECT_NEAR(t->z(), 0.45, 1e-9);
  const double need = f.world.robot_radius_m() + f.world.margin_m();
  EXPECT_GE(f.world.Clearance(*t), need);
  EXPECT_LT(f.world.Clearance(*t - Eigen::Vector3d(0, 0, 0.1)), need);
  const HybridState q{*t + Eigen::Vector3d(1.0, 0.0, 0.5), Mode::kAir};
  std::vector<MotionPiece> pieces;
  ASSERT_TRUE(f.world.Motion(a, q, &pieces));
  ASSERT_EQ(pieces.size(), 2u);
  EXPECT_EQ(pieces[0].mode, Mode::kTakeoff);
  EXPECT_EQ(pieces[1].mode, Mode::kAir);
  const double rise = t->z() - a.p_W.z();
  const double m_g = f.model.mass_kg() * robot::kGravity;
  // cost_model.h: the take-off's hold and half the rest-to-rest part, the rise at the
  // take-off climb (0.5 m/s), then the flight at the cruise speed (2 m/s) climbing 0.5 m.
  const FlightFigures& fl = f.model.flight();
  const double hold_j = 2 * fl.idle_power_w + 1 * fl.hover_power_w + fl.rest_to_rest_j / 2;
  const double expect = hold_j + rise / 0.5 * fl.cruise_power_w + m_g * rise / fl.climb_efficiency +  // take-off
                        std::sqrt(1.25) / 2 * fl.cruise_power_w + m_g * 0.5 / fl.climb_efficiency;   // flight
  // Surface heights are floats: 1e-6 J.
  EXPECT_NEAR(f.world.MotionCost(a, q), expect, 1e-6);
  EXPECT_NEAR(SegmentsObjective(f.model, pieces), expect, 1e-6);
  // Landing: the reverse, flight to T then the descent and the fixed landing part.
  pieces.clear();
  ASSERT_TRUE(f.world.Motion(q, a, &pieces));
  ASSERT_EQ(pieces.size(), 2u);
  EXPECT_EQ(pieces[1].mode, Mode::kLanding);
  // Flight down to T (no climb), the descent at 0.4 m/s, half the rest-to-rest part.
  EXPECT_NEAR(f.world.MotionCost(q, a),
              std::sqrt(1.25) / 2 * fl.cruise_power_w + rise / 0.4 * fl.landing_power_w + fl.rest_to_rest_j / 2, 1e-6);
}

// Brute force: the distance from p to the nearest blocked voxel cube of the grid.
double CubeDistance(const maps::VoxelGrid& g, const Eigen::Vector3d& p) {
  double best = std::numeric_limits<double>::infinity();
  const double r = g.resolution_m();
  for (int i = 0; i < g.nx(); ++i) {
    for (int j = 0; j < g.ny(); ++j) {
      for (int k = 0; k < g.nz(); ++k) {
        if (g.at(i, j, k) != maps::Voxel::kOccupied) continue;
        Eigen::Vector3d lo((g.min_index()[0] + i) * r, (g.min_index()[1] + j) * r, (g.min_index()[2] + k) * r);
        const Eigen::Vector3d q = p.cwiseMax(lo).cwiseMin(lo + Eigen::Vector3d::Constant(r));
        best = std::min(best, (p - q).norm());
      }
    }
  }
  return best;
}

TEST(HybridWorld, FreeFlightsKeepTheClearanceByBruteForce) {
  const Fixture f;
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> ux(0.3, 5.7), uy(0.3, 3.7), uz(0.4, 2.6);
  int free = 0, blocked = 0;
  for (int n = 0; n < 60; ++n) {
    const Eigen::Vector3d a(ux(rng), uy(rng), uz(rng)), b(ux(rng), uy(rng), uz(rng));
    if (!f.world.FlightFree(a, b)) {
      ++blocked;
      continue;
    }
    ++free;
    double d = std::numeric_limits<double>::infinity();
    for (int s = 0; s <= 200; ++s) d = std::min(d, CubeDistance(f.grid, a + (b - a) * (s / 200.0)));
    EXPECT_GE(d, f.world.robot_radius_m() - 1e-9) << a.transpose() << " -> " << b.transpose();
  }
  EXPECT_GT(free, 5);
  EXPECT_GT(blocked, 5);
}

TEST(HybridWorld, LowerBoundNeverExceedsAMotionsCost) {
  const Fixture f;
  const int checked = f.ForRandomValidMotions(5, [&](const HybridState& a, const HybridState& b) {
    EXPECT_LE(f.world.LowerBound(a, b), f.world.MotionCost(a, b) + 1e-9);
    // The interpolated state's motion is a prefix: it never costs more than the whole.
    const HybridState m = f.world.Interpolate(a, b, 0.5);
    if (f.world.Valid(m) && f.world.Motion(a, m)) {
      EXPECT_LE(f.world.MotionCost(a, m), f.world.MotionCost(a, b) + 1e-9);
    }
  });
  EXPECT_GT(checked, 50);
}

TEST(HybridWorld, RampMotionsFollowTheSurfaceAndPathPiecesPriceExactly) {
  // A 10-voxel-long ramp of one voxel per column, then a platform.
  maps::VoxelGrid g(0.1, {0, 0, -1}, {60, 30, 30});
  g.FillBox({0, 0, 0}, {60, 30, 1}, maps::Voxel::kOccupied);
  g.FillBox({0, 0, 1}, {60, 30, 30}, maps::Voxel::kFree);
  for (int i = 0; i < 60; ++i) {
    const int h = std::clamp((i - 20) / 6, 0, 3);  // 10 cm every 0.6 m: ~9.5 degrees
    if (h > 0) g.FillBox({i, 0, 1}, {i + 1, 30, 1 + h}, maps::Voxel::kOccupied);
  }
  const Fixture f(std::move(g));
  const HybridWorld& world = f.world;
  const CostModel& model = f.model;
  auto wheel = [&](double x, double y) { return f.Wheel(x, y); };
  const HybridState a = wheel(0.55, 1.5), b = wheel(5.55, 1.45);
  EXPECT_NEAR(b.p_W.z() - a.p_W.z(), 0.3, 1e-6);
  std::vector<MotionPiece> pieces;
  ASSERT_TRUE(world.Motion(a, b, &pieces));
  ASSERT_EQ(pieces.size(), 1u);
  // Up the surface: the waypoints climb the full 0.3 m, monotonically.
  const auto& w = pieces[0].waypoints;
  for (std::size_t k = 1; k < w.size(); ++k) EXPECT_GE(w[k].z(), w[k - 1].z() - 1e-12);
  const SegmentCost c = model.Segment(Mode::kWheel, w);
  const double m_g = model.mass_kg() * robot::kGravity;
  EXPECT_NEAR(c.energy_j - c.length_m * 5.25 / 0.6, m_g * 0.3 / 0.5, 1e-6);  // float heights
  // The voxel staircase costs length: three 0.1 m steps, each a 45 degree piece.
  EXPECT_LT(c.length_m, (b.p_W - a.p_W).norm() + 3 * (std::sqrt(0.02) - 0.1) + 1e-9);
  // A path of three motions: pieces merge, collinear points go, the price is the sum (and
  // the take-off stop, plan.h).
  const HybridState mid = world.Interpolate(a, b, 0.4);
  ASSERT_TRUE(world.Valid(mid));
  const HybridState up{world.TakeoffPoint(b).value() + Eigen::Vector3d(-0.5, 0, 0.3), Mode::kAir};
  const std::vector<HybridState> path{a, mid, b, up, wheel(0.9, 1.0)};
  std::vector<MotionPiece> merged;
  ASSERT_TRUE(PathPieces(world, path, &merged));
  double sum = 0;
  for (std::size_t k = 0; k + 1 < path.size(); ++k) sum += world.MotionCost(path[k], path[k + 1]);
  const Plan plan = PlanFromPieces(model, merged);
  ASSERT_EQ(plan.segments.size(), 4u);  // wheel (three motions merged) takeoff air landing
  EXPECT_EQ(plan.segments[0].mode, Mode::kWheel);
  EXPECT_EQ(plan.segments[3].mode, Mode::kLanding);
  EXPECT_NEAR(plan.objective, sum + TakeoffStopObjective(model, plan.segments), 1e-9 * sum);
  EXPECT_LT(PricingError(model, plan), 1e-12);
}

TEST(HybridWorld, ARollAcrossAVoxelisedSlopePaysOnlyItsNetRise) {
  // A plane rising 0.1 m every 8 columns of i + j (about 10 degrees along x = y),
  // voxelised. A line nearly along a contour (direction (34, -33) columns) clips the
  // columns either side of a contour step near their corners; walked column by column
  // its heights would rise and fall by a voxel again and again. One height per column
  // step along the major axis (as an 8-connected lattice edge) is monotone here, so
  // the climb priced is the net rise, exactly.
  maps::VoxelGrid g(0.1, {0, 0, -1}, {60, 60, 30});
  g.FillBox({0, 0, 0}, {60, 60, 1}, maps::Voxel::kOccupied);
  g.FillBox({0, 0, 1}, {60, 60, 30}, maps::Voxel::kFree);
  for (int i = 0; i < 60; ++i) {
    for (int j = 0; j < 60; ++j) {
      const int h = (i + j) / 8;
      if (h > 0) g.FillBox({i, j, 1}, {i + 1, j + 1, 1 + h}, maps::Voxel::kOccupied);
    }
  }
  const Fixture f(std::move(g));
  const HybridWorld& world = f.world;
  const CostModel& model = f.model;
  auto wheel = [&](double x, double y) { return f.Wheel(x, y); };
  const HybridState a = wheel(1.15, 4.45), b = wheel(4.55, 1.15);
  EXPECT_NEAR(b.p_W.z() - a.p_W.z(), 0.1, 1e-6);  // i + j 55 -> 56: one contour step
  const double m_g = model.mass_kg() * robot::kGravity;
  for (const auto& [p, q] : {std::pair{a, b}, std::pair{b, a}}) {
    std::vector<MotionPiece> pieces;
    ASSERT_TRUE(world.Motion(p, q, &pieces));
    ASSERT_EQ(pieces.size(), 1u);
    const auto& w = pieces[0].waypoints;
    EXPECT_EQ(w.size(), 35u);  // the ends + one per column step in x between them
    double climb = 0;
    for (std::size_t k = 1; k < w.size(); ++k) climb += std::max(w[k].z() - w[k - 1].z(), 0.0);
    EXPECT_NEAR(climb, std::max(q.p_W.z() - p.p_W.z(), 0.0), 1e-6);
    const SegmentCost c = model.Segment(Mode::kWheel, w);
    EXPECT_NEAR(c.energy_j - c.length_m * 5.25 / 0.6, m_g * climb / 0.5, 1e-6);
  }
}

TEST(HybridWorld, InterpolationIsSymmetric) {
  // OMPL's RRT* family asks for it (HybridSpace declares it): the state a fraction t
  // along a -> b is the state 1 - t along b -> a, on the same surface, in every mode pair.
  const Fixture f;
  const int checked = f.ForRandomValidMotions(11, [&](const HybridState& a, const HybridState& b) {
    for (const double t : {0.0, 0.25, 0.5, 0.9, 1.0}) {
      const HybridState m = f.world.Interpolate(a, b, t), n = f.world.Interpolate(b, a, 1 - t);
      EXPECT_EQ(m.mode, n.mode);
      EXPECT_LT((m.p_W - n.p_W).norm(), 1e-9) << t << ": " << m.p_W.transpose() << " vs " << n.p_W.transpose();
    }
  });
  EXPECT_GT(checked, 50);
}

TEST(HybridWorld, ShorteningStraightensAZigZagRollAndNeverCostsMore) {
  const Fixture f;
  Plan plan;
  plan.status = PlanStatus::kSolved;
  std::vector<Eigen::Vector3d> zig;
  for (int k = 0; k <= 10; ++k) zig.push_back(f.Wheel(0.55 + 0.2 * k, 2.55 + (k % 2 ? 0.2 : 0.0)).p_W);
  plan.segments.push_back({Mode::kWheel, 0, 0, 0, zig, std::nullopt});
  PriceSegments(f.model, &plan);
  const double before = plan.objective;
  ShortenPlan(f.world, &plan);
  EXPECT_LE(plan.objective, before);
  // 2.0 m straight instead of 10 pieces of 0.283 m.
  EXPECT_NEAR(plan.total.length_m, (zig.back() - zig.front()).norm(), 1e-9);
  EXPECT_EQ(plan.segments[0].waypoints.front(), zig.front());
  EXPECT_EQ(plan.segments[0].waypoints.back(), zig.back());
}

}  // namespace
}  // namespace capsule::planner

namespace capsule::planner {
namespace {

TEST(HybridWorld, EdgesAreTheTraversableCellsBesideTheWallAndTheStep) {
  const Fixture f;
  ASSERT_FALSE(f.world.edges().empty());
  bool foot = false, lip = false;
  for (const maps::SurfaceId id : f.world.edges()) {
    const maps::Surface& s = f.ground.surface(id);
    EXPECT_EQ(s.cell_class, maps::CellClass::kTraversable);
    const Eigen::Vector3d p = f.ground.PointOf(id);
    // Within 1 m of the wall (x 3 .. 3.2, y < 2) or of the step at x 5; never by the
    // map border alone.
    const bool by_wall = p.x() > 2.0 && p.x() < 4.2 && p.y() < 3.0;
    const bool by_step = std::abs(p.x() - 5.0) < 1.0;
    EXPECT_TRUE(by_wall || by_step) << p.transpose();
    if (by_step && p.x() < 5.0 && std::abs(p.z()) < 0.05) foot = true;
    if (by_step && p.x() > 5.0 && std::abs(p.z() - 0.2) < 0.05) lip = true;
  }
  EXPECT_TRUE(foot);
  EXPECT_TRUE(lip);
}

// The shipped 50 m hills: the straight roll corner to corner, bent by RefineWheelRuns.
TEST(HybridWorld, RefineWheelRunsBendsAStraightRollOverHillsAndNeverCostsMore) {
  const maps::LoadedMap map = maps::LoadMap(std::string(CAPSULE_SOURCE_DIR) + "/maps/scenarios/hills_50.bt");
  const robot::Robot robot = robot::LoadRobot("");
  const MissionPlanner mp(map.grid, robot, "hills_50");
  const HybridWorld world(mp.ground(), mp.field(), mp.model(), {}, HybridOptions{});
  auto at = [&](double x, double y) {
    const auto col = mp.ground().ColumnAt(x, y);
    const double cx = mp.ground().ColumnX((*col)[0]), cy = mp.ground().ColumnY((*col)[1]);
    return world.WheelState(mp.ground().SurfacesAt(cx, cy).back(), cx, cy);
  };
  const std::vector<HybridState> straight{at(5, 5), at(45, 45)};
  ASSERT_TRUE(world.Motion(straight[0], straight[1]));
  auto cost = [&](const std::vector<HybridState>& p) {
    double c = 0;
    for (std::size_t k = 0; k + 1 < p.size(); ++k) {
      EXPECT_TRUE(world.Motion(p[k], p[k + 1])) << k;
      c += world.MotionCost(p[k], p[k + 1]);
    }
    return c;
  };
  const double before = cost(straight);
  std::vector<HybridState> bent = straight;
  WheelRefineOptions options;
  options.max_evaluations = 20000;
  const std::uint64_t used = RefineWheelRuns(world, &bent, options);
  // The budget stops the moves; the final pruning pass adds one evaluation per node.
  EXPECT_LE(used, options.max_evaluations + 100);
  const double after = cost(bent);
  EXPECT_EQ(bent.front().p_W, straight.front().p_W);
  EXPECT_EQ(bent.back().p_W, straight.back().p_W);
  EXPECT_GT(bent.size(), 2u);
  // Measured: the straight roll 533.7 J, bent 523.1 J (-2.0 %; the lattice's plan, shortened,
  // 521.7 J).
  EXPECT_LT(after, 0.99 * before) << before << " -> " << after;
  std::printf("straight roll %.1f J, bent %.1f J (%zu states, %llu evaluations)\n", before, after, bent.size(),
              static_cast<unsigned long long>(used));
  // The corridor stage alone (no local stage): valid motions, cheaper, the ends kept.
  WheelRefineOptions corridor_only = options;
  corridor_only.min_spacing_m = 1e9;
  std::vector<HybridState> chain = straight;
  RefineWheelRuns(world, &chain, corridor_only);
  const double chained = cost(chain);
  EXPECT_EQ(chain.front().p_W, straight.front().p_W);
  EXPECT_EQ(chain.back().p_W, straight.back().p_W);
  EXPECT_LT(chained, 0.99 * before) << before << " -> " << chained;
  std::printf("corridor stage alone: %.1f J (%zu states)\n", chained, chain.size());
  // A path of one state, or one with no wheel run, is left as it is.
  std::vector<HybridState> one{straight[0]};
  RefineWheelRuns(world, &one, options);
  EXPECT_EQ(one.size(), 1u);
}

}  // namespace
}  // namespace capsule::planner
