// The roll-or-fly decision where the two cost about the same (docs/planner.md, "The
// decision test"): on a map where rolling round a wall and flying over it cost within
// 10 % of each other in simulation, the planner's choice (default settings, the
// library's default lattice planner) and the other alternative are each planned,
// refined (ocp) and flown in the closed-loop simulator (control, MapTerrain); the
// planner's choice must be the one that spends less in simulation.
//
// The map (DetourWallMap, generated here): 0.1 m voxels (the wall scenario's
// resolution), flat ground z = 0, free air up to a 2 m ceiling, 6 m in x; a wall 0.4 m
// thick (x 2.8..3.2) and 0.3 m high (ten times the robot's 3 cm step limit: no roll
// over it) from y = 0 to y = L, then a 1.5 m gap to the map's edge. Start (1.5, 1), goal
// (4.5, 1) on either side of it. The alternatives:
//   roll round  the same map, the lattice without take-off edges (LatticeOptions::fly
//               = false): about 2 L + 3 m of rolling round the wall's end;
//   fly over    the map with the wall across the whole width (the detour closed): take
//               off, hop over the wall, land, which does not depend on L.
// L moves the roll's cost across the fly-over's. The values below were chosen from the
// sweep (DISABLED_SweepOfTheWallLength; run it with --gtest_also_run_disabled_tests),
// measured with the default robot and simulation seed 1:
//   fly over:   plan 2151.2 J (the search's edges 2029.0 J: the take-off stop and the
//               roll shorter than a turn before it are priced in the plan), optimizer
//               2424.1 J, simulated 2409.3 J (any L);
//   roll round: plan 1569.4 + 17.50 (L - 90) J, simulated 1734.3 + 18.96 (L - 90) J
//               (L = 90, 100, 110, 115, ..., 140 m all on these lines within 3.4 J);
//   so the simulated energies cross at L = 125.6 m, the plan's prices at L = 123.2 m
//   (which decide: the planner rolls up to L = 120 m) and the search's at L = 116.3 m.
// Within 10 % of each other in simulation (|E_roll - E_fly| <= 10 % of the smaller):
// L from 114.1 to 138.3 m. Chosen: L = 130 (flying spends 3.3 % less than rolling in
// simulation) and L = 120 (flying spends 4.5 % more).
//
// Refinement: capsule mission's settings (ocp::SettingsFromRobot): 4 knots a second, at
// most 100 wheel knots but at least one every 0.6 m of the path
// (OcpSettings::max_wheel_knot_spacing_m), so the 180-280 m rolls here get 300-470
// knots. With the count capped alone, a 179 m roll's knots are 1.62 m apart, its
// setpoints cut through the wall's end and the simulated robot crashes
// (WheelKnotSpacingKeepsALongRollOutOfTheWall, docs/ocp.md).
#include <gtest/gtest.h>

#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "capsule/control/trajectory_follower.h"
#include "capsule/maps/voxel_grid.h"
#include "capsule/mission/sim_adapters.h"
#include "capsule/ocp/refine.h"
#include "capsule/ocp/sampling.h"
#include "capsule/planner/mission.h"
#include "support/default_robot.h"

namespace capsule {
namespace {

constexpr double kResolutionM = 0.1;
constexpr double kMapLengthXM = 6.0;
constexpr double kWallX0M = 2.8, kWallX1M = 3.2, kWallHeightM = 0.3;
constexpr double kGapM = 1.5;                 // from the wall's end to the map's edge
constexpr double kFloorM = -0.3, kCeilingM = 2.0;
const std::vector<double> kStart{1.5, 1.0}, kGoal{4.5, 1.0};
constexpr double kRateHz = 50;                // setpoints, as capsule mission
constexpr unsigned kSeed = 1;                 // sensor noise of the simulation
constexpr double kArrivalM = 0.3;             // last position to the goal, in the plane

int Cells(double m) { return static_cast<int>(std::lround(m / kResolutionM)); }
// Voxels a solid of height m reaches, as an occupancy map holds it (0.3 m: 3 voxels at
// 0.1 m, 2 at 0.2 m; lround would give 1 there, 0.3 / 0.2 being 1.4999999999999998).
int CellsReached(double m) { return static_cast<int>(std::ceil(m / kResolutionM - 1e-9)); }

// The detour wall of wall_length_m; with detour_open false the wall spans the whole
// width of the map (same size), so only flying over it remains.
maps::VoxelGrid DetourWallMap(double wall_length_m, bool detour_open) {
  const int nx = Cells(kMapLengthXM), ny = Cells(wall_length_m + kGapM);
  const int k_floor = Cells(kFloorM), nz = Cells(kCeilingM) - k_floor;
  const int ground_top = -k_floor;  // cells below z = 0
  maps::VoxelGrid g(kResolutionM, {0, 0, k_floor}, {nx, ny, nz});
  g.FillBox({0, 0, 0}, {nx, ny, ground_top}, maps::Voxel::kOccupied);
  g.FillBox({0, 0, ground_top}, {nx, ny, nz}, maps::Voxel::kFree);
  const int wall_end = detour_open ? Cells(wall_length_m) : ny;
  g.FillBox({Cells(kWallX0M), 0, ground_top}, {Cells(kWallX1M), wall_end, ground_top + CellsReached(kWallHeightM)},
            maps::Voxel::kOccupied);
  return g;
}

bool Flies(const formats::Plan& plan) {
  return std::any_of(plan.segments.begin(), plan.segments.end(),
                     [](const formats::PlanSegment& s) { return s.mode != formats::Mode::kWheel; });
}

// The planner's plan with its default settings (as capsule mission: the lattice, its
// default air spacing); `fly` false removes the take-off edges.
formats::Plan PlanOn(const planner::MissionPlanner& mp, bool fly) {
  planner::MissionRequest request;
  request.start = kStart;
  request.goal = kGoal;
  request.lattice.air_stride = planner::DefaultAirStride(kResolutionM);
  request.lattice.fly = fly;
  request.compare_pure_flight = false;
  return mp.Run(request).plan;
}

// A plan refined and flown in the closed loop on the map's ground.
struct Flown {
  formats::Plan plan;
  double predicted_j = 0, predicted_s = 0;
  std::vector<double> predicted_segment_j;
  double simulated_j = 0, simulated_s = 0;
  std::vector<double> simulated_segment_j;
  bool refined = false, reached = false;
};

Flown RefineAndSimulate(const planner::MissionPlanner& mp, const formats::Plan& plan) {
  const robot::Robot& robot = test_support::DefaultRobot();
  Flown f;
  f.plan = plan;
  const ocp::OcpSettings settings = ocp::SettingsFromRobot(robot);  // capsule mission's (see the head comment)
  const ocp::RefineResult refined = ocp::RefinePlan(robot, plan, {&mp.field(), &mp.ground()}, settings);
  f.refined = !refined.failure;
  if (!f.refined) {
    ADD_FAILURE() << "refinement failed: " << refined.failure->message;
    return f;
  }
  f.predicted_j = refined.trajectory.predicted_energy_j;
  f.predicted_s = refined.trajectory.duration_s;
  for (const auto& s : refined.trajectory.segments) f.predicted_segment_j.push_back(s.predicted_energy_j);
  const formats::Trajectory trajectory = ocp::ToFormatsTrajectory(robot, refined.trajectory, kRateHz);
  const mission::MapTerrain terrain(mp.ground());
  Eigen::Vector3d last_p_W = Eigen::Vector3d::Zero();
  const control::TrajectoryRun run =
      control::FlyTrajectory(robot, terrain, trajectory.setpoints, static_cast<int>(trajectory.segments.size()),
                             kSeed, [&last_p_W](const control::LogRow& row) { last_p_W = row.p_W; });
  f.simulated_j = run.energy_j;
  f.simulated_s = run.duration_s;
  for (const auto& s : run.segments) f.simulated_segment_j.push_back(s.energy_j);
  const double miss_m = std::hypot(last_p_W.x() - kGoal[0], last_p_W.y() - kGoal[1]);
  f.reached = run.completed && !run.crashed && miss_m <= kArrivalM;
  EXPECT_TRUE(f.reached) << "completed " << run.completed << ", crashed " << run.crashed << " ("
                         << run.crash_reason << "), " << miss_m << " m from the goal";
  return f;
}

std::string Figures(const std::vector<double>& values) {
  std::string s;
  char buf[32];
  for (double v : values) {
    std::snprintf(buf, sizeof buf, "%s%.1f", s.empty() ? "" : " ", v);
    s += buf;
  }
  return s;
}

void Print(const char* label, const Flown& f) {
  std::string modes, prices;
  char buf[64];
  for (const auto& s : f.plan.segments) {
    modes += std::string(modes.empty() ? "" : " ") + formats::ToString(s.mode);
    std::snprintf(buf, sizeof buf, "%s%.1f J %.2f s %.2f m", prices.empty() ? "" : ", ", s.energy_j, s.duration_s,
                  s.length_m);
    prices += buf;
  }
  std::printf("%-10s plan %7.1f J %6.1f s | optimizer %7.1f J %6.1f s | simulated %7.1f J %6.1f s\n", label,
              f.plan.total.energy_j, f.plan.total.duration_s, f.predicted_j, f.predicted_s, f.simulated_j,
              f.simulated_s);
  std::printf("           segments (%s): plan %s\n", modes.c_str(), prices.c_str());
  std::printf("           optimizer %s J; simulated %s J\n", Figures(f.predicted_segment_j).c_str(),
              Figures(f.simulated_segment_j).c_str());
  std::fflush(stdout);
}

// The fly-over's plan against what is flown (docs/planner.md, "The decision test"): each
// take-off and landing within 10 % of the optimizer's (measured -7.3 and -3.4 %), the air
// segment within 20 % (-17.7 %: the attitude's ramp, which the cost model leaves out),
// the whole plan within 11 % of the simulated energy (-10.7 %).
void CheckFlyOverPrices(const Flown& f) {
  ASSERT_EQ(f.plan.segments.size(), f.predicted_segment_j.size());
  for (size_t i = 0; i < f.plan.segments.size(); ++i) {
    const formats::Mode mode = f.plan.segments[i].mode;
    if (mode == formats::Mode::kWheel) continue;
    const double band = mode == formats::Mode::kAir ? 0.20 : 0.10;
    EXPECT_NEAR(f.plan.segments[i].energy_j, f.predicted_segment_j[i], band * f.predicted_segment_j[i])
        << formats::ToString(mode) << " segment " << i;
  }
  EXPECT_NEAR(f.plan.total.energy_j, f.simulated_j, 0.11 * f.simulated_j) << "the fly-over's plan against its simulation";
}

// Plans with default settings on the detour wall of wall_length_m, then plans the other
// alternative (roll round: no take-off edges; fly over: the closed map), refines and
// simulates both. The map must be a near tie in simulation (within 10 %), and the
// planner's choice the cheaper of the two there.
void CheckDecision(double wall_length_m) {
  const robot::Robot& robot = test_support::DefaultRobot();
  const planner::MissionPlanner open(DetourWallMap(wall_length_m, true), robot, "detour wall");
  const formats::Plan choice = PlanOn(open, true);
  ASSERT_EQ(choice.status, formats::PlanStatus::kSolved);
  const bool flies = Flies(choice);
  std::unique_ptr<planner::MissionPlanner> closed;
  if (!flies) {
    closed = std::make_unique<planner::MissionPlanner>(DetourWallMap(wall_length_m, false), robot,
                                                       "detour wall, closed");
  }
  const planner::MissionPlanner& other_map = flies ? open : *closed;
  const formats::Plan other = PlanOn(other_map, !flies);
  ASSERT_EQ(other.status, formats::PlanStatus::kSolved);
  ASSERT_NE(Flies(other), flies);
  std::printf("L = %.0f m: the planner %s\n", wall_length_m, flies ? "flies over" : "rolls round");
  const Flown chosen = RefineAndSimulate(open, choice);
  const Flown alternative = RefineAndSimulate(other_map, other);
  Print(flies ? "fly over" : "roll round", chosen);
  Print(flies ? "roll round" : "fly over", alternative);
  ASSERT_TRUE(chosen.reached && alternative.reached);
  CheckFlyOverPrices(flies ? chosen : alternative);
  const double e_chosen = chosen.simulated_j, e_other = alternative.simulated_j;
  std::printf("simulated: chosen %.1f J, other %.1f J (chosen %+.1f %%); planned: chosen %.1f J, other %.1f J\n",
              e_chosen, e_other, 100 * (e_chosen / e_other - 1), choice.total.energy_j, other.total.energy_j);
  EXPECT_LE(std::abs(e_chosen - e_other), 0.10 * std::min(e_chosen, e_other)) << "not a near tie: choose L again";
  EXPECT_LT(e_chosen, e_other) << "the planner chose the alternative that spends more in simulation";
}

}  // namespace

// Flying spends 3.3 % less than rolling in simulation (2409.3 against 2491.9 J); the
// planner flies (planned 2151.2 against 2269.4 J).
TEST(Decision, FliesOverWhereFlyingIsCheaperInSimulation) { CheckDecision(130); }

// Rolling spends 4.3 % less than flying in simulation (2306.4 against 2409.3 J). The
// search prefers the fly-over (its edges price it 2029.0 J: the take-off stop and the
// roll shorter than a turn before it are priced only in the plan), the plan's prices
// prefer the roll (2094.4 against 2151.2 J), and the planner keeps the plan that costs
// less at the plan's prices (MissionPlanner::CompareRollingOnLattice): it rolls round.
TEST(Decision, RollsRoundWhereRollingIsCheaperInSimulation) { CheckDecision(120); }

TEST(Decision, DISABLED_SweepOfTheWallLength) {
  const robot::Robot& robot = test_support::DefaultRobot();
  {
    const planner::MissionPlanner closed(DetourWallMap(100, false), robot, "detour wall, closed");
    const formats::Plan fly = PlanOn(closed, true);
    ASSERT_EQ(fly.status, formats::PlanStatus::kSolved);
    Print("fly over", RefineAndSimulate(closed, fly));
  }
  for (double wall_length_m : {90.0, 100.0, 110.0, 115.0, 120.0, 125.0, 130.0, 135.0, 140.0}) {
    const planner::MissionPlanner open(DetourWallMap(wall_length_m, true), robot, "detour wall");
    const formats::Plan roll = PlanOn(open, false);
    ASSERT_EQ(roll.status, formats::PlanStatus::kSolved);
    const formats::Plan choice = PlanOn(open, true);
    std::printf("L = %.0f m: the planner %s (%.1f J)\n", wall_length_m, Flies(choice) ? "flies" : "rolls",
                choice.total.energy_j);
    Print("roll round", RefineAndSimulate(open, roll));
  }
}

}  // namespace capsule

namespace capsule {
namespace {

// Planar distance from (x, y) to the wall's box x kWallX0M..kWallX1M, y 0..L; negative
// inside (the depth to its nearest face).
double WallClearanceM(double x, double y, double wall_length_m) {
  const double dx = std::max({kWallX0M - x, 0.0, x - kWallX1M});
  const double dy = std::max({-y, 0.0, y - wall_length_m});
  if (dx > 0 || dy > 0) return std::hypot(dx, dy);
  return -std::min({x - kWallX0M, kWallX1M - x, y, wall_length_m - y});
}

// The roll round the wall at L = 90 m (179 m on wheels), refined with capsule mission's
// settings, and flown in the closed loop: the knots' spacing, the clearance the knots
// and the setpoints keep from the wall, the closed-loop flight (docs/ocp.md, "Long wheel
// runs beside obstacles").
struct KnotSpacingRun {
  size_t knots = 0;
  double max_gap_m = 0, knot_clearance_m = 1e9, setpoint_clearance_m = 1e9, solve_time_s = 0;
  size_t nearest_knot = 0;
  int iterations = 0;
  double nearest_off_path_m = 0;  // the nearest knot's distance from the plan's polyline
  control::TrajectoryRun run;
  double miss_m = 0;
};

KnotSpacingRun RefineTheLongRoll(const planner::MissionPlanner& open, const formats::Plan& roll,
                                 const ocp::OcpSettings& settings, double wall_length_m) {
  const robot::Robot& robot = test_support::DefaultRobot();
  KnotSpacingRun out;
  const ocp::RefineResult refined = ocp::RefinePlan(robot, roll, {&open.field(), &open.ground()}, settings);
  if (refined.failure) {
    ADD_FAILURE() << refined.failure->message;
    return out;
  }
  out.solve_time_s = refined.trajectory.segments.at(0).solve_time_s;
  out.iterations = refined.trajectory.segments.at(0).iterations;
  const formats::Trajectory trajectory = ocp::ToFormatsTrajectory(robot, refined.trajectory, kRateHz);
  const auto& knots = trajectory.segments.at(0).wheel_knots;
  out.knots = knots.size();
  for (size_t k = 0; k < knots.size(); ++k) {
    const double c = WallClearanceM(knots[k].p_WA_xy.x(), knots[k].p_WA_xy.y(), wall_length_m);
    if (c < out.knot_clearance_m) out.knot_clearance_m = c, out.nearest_knot = k;
    if (k > 0) out.max_gap_m = std::max(out.max_gap_m, (knots[k].p_WA_xy - knots[k - 1].p_WA_xy).norm());
  }
  out.nearest_off_path_m = 1e9;
  const auto& w = roll.segments.at(0).waypoints;
  const Eigen::Vector2d q = knots[out.nearest_knot].p_WA_xy;
  for (size_t i = 0; i + 1 < w.size(); ++i) {
    const Eigen::Vector2d a = w[i].head<2>(), b = w[i + 1].head<2>();
    const double t = std::clamp((q - a).dot(b - a) / std::max((b - a).squaredNorm(), 1e-12), 0.0, 1.0);
    out.nearest_off_path_m = std::min(out.nearest_off_path_m, (a + t * (b - a) - q).norm());
  }
  Eigen::Vector2d nearest_setpoint = Eigen::Vector2d::Zero();
  double nearest_t_s = 0;
  for (const auto& sp : trajectory.setpoints) {
    const double c = WallClearanceM(sp.p_WA.x(), sp.p_WA.y(), wall_length_m);
    if (c < out.setpoint_clearance_m) out.setpoint_clearance_m = c, nearest_setpoint = sp.p_WA.head<2>(), nearest_t_s = sp.t_s;
  }
  const mission::MapTerrain terrain(open.ground());
  out.run = control::FlyTrajectory(robot, terrain, trajectory.setpoints, static_cast<int>(trajectory.segments.size()), kSeed);
  out.miss_m = std::hypot(out.run.final_p_WA.x() - kGoal[0], out.run.final_p_WA.y() - kGoal[1]);
  std::printf("spacing bound %.2f m: %4zu knots (solved in %d iterations, %.2f s), largest knot gap %.2f m; least wall clearance: knots"
              " %.3f m, setpoints %.3f m; flight: completed %d crashed %d, ends %.2f m from the goal, %.1f J\n",
              settings.max_wheel_knot_spacing_m, out.knots, out.iterations, out.solve_time_s, out.max_gap_m, out.knot_clearance_m,
              out.setpoint_clearance_m, out.run.completed, out.run.crashed, out.miss_m, out.run.energy_j);
  const auto& nk = knots[out.nearest_knot];
  std::printf("  nearest knot %zu of %zu at (%.3f, %.3f), %.3f m off the plan's polyline; nearest setpoint at (%.3f, %.3f),"
              " t = %.2f s\n", out.nearest_knot, out.knots, nk.p_WA_xy.x(), nk.p_WA_xy.y(), out.nearest_off_path_m,
              nearest_setpoint.x(), nearest_setpoint.y(), nearest_t_s);
  std::fflush(stdout);
  return out;
}

}  // namespace

// With the spacing bound the 179 m roll's knots follow its length and its setpoints turn
// round the wall's end; with the count capped alone (the bound lifted) the same roll's
// setpoints cut through the wall's end and the simulated robot crashes.
TEST(Decision, WheelKnotSpacingKeepsALongRollOutOfTheWall) {
  const robot::Robot& robot = test_support::DefaultRobot();
  constexpr double kL = 90;
  const planner::MissionPlanner open(DetourWallMap(kL, true), robot, "detour wall");
  const formats::Plan roll = PlanOn(open, false);
  ASSERT_EQ(roll.status, formats::PlanStatus::kSolved);
  ASSERT_FALSE(Flies(roll));
  double plan_clearance = 1e9;
  for (const auto& s : roll.segments) {
    for (const auto& w : s.waypoints) plan_clearance = std::min(plan_clearance, WallClearanceM(w.x(), w.y(), kL));
  }
  // The polyline between the waypoints, every centimetre.
  double polyline_clearance = 1e9;
  for (const auto& s : roll.segments) {
    for (size_t i = 0; i + 1 < s.waypoints.size(); ++i) {
      const Eigen::Vector3d a = s.waypoints[i], b = s.waypoints[i + 1];
      const int steps = 1 + static_cast<int>((b - a).head<2>().norm() / 0.01);
      for (int j = 0; j <= steps; ++j) {
        const Eigen::Vector3d q = a + (b - a) * (static_cast<double>(j) / steps);
        polyline_clearance = std::min(polyline_clearance, WallClearanceM(q.x(), q.y(), kL));
      }
    }
  }
  std::printf("plan: %.1f m, least clearance from the wall: its waypoints %.3f m, its polyline %.3f m\n",
              roll.total.length_m, plan_clearance, polyline_clearance);
  const ocp::OcpSettings settings = ocp::SettingsFromRobot(robot);
  const KnotSpacingRun bounded = RefineTheLongRoll(open, roll, settings, kL);
  ocp::OcpSettings capped = settings;
  capped.max_wheel_knot_spacing_m = 1e9;
  capped.wheel_clearance_rows = false;  // the corridor alone (with the rows: infeasible, docs/ocp.md)
  const KnotSpacingRun count_only = RefineTheLongRoll(open, roll, capped, kL);

  // The knots follow the length: at least length / spacing intervals (the knots are even
  // in time, so where the robot rolls at its cruise speed they are a little farther apart
  // than the mean; measured 0.61 m at 0.6).
  EXPECT_GE(bounded.knots, static_cast<size_t>(roll.total.length_m / settings.max_wheel_knot_spacing_m));
  EXPECT_LE(bounded.max_gap_m, 1.1 * settings.max_wheel_knot_spacing_m);
  // The clearance rows: every knot keeps the footprint radius plus the margin from the
  // wall (0.24 + 0.05 m; measured 0.297 m), every setpoint within 2 mm of it (0.288 m at
  // the wall's corner: the sagitta between the rows' points on a chord).
  const double required_m = ocp::OcpParamsFromRobot(robot).clearance_m;
  EXPECT_GE(bounded.knot_clearance_m, required_m);
  EXPECT_GE(bounded.setpoint_clearance_m, required_m - 0.002);
  EXPECT_TRUE(bounded.run.completed);
  EXPECT_FALSE(bounded.run.crashed) << bounded.run.crash_reason;
  EXPECT_LT(bounded.miss_m, kArrivalM);
  // Without the bound and the rows (the corridor alone): 100 knots 1.62 m apart,
  // setpoints -0.199 m inside the wall. (With the rows the 100 knots are infeasible.)
  EXPECT_EQ(count_only.knots, static_cast<size_t>(settings.max_wheel_knots));
  EXPECT_LT(count_only.setpoint_clearance_m, 0.0);
  EXPECT_TRUE(count_only.run.crashed);
}

}  // namespace capsule
