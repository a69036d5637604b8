// Wheel segments against the obstacles beside them (docs/ocp.md, "Wheel clearance"):
// the ground-plane distance field (ocp/ground_obstacles.h) against the planar distance
// on a generated wall, and the shipped missions' wheel segments refined from the
// planner's lattice plans: the least distance of their knots and of their setpoints
// (200 Hz, the chords between the knots) to the nearest obstacle, against the robot's
// footprint radius plus maps.clearance_margin_m, which the wheel problem's clearance
// rows keep (measured: the canyon's knots 0.291 / 0.293 m, setpoints 0.290 m; the
// others 0.62 m or more), printed against the same refined with the corridor alone.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "capsule/maps/voxel_grid.h"
#include "capsule/ocp/ground_obstacles.h"
#include "capsule/ocp/refine.h"
#include "capsule/ocp/sampling.h"
#include "capsule/planner/mission.h"
#include "capsule/robot/robot_file.h"
#include "test_problems.h"

namespace capsule::ocp {
namespace {

using dynamics::WheelIndex;

constexpr double kResampleHz = 200;

// x -2..6, y -2..4 at 0.1 m: a flat floor (top at z = 0), a wall x 1.0..1.4, y -2..2,
// 0.3 m high, a 0.1 m bump (rollable on a 0.1 m map: one voxel) at x 3.0..3.2, y 1..1.2
// and a beam at z 0.6..0.8 over x 4.0..4.4 (above the body): only the wall blocks.
maps::VoxelGrid TestGrid() {
  maps::VoxelGrid g(0.1, {-20, -20, -3}, {80, 60, 23});
  g.FillBox({0, 0, 0}, {80, 60, 3}, maps::Voxel::kOccupied);
  g.FillBox({0, 0, 3}, {80, 60, 23}, maps::Voxel::kFree);
  g.FillBox({30, 0, 3}, {34, 40, 6}, maps::Voxel::kOccupied);
  g.FillBox({50, 30, 3}, {52, 32, 4}, maps::Voxel::kOccupied);
  g.FillBox({60, 0, 9}, {64, 60, 11}, maps::Voxel::kOccupied);
  return g;
}

// Planar distance from (x, y) to the box [x0, x1] x [y0, y1] (negative inside).
double BoxDistance(double x, double y, double x0, double x1, double y0, double y1) {
  const double dx = std::max({x0 - x, 0.0, x - x1}), dy = std::max({y0 - y, 0.0, y - y1});
  if (dx > 0 || dy > 0) return std::hypot(dx, dy);
  return -std::min({x - x0, x1 - x, y - y0, y1 - y});
}

TEST(GroundObstacles, ReadsTheWallNotTheFloorTheBumpOrTheBeam) {
  const maps::VoxelGrid grid = TestGrid();
  const maps::DistanceField field(grid, maps::UnknownPolicy::kObstacle);
  const OcpParams& p = testing::DefaultParams();
  const double r = p.wheel.wheel_radius_m;
  const GroundObstacles g(field, {Eigen::Vector3d(-0.5, 1, r), Eigen::Vector3d(5.5, 1, r)}, BodyBandOf(p), 0.5);
  EXPECT_TRUE(g.Blocked(1.2, 1.0));
  EXPECT_FALSE(g.Blocked(3.1, 1.1)) << "a one-voxel bump is a step the ground model rolls up";
  EXPECT_FALSE(g.Blocked(4.2, 1.0)) << "the beam is above the body";
  EXPECT_FALSE(g.Blocked(0.5, 1.0)) << "the floor";
  // Outside the wall never more than the planar distance to it; beside a face at most
  // (sqrt(2) - 1) s / 2 less (s the cell), plus the interpolation's error.
  const double face_bound = (std::sqrt(2.0) - 1) * g.cell_m() / 2;
  double worst_over = -1e9, worst_under = 0;
  for (double x = 0.2; x < 2.2; x += 0.013) {
    for (double y = -0.5; y < 2.5; y += 0.017) {
      const double truth = BoxDistance(x, y, 1.0, 1.4, -1e9, 2.0);
      if (truth < 0 || truth > 0.8) continue;
      Eigen::Vector3d grad;
      const double d = g.Distance(Eigen::Vector3d(x, y, 0.7), &grad);
      worst_over = std::max(worst_over, d - truth);
      if (y < 1.9) worst_under = std::max(worst_under, truth - d);  // beside the face
      EXPECT_EQ(grad.z(), 0.0);
    }
  }
  std::printf("ground field against the planar distance to the wall: at most %+.4f m over, beside the face %.4f m under\n",
              worst_over, worst_under);
  EXPECT_LE(worst_over, 0.005);
  EXPECT_LE(worst_under, face_bound + 0.005);
  // The gradient is the value's (central differences).
  const Eigen::Vector3d q(0.63, 1.37, 0);
  Eigen::Vector3d grad;
  g.Distance(q, &grad);
  for (int a = 0; a < 2; ++a) {
    Eigen::Vector3d step = Eigen::Vector3d::Zero();
    step[a] = 1e-6;
    Eigen::Vector3d unused;
    const double fd = (g.Distance(q + step, &unused) - g.Distance(q - step, &unused)) / 2e-6;
    EXPECT_NEAR(grad[a], fd, 1e-6);
  }
}

// A shipped mission as capsule mission plans it (the lattice, default air spacing, the
// cheaper of the plan and the pure flight kept; bench/energy_bench's missions).
struct Mission {
  std::string name, map;
  std::vector<double> start, goal;
  std::vector<std::string> sets;  // the plan's robot (refined on the default robot)
};

const std::vector<Mission>& ShippedMissions() {
  static const std::vector<Mission> m = {{"incline_cliff", "incline_cliff", {1, 2}, {15, 2}, {}},
                                         {"building", "building", {2, 8}, {10, 8}, {}},
                                         {"canyon", "canyon", {1, 8}, {39, 8}, {}},
                                         {"wall over", "wall", {5, 2}, {25, 2}, {"planning.air_power_factor=0.04"}}};
  return m;
}

// Distance of p from the polyline (m), and the index of the vertex nearest the foot.
double PolylineDistance(const std::vector<Eigen::Vector3d>& w, const Eigen::Vector2d& p, size_t* vertex) {
  double best = 1e9;
  for (size_t i = 0; i + 1 < w.size(); ++i) {
    const Eigen::Vector2d a = w[i].head<2>(), b = w[i + 1].head<2>();
    const double len2 = (b - a).squaredNorm();
    const double t = len2 > 0 ? std::clamp((p - a).dot(b - a) / len2, 0.0, 1.0) : 0.0;
    const double d = (a + t * (b - a) - p).norm();
    if (d < best) best = d, *vertex = t < 0.5 ? i : i + 1;
  }
  return best;
}

struct SegmentClearance {
  double knots_m = 1e9, setpoints_m = 1e9, plan_m = 1e9;
  int knot = -1;
  double knot_off_path_m = 0, knot_vertex_turn_deg = 0;
};

// The least ground-plane distance of a refined wheel segment's knots, of its setpoints
// and of the plan's waypoints, with where the nearest knot lies against the plan's path.
SegmentClearance MeasureSegment(const OcpParams& p, const maps::DistanceField& field, const RefinedSegment& seg,
                                const std::vector<formats::Setpoint>& setpoints) {
  const GroundObstacles g(field, seg.plan_waypoints, BodyBandOf(p), 1.0);
  SegmentClearance c;
  Eigen::Vector3d grad;
  for (const auto& w : seg.plan_waypoints) c.plan_m = std::min(c.plan_m, g.Distance(w, &grad));
  for (size_t k = 0; k < seg.wheel->x.size(); ++k) {
    const auto& x = seg.wheel->x[k];
    const double d = g.Distance(Eigen::Vector3d(x[WheelIndex::kX], x[WheelIndex::kY], 0), &grad);
    if (d < c.knots_m) c.knots_m = d, c.knot = static_cast<int>(k);
  }
  const double t1 = seg.t0_s + seg.duration_s;
  for (const auto& sp : setpoints) {
    if (sp.t_s < seg.t0_s || sp.t_s > t1) continue;
    c.setpoints_m = std::min(c.setpoints_m, g.Distance(sp.p_WA, &grad));
  }
  const auto& xk = seg.wheel->x[c.knot];
  size_t v = 0;
  c.knot_off_path_m = PolylineDistance(seg.plan_waypoints, Eigen::Vector2d(xk[WheelIndex::kX], xk[WheelIndex::kY]), &v);
  const auto& w = seg.plan_waypoints;
  if (v > 0 && v + 1 < w.size()) {
    const Eigen::Vector2d d0 = (w[v] - w[v - 1]).head<2>(), d1 = (w[v + 1] - w[v]).head<2>();
    c.knot_vertex_turn_deg = std::abs(std::atan2(d0.x() * d1.y() - d0.y() * d1.x(), d0.dot(d1))) * 180 / M_PI;
  }
  return c;
}

TEST(WheelClearance, ShippedMissionsWheelSegments) {
  const robot::Robot& robot = testing::DefaultRobot();
  const OcpParams p = OcpParamsFromRobot(robot);
  const OcpSettings s = SettingsFromRobot(robot);
  for (const Mission& m : ShippedMissions()) {
    const testing::ScenarioMap sc(m.map, robot);
    const robot::Robot plan_robot = robot::LoadRobot("", m.sets);
    const planner::MissionPlanner mp(sc.map.grid, plan_robot, m.name);
    planner::MissionRequest req;
    req.start = m.start;
    req.goal = m.goal;
    req.lattice.air_stride = planner::DefaultAirStride(sc.map.info.resolution_m);
    const formats::Plan plan = mp.Run(req).plan;
    ASSERT_EQ(plan.status, formats::PlanStatus::kSolved) << m.name;
    // With the clearance rows (the default) and with the corridor alone.
    OcpSettings corridor_alone = s;
    corridor_alone.wheel_clearance_rows = false;
    const RefineResult refined = RefinePlan(p, plan, {&sc.field, &sc.ground}, s);
    const RefineResult without = RefinePlan(p, plan, {&sc.field, &sc.ground}, corridor_alone);
    ASSERT_FALSE(refined.failure) << m.name << ": " << refined.failure->message;
    ASSERT_FALSE(without.failure) << m.name << ": " << without.failure->message;
    const std::vector<formats::Setpoint> setpoints = SampleSetpoints(p, refined.trajectory, kResampleHz);
    const std::vector<formats::Setpoint> setpoints_without = SampleSetpoints(p, without.trajectory, kResampleHz);
    for (size_t i = 0; i < refined.trajectory.segments.size(); ++i) {
      const RefinedSegment& seg = refined.trajectory.segments[i];
      if (!seg.wheel) continue;
      const RefinedSegment& seg_without = without.trajectory.segments.at(i);
      const SegmentClearance c = MeasureSegment(p, sc.field, seg, setpoints);
      const SegmentClearance w = MeasureSegment(p, sc.field, seg_without, setpoints_without);
      std::printf("%-13s segment %d wheel: %3zu knots; least ground clearance: plan waypoints %.3f m, knots %.3f m "
                  "(knot %d, %.3f m off the plan's path, nearest vertex turns %.0f deg), setpoints %.3f m; required "
                  "%.3f m; %.2f J, %.2f s, %d iterations (corridor alone: knots %.3f m, setpoints %.3f m, %.2f J, %.2f s, "
                  "%d iterations)\n",
                  m.name.c_str(), seg.index, seg.wheel->x.size(), c.plan_m, c.knots_m, c.knot, c.knot_off_path_m,
                  c.knot_vertex_turn_deg, c.setpoints_m, p.clearance_m, seg.predicted_energy_j, seg.duration_s,
                  seg.iterations, w.knots_m, w.setpoints_m, seg_without.predicted_energy_j, seg_without.duration_s,
                  seg_without.iterations);
      std::fflush(stdout);
      // The clearance rows: every knot keeps c (the solver's tolerance), every setpoint
      // within 2 mm (the sagitta between the rows' points on a chord round a corner).
      EXPECT_GE(c.knots_m, p.clearance_m - 1e-5) << m.name << " segment " << seg.index;
      EXPECT_GE(c.setpoints_m, p.clearance_m - 0.002) << m.name << " segment " << seg.index;
    }
  }
}

}  // namespace
}  // namespace capsule::ocp
