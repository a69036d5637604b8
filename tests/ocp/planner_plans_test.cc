// Plans made by the planner's lattice (capsule::planner::MissionPlanner, as `capsule plan`
// makes them) on incline_cliff and wall, through plan.json, refined: every limit at
// every knot and on the setpoint stream resampled at 200 Hz (between the knots),
// clearance included, and the take-off stop with both rotors vertical.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "capsule/dynamics/centre.h"
#include "capsule/ocp/refine.h"
#include "capsule/ocp/sampling.h"
#include "capsule/ocp/wheel_contact.h"
#include "capsule/planner/mission.h"
#include "capsule/robot/robot_file.h"
#include "test_problems.h"

namespace capsule::ocp {
namespace {

using dynamics::AerialIndex;
using dynamics::WheelIndex;

constexpr double kResampleHz = 200;
constexpr int kOmplIterations = 3000;
// The slope under each solved wheel knot against the ground model's there: within 3
// degrees (measured 2.12 and 1.98 on the lattice and OMPL incline_cliff plans; the wheel
// problem's ground profile averages the plane fits over 1 m, which rounds the incline's
// edges). On the incline (ground over 5 degrees) no pause: every knot's speed at least
// 0.8 of the median there (measured 1.00 on both).
constexpr double kSlopeToleranceRad = 3 * M_PI / 180;
constexpr double kInclineSpeedRatio = 0.8;

// The planner's plan from start to goal: the lattice, or
// an OMPL planner with a fixed seed and iteration budget (the same plan on every run).
formats::Plan PlannerPlan(const testing::ScenarioMap& sc, const robot::Robot& planner_robot, const std::string& name,
                          std::vector<double> start, std::vector<double> goal, const std::string& planner = "lattice") {
  const planner::MissionPlanner mp(sc.map.grid, planner_robot, name);
  planner::MissionRequest req;
  req.start = std::move(start);
  req.goal = std::move(goal);
  req.planner = planner;
  req.sampling.iterations = kOmplIterations;
  req.sampling.seed = 1;
  req.lattice.air_stride = planner::DefaultAirStride(sc.map.info.resolution_m);
  req.compare_pure_flight = false;
  const planner::MissionResult r = mp.Run(req);
  EXPECT_EQ(r.plan.status, formats::PlanStatus::kSolved) << r.tried;
  return r.plan;
}

Eigen::Vector3d Com(const OcpParams& p, const formats::Setpoint& sp) {
  return dynamics::ComFromCentre(p.aerial, sp.p_WA, dynamics::RotationFromQuaternion<double>(sp.q_WB.normalized()));
}

// Lateral distance of p from the polyline (m).
double PolylineDistance(const std::vector<Eigen::Vector3d>& w, const Eigen::Vector2d& p) {
  double best = 1e9;
  for (size_t i = 0; i + 1 < w.size(); ++i) {
    const Eigen::Vector2d a = w[i].head<2>(), b = w[i + 1].head<2>();
    const double len2 = (b - a).squaredNorm();
    const double t = len2 > 0 ? std::clamp((p - a).dot(b - a) / len2, 0.0, 1.0) : 0.0;
    best = std::min(best, (a + t * (b - a) - p).norm());
  }
  return best;
}

struct Margins {
  double clearance_knots_m = 1e9, clearance_between_m = 1e9;  // worst (distance - required)
  double speed_between_mps = 1e9;                               // worst (limit - |v|)
  double tilt_between_rad = 1e9;
  double corridor_between_m = 1e9;
  double wheel_speed_between_mps = 1e9;
};

// Every flight knot within the model's and the settings' limits; the air knots'
// clearance margin into m.
void CheckFlightKnots(const OcpParams& p, const OcpSettings& s, const testing::ScenarioMap& sc,
                      const RefinedSegment& seg, Margins* m) {
  const FlightKnots& k = *seg.flight;
  Eigen::Vector3d g;
  for (size_t i = 0; i < k.x.size(); ++i) {
    const auto& x = k.x[i];
    const auto& u = k.u[i];
    for (int j = 0; j < 2; ++j) {
      EXPECT_GE(x[AerialIndex::kThrust + j], p.aerial.rotor.min_thrust_n - 1e-5);
      EXPECT_LE(x[AerialIndex::kThrust + j], p.aerial.rotor.max_thrust_n + 1e-5);
      EXPECT_LE(std::abs(x[AerialIndex::kTilt + j]), p.tilt_limit_rad + 1e-5);
      EXPECT_LE(std::abs(u[AerialIndex::kTiltCommand + j]), p.tilt_limit_rad + 1e-5);
      EXPECT_GE(u[AerialIndex::kMotorCommand + j], -1e-6);
      EXPECT_LE(u[AerialIndex::kMotorCommand + j], 1 + 1e-6);
      EXPECT_LE(std::abs(u[AerialIndex::kTiltCommand + j] - x[AerialIndex::kTilt + j]) / p.aerial.servo_time_constant_s,
                p.aerial.servo_rate_limit_rad_s + 1e-4);
    }
    EXPECT_LE(x.segment<3>(AerialIndex::kVelocity).norm(), s.max_air_speed_mps + 1e-4);
    EXPECT_LE(std::abs(x[AerialIndex::kVelocity + 2]), s.max_climb_mps + 1e-5);
    EXPECT_LE(x.segment<3>(AerialIndex::kRate).cwiseAbs().maxCoeff(), p.max_body_rate_rad_s + 1e-5);
    // The tilt of the attitude q stands for (normalised).
    const Eigen::Vector4d q = x.segment<4>(AerialIndex::kQuaternion).normalized();
    if (i > 0) {
      EXPECT_GE(1 - 2 * (q[1] * q[1] + q[2] * q[2]), std::cos(p.max_attitude_tilt_rad) - 1e-5);
    }
    if (seg.mode == formats::Mode::kAir) {
      m->clearance_knots_m = std::min(m->clearance_knots_m, sc.field.SmoothDistance(x.segment<3>(0), &g) - p.clearance_m);
    }
  }
}

// Every wheel knot within the limits and the corridor; a stop before a take-off
// (`before_takeoff`) leaves both rotors vertical.
void CheckWheelKnots(const OcpParams& p, const OcpSettings& s, const RefinedSegment& seg, bool before_takeoff) {
  const WheelKnots& k = *seg.wheel;
  for (size_t i = 0; i < k.x.size(); ++i) {
    const auto& x = k.x[i];
    EXPECT_LE(std::abs(x[WheelIndex::kSpeed]), s.max_wheel_speed_mps + 1e-5);
    EXPECT_LE(std::abs(x[WheelIndex::kYawRate]), s.max_yaw_rate_rad_s + 1e-5);
    EXPECT_LE(std::abs(x[WheelIndex::kPitch] - RestPitch(p.wheel, k.slope_rad[i])), p.max_pitch_rad + 1e-5);
    EXPECT_LE(dynamics::ServoTorque(p.wheel, x, k.u[i]).cwiseAbs().maxCoeff(), p.wheel.servo_torque_limit_n_m + 1e-5);
    EXPECT_LE(k.u[i].cwiseAbs().maxCoeff(), p.wheel.servo_speed_limit_rad_s + 1e-5);
    if (i > 0 && i + 1 < k.x.size()) {
      EXPECT_LE(PolylineDistance(seg.plan_waypoints, Eigen::Vector2d(x[WheelIndex::kX], x[WheelIndex::kY])),
                p.corridor_half_width_m + 1e-4);
    }
  }
  // The contact rows: kept, and their smallest slack (docs/ocp.md, "Wheel contact").
  const WheelContactSlack slack = ContactSlack(p, s, k);
  EXPECT_GE(slack.normal_n, -1e-5) << "segment " << seg.index;
  EXPECT_GE(slack.friction_n, -1e-5) << "segment " << seg.index;
  std::printf("segment %d contact slack: normal %.2f N (t %.2f s), friction %.2f N (t %.2f s)\n", seg.index,
              slack.normal_n, k.t_s[slack.normal_knot], slack.friction_n, k.t_s[slack.friction_knot]);
  if (!before_takeoff) return;
  const auto& x = k.x.back();
  for (int j = 0; j < 2; ++j) {
    EXPECT_NEAR(dynamics::WrapAngle(x[WheelIndex::kPitch] + x[WheelIndex::kServo + j]), 0, 1e-4)
        << "rotor " << j + 1 << " at the take-off stop of segment " << seg.index;
  }
}

// Between the knots: the setpoint stream at 200 Hz (linear between knots, as the
// onboard receives it); its margins into m.
void CheckStream(const OcpParams& p, const OcpSettings& s, const testing::ScenarioMap& sc, const Trajectory& t,
                 Margins* m) {
  Eigen::Vector3d g;
  const std::vector<formats::Setpoint> stream = SampleSetpoints(p, t, kResampleHz);
  for (const formats::Setpoint& sp : stream) {
    if (sp.mode == formats::Mode::kAir) {
      m->clearance_between_m = std::min(m->clearance_between_m, sc.field.SmoothDistance(Com(p, sp), &g) - p.clearance_m);
    }
    if (formats::IsFlight(sp.mode)) {
      m->speed_between_mps = std::min(m->speed_between_mps, s.max_air_speed_mps - sp.v_W.norm());
      const double zz = 1 - 2 * (sp.q_WB[1] * sp.q_WB[1] + sp.q_WB[2] * sp.q_WB[2]);
      m->tilt_between_rad = std::min(m->tilt_between_rad, p.max_attitude_tilt_rad - std::acos(std::clamp(zz, -1.0, 1.0)));
      EXPECT_LE(sp.thrust_n, 2 * p.aerial.rotor.max_thrust_n + 1e-4);
      EXPECT_LE(sp.w_WB_B.cwiseAbs().maxCoeff(), p.max_body_rate_rad_s + 1e-4);
    }
    if (sp.mode == formats::Mode::kWheel) {
      m->wheel_speed_between_mps = std::min(m->wheel_speed_between_mps, s.max_wheel_speed_mps - std::abs(sp.forward_speed_mps));
    }
  }
  for (const RefinedSegment& seg : t.segments) {
    if (!seg.wheel) continue;
    for (const formats::Setpoint& sp : stream) {
      if (sp.mode != formats::Mode::kWheel || sp.t_s < seg.t0_s + 1e-9 || sp.t_s > seg.t0_s + seg.duration_s - 1e-9) continue;
      m->corridor_between_m =
          std::min(m->corridor_between_m, p.corridor_half_width_m - PolylineDistance(seg.plan_waypoints, sp.p_WA.head<2>()));
    }
  }
}

// The ground model's slope under wheel knot x along its heading: the plane fit of the
// surface nearest the plan path's height there (the nearest waypoint's, less the wheel
// radius), as the refinement reads the ground.
double GroundSlopeUnder(const OcpParams& p, const testing::ScenarioMap& sc, const RefinedSegment& seg,
                        const dynamics::WheelState<double>& x) {
  const Eigen::Vector2d at(x[WheelIndex::kX], x[WheelIndex::kY]);
  double nearest = 1e9, z = 0;
  for (const Eigen::Vector3d& w : seg.plan_waypoints) {
    if ((w.head<2>() - at).norm() < nearest) nearest = (w.head<2>() - at).norm(), z = w[2] - p.wheel.wheel_radius_m;
  }
  double best = 1e9, slope = 0;
  const double yaw = x[WheelIndex::kYaw];
  for (const maps::SurfaceId id : sc.ground.SurfacesAt(at[0], at[1])) {
    const maps::Surface& sf = sc.ground.surface(id);
    if (std::abs(sf.height_m - z) < best) {
      best = std::abs(sf.height_m - z);
      slope = std::atan(sf.gradient_x * std::cos(yaw) + sf.gradient_y * std::sin(yaw));
    }
  }
  return slope;
}

// The slope the wheel problem took under each solved knot against the ground model's
// there (the worst difference, rad); and on the incline (ground slope over 5 degrees),
// the lowest speed over the median speed there (0 without incline knots).
struct SlopeCheck {
  double worst_slope_error_rad = 0;
  double incline_speed_ratio = 0;
};
SlopeCheck CheckSlopes(const OcpParams& p, const testing::ScenarioMap& sc, const RefinedSegment& seg) {
  SlopeCheck c;
  std::vector<double> incline_speeds;
  const WheelKnots& k = *seg.wheel;
  for (size_t i = 0; i < k.x.size(); ++i) {
    const double ground = GroundSlopeUnder(p, sc, seg, k.x[i]);
    c.worst_slope_error_rad = std::max(c.worst_slope_error_rad, std::abs(k.slope_rad[i] - ground));
    if (ground > 5 * M_PI / 180) incline_speeds.push_back(k.x[i][WheelIndex::kSpeed]);
  }
  if (incline_speeds.empty()) return c;
  std::vector<double> sorted = incline_speeds;
  std::sort(sorted.begin(), sorted.end());
  c.incline_speed_ratio = sorted.front() / sorted[sorted.size() / 2];
  std::printf("  wheel segment %d: slope under the knots within %.2f deg of the ground model's; on the incline "
              "(%zu knots) the lowest speed %.3f m/s, %.2f of the median %.3f m/s\n",
              seg.index, c.worst_slope_error_rad * 180 / M_PI, incline_speeds.size(), sorted.front(),
              c.incline_speed_ratio, sorted[sorted.size() / 2]);
  return c;
}

Margins CheckEveryLimit(const OcpParams& p, const OcpSettings& s, const testing::ScenarioMap& sc, const Trajectory& t) {
  Margins m;
  for (size_t si = 0; si < t.segments.size(); ++si) {
    const RefinedSegment& seg = t.segments[si];
    EXPECT_TRUE(Succeeded(seg.status)) << "segment " << si;
    if (seg.flight) {
      CheckFlightKnots(p, s, sc, seg, &m);
    } else {
      CheckWheelKnots(p, s, seg, si + 1 < t.segments.size() && t.segments[si + 1].mode == formats::Mode::kTakeoff);
      const SlopeCheck c = CheckSlopes(p, sc, seg);
      EXPECT_LE(c.worst_slope_error_rad, kSlopeToleranceRad) << "segment " << si;
      if (c.incline_speed_ratio > 0) {
        EXPECT_GE(c.incline_speed_ratio, kInclineSpeedRatio) << "segment " << si;
      }
    }
  }
  CheckStream(p, s, sc, t, &m);
  std::printf("margins: clearance knots %.4f m, between knots %.4f m; speed %.4f m/s, tilt %.4f rad, corridor %.4f m, "
              "wheel speed %.4f m/s (between knots, 200 Hz)\n",
              m.clearance_knots_m, m.clearance_between_m, m.speed_between_mps, m.tilt_between_rad, m.corridor_between_m,
              m.wheel_speed_between_mps);
  for (const auto& seg : t.segments) {
    std::printf("  segment %d %-8s T %6.2f s  E %7.1f J  %3d iterations  %.2f s\n", seg.index, ToString(seg.mode),
                seg.duration_s, seg.predicted_energy_j, seg.iterations, seg.solve_time_s);
  }
  EXPECT_GE(m.clearance_knots_m, -1e-4);
  // Between knots the clearance constraint holds at 7 points an interval; the 200 Hz
  // stream dips below it between those, by at most 1.4 mm (of the 5 cm margin) on the
  // wall's flights over the top, warm-started at the 2 m/s cruise: 2 mm allowed.
  EXPECT_GE(m.clearance_between_m, -2e-3);
  EXPECT_GE(m.speed_between_mps, -1e-4);
  EXPECT_GE(m.tilt_between_rad, -1e-4);
  EXPECT_GE(m.corridor_between_m, -1e-4);
  EXPECT_GE(m.wheel_speed_between_mps, -1e-4);
  return m;
}

// The planner's plan on maps/scenarios/<map>.bt (made with `planner_robot`), refined with
// the default robot, every limit of the trajectory checked; returns the plan.
formats::Plan PlanRefineAndCheck(const std::string& map, const robot::Robot& planner_robot, std::vector<double> start,
                                 std::vector<double> goal, const std::string& planner, size_t min_segments) {
  const OcpParams& p = testing::DefaultParams();
  const OcpSettings s = SettingsFromRobot(testing::DefaultRobot());
  const testing::ScenarioMap sc(map, testing::DefaultRobot());
  const formats::Plan plan = PlannerPlan(sc, planner_robot, map, std::move(start), std::move(goal), planner);
  EXPECT_GE(plan.segments.size(), min_segments);
  if (plan.segments.size() < min_segments) return plan;
  const RefineResult r = RefinePlan(p, plan, {&sc.field, &sc.ground}, s);
  EXPECT_FALSE(r.failure.has_value()) << r.failure->message;
  if (!r.failure) CheckEveryLimit(p, s, sc, r.trajectory);
  return plan;
}

// A robot whose flight is cheap (planning.air_power_factor = 0.04, about 19 W, as tests/planner does): with
// the default robot the lattice rolls through the wall's gap.
robot::Robot CheapFlightRobot() { return robot::LoadRobot("", {"planning.air_power_factor=0.04"}); }

TEST(OcpPlannerPlans, InclineCliffLatticePlanRefined) {
  PlanRefineAndCheck("incline_cliff", testing::DefaultRobot(), {1, 2}, {15, 2}, "lattice", 3);
}

// Over the wall: the plan is made with cheap flight and refined on the default robot.
TEST(OcpPlannerPlans, WallLatticePlanOverTheWallRefined) {
  const formats::Plan plan = PlanRefineAndCheck("wall", CheapFlightRobot(), {13, 1}, {15.5, 1}, "lattice", 3);
  double top = 0;
  for (const auto& seg : plan.segments) {
    for (const auto& p : seg.waypoints) top = std::max(top, p[2]);
  }
  EXPECT_GT(top, 2.5);  // the plan crosses the 2.5 m wall
}

// From the incline's top over the cliff edge (the firmware bridge's end-to-end plan):
// with the tilt bounded at the knots alone the stream between them reached 30.09
// degrees against 30.
TEST(OcpPlannerPlans, CliffEdgeLatticePlanTiltBetweenKnots) {
  PlanRefineAndCheck("incline_cliff", testing::DefaultRobot(), {9.8, 2}, {13, 2}, "lattice", 3);
}

// The same two maps with plans of the default OMPL planner (capsule plan's default).
TEST(OcpPlannerPlans, InclineCliffOmplPlanRefined) {
  PlanRefineAndCheck("incline_cliff", testing::DefaultRobot(), {1, 2}, {15, 2}, planner::kDefaultSamplingPlanner, 3);
}

TEST(OcpPlannerPlans, WallOmplPlanRefined) {
  PlanRefineAndCheck("wall", CheapFlightRobot(), {13, 1}, {15.5, 1}, planner::kDefaultSamplingPlanner, 1);
}

}  // namespace
}  // namespace capsule::ocp
