// The cost model against cost_model.h's formulas with the robot file's defaults (m = 1.8
// kg, wheel 5.25 W at 0.6 m/s, climb efficiency 0.5; flight from dynamics::FlightPower,
// take-off hold 2 s + 1 s), and the flight prices following the robot file.
#include <gtest/gtest.h>

#include <cmath>
#include <utility>
#include <vector>

#include "capsule/dynamics/flight_power.h"
#include "capsule/planner/cost_model.h"
#include "capsule/planner/plan.h"
#include "capsule/robot/robot_file.h"

namespace capsule::planner {
namespace {

using formats::Mode;

// A plan along y, priced by PriceSegments: a roll from x_start to x_takeoff (the axle at
// 0.14 m), a take-off there to air_z, a flight to x_landing and a landing.
formats::Plan RollFlyLand(const CostModel& m, double y, double x_start, double x_takeoff, double x_landing,
                          double air_z) {
  formats::Plan plan;
  auto add = [&plan](Mode mode, std::vector<Eigen::Vector3d> waypoints) {
    formats::PlanSegment s;
    s.mode = mode;
    s.waypoints = std::move(waypoints);
    plan.segments.push_back(s);
  };
  const double ground_z = 0.14;
  add(Mode::kWheel, {{x_start, y, ground_z}, {x_takeoff, y, ground_z}});
  add(Mode::kTakeoff, {{x_takeoff, y, ground_z}, {x_takeoff, y, air_z}});
  add(Mode::kAir, {{x_takeoff, y, air_z}, {x_landing, y, air_z}});
  add(Mode::kLanding, {{x_landing, y, air_z}, {x_landing, y, ground_z}});
  PriceSegments(m, &plan);
  return plan;
}

constexpr double kMg = 1.8 * 9.80665;
constexpr double kWheelJPerM = 5.25 / 0.6;  // planning.wheel_power_w / wheel_speed_mps

TEST(CostModel, RollingLevelAndClimb) {
  const CostModel m(robot::LoadRobot(""));
  const SegmentCost level = m.Segment(Mode::kWheel, {{0, 0, 0}, {1, 0, 0}});
  EXPECT_NEAR(level.energy_j, kWheelJPerM, 1e-12);  // 1 m x 5.25 W / 0.6 m/s
  EXPECT_NEAR(level.duration_s, 1 / 0.6, 1e-12);
  EXPECT_NEAR(level.length_m, 1.0, 1e-12);
  const SegmentCost climb = m.Segment(Mode::kWheel, {{0, 0, 0}, {3, 0, 4}});
  EXPECT_NEAR(climb.length_m, 5.0, 1e-12);
  EXPECT_NEAR(climb.energy_j, 5 * kWheelJPerM + kMg * 4 / 0.5, 1e-9);
  // Down again: the descent gives nothing back, the climb counts piece by piece.
  const SegmentCost up_down = m.Segment(Mode::kWheel, {{0, 0, 0}, {3, 0, 4}, {6, 0, 0}});
  EXPECT_NEAR(up_down.energy_j, 10 * kWheelJPerM + kMg * 4 / 0.5, 1e-9);
  EXPECT_NEAR(up_down.duration_s, 10 / 0.6, 1e-12);
}

TEST(CostModel, FlightFiguresFromTheRotorModel) {
  const robot::Robot r = robot::LoadRobot("");
  const CostModel m(r);
  const FlightFigures& f = m.flight();
  // Momentum theory by hand: 8.83 N a rotor on a 7-inch disc, FM 0.5589, motor + ESC 0.80.
  const double area = M_PI * 0.0889 * 0.0889;
  const double v_h = std::sqrt(kMg / 2 / (2 * 1.225 * area));
  const double idle = 3.69 + 2 * 0.6;
  EXPECT_NEAR(f.hover_power_w, idle + 2 * (kMg / 2) * v_h / (0.5589 * 0.80), 1e-9);
  EXPECT_NEAR(f.hover_power_w, 480.6, 0.01 * 480.6);  // the paper's table, which the file is calibrated to
  // The drag's power is small against hover's up to 65 m/s: the speed limit binds.
  EXPECT_DOUBLE_EQ(f.cruise_speed_mps, 2.0);
  const dynamics::FlightPower power(r);
  EXPECT_LT(power.Level(2.0) / 2.0, power.Level(1.9) / 1.9);
  EXPECT_GT(power.CruiseSpeed(200.0), 30.0);
  EXPECT_LT(power.CruiseSpeed(200.0), 100.0);
  EXPECT_LT(power.Level(power.CruiseSpeed(200.0)) / power.CruiseSpeed(200.0), power.Level(200.0) / 200.0);
  // Climb: 2 FM eta = 0.894 of the extra power would go into height; the drag c_d v at
  // 0.5 m/s costs 2 W of the 12 W, so 0.734. Descent draws less than hover.
  EXPECT_NEAR(f.climb_efficiency, 0.734, 0.005);
  EXPECT_LT(f.climb_efficiency, 2 * 0.5589 * 0.80);
  EXPECT_LT(f.landing_power_w, f.hover_power_w);
  EXPECT_NEAR(f.accel_mps2, 9.80665 * std::tan(M_PI / 6), 1e-12);
  EXPECT_GT(f.accel_power_w, f.hover_power_w * std::pow(1 / std::cos(M_PI / 6), 1.5) - idle);
}

TEST(CostModel, FlyingTakeoffLanding) {
  const CostModel m(robot::LoadRobot(""));
  const FlightFigures& f = m.flight();
  // 2 m level at 2 m/s, then 1 m straight up at the air climb limit 1.5 m/s.
  const SegmentCost air = m.Segment(Mode::kAir, {{0, 0, 1}, {0, 2, 1}, {0, 2, 2}});
  EXPECT_NEAR(air.duration_s, 1.0 + 1 / 1.5, 1e-12);
  EXPECT_NEAR(air.energy_j, f.cruise_power_w * air.duration_s + kMg * 1 / f.climb_efficiency, 1e-9);
  // A 0.5 m rise at the take-off climb 0.5 m/s, after the hold; half the rest-to-rest part.
  const SegmentCost up = m.Segment(Mode::kTakeoff, {{0, 0, 0.14}, {0, 0, 0.64}});
  const double hold_j = 2 * f.idle_power_w + 1 * f.hover_power_w;
  EXPECT_NEAR(up.duration_s, 3 + 1.0 + f.rest_to_rest_s / 2, 1e-12);
  EXPECT_NEAR(up.energy_j, hold_j + f.cruise_power_w * 1.0 + kMg * 0.5 / f.climb_efficiency + f.rest_to_rest_j / 2, 1e-9);
  // A landing from 0.5 m above the ground pose descends at control.mode.landing_descent_mps.
  const SegmentCost down = m.Segment(Mode::kLanding, {{0, 0, 0.64}, {0, 0, 0.14}});
  EXPECT_NEAR(down.duration_s, 0.5 / 0.4 + f.rest_to_rest_s / 2, 1e-12);
  EXPECT_NEAR(down.energy_j, f.landing_power_w * 0.5 / 0.4 + f.rest_to_rest_j / 2, 1e-9);
  // Starting higher costs the height: 1 m more is 2.5 s more of descent.
  const SegmentCost high = m.Segment(Mode::kLanding, {{0, 0, 1.64}, {0, 0, 0.14}});
  EXPECT_NEAR(high.energy_j - down.energy_j, f.landing_power_w * 1.0 / 0.4, 1e-9);
  const SegmentCost still = m.Segment(Mode::kTakeoff, {{1, 1, 1}});
  EXPECT_NEAR(still.energy_j, hold_j + f.rest_to_rest_j / 2, 1e-9);
  EXPECT_NEAR(still.length_m, 0.0, 0.0);
  // The lower bounds hold for every piece: per metre, and the climb at eta_max.
  for (const Mode mode : {Mode::kWheel, Mode::kAir, Mode::kTakeoff, Mode::kLanding}) {
    for (const Eigen::Vector3d& b : {Eigen::Vector3d(3, 0, 0), Eigen::Vector3d(0, 0, 2), Eigen::Vector3d(0, 0, -2),
                                     Eigen::Vector3d(1, 1, 0.3)}) {
      const SegmentCost c = m.Piece(mode, Eigen::Vector3d::Zero(), b);
      const Mode per = mode == Mode::kWheel ? Mode::kWheel : Mode::kAir;
      EXPECT_GE(m.Objective(c) + 1e-9,
                m.ObjectivePerMetre(per) * b.norm() + kMg * std::max(b.z(), 0.0) / m.MaxClimbEfficiency());
    }
  }
}

// In a plan the rest-to-rest part moves from the take-off and the landing to the air
// segment between them; the totals stay the search's.
TEST(CostModel, PlanGivesTheRestToRestPartToTheAirSegment) {
  const CostModel m(robot::LoadRobot(""));
  // One wheel turn: no take-off stop shift.
  const formats::Plan plan = RollFlyLand(m, 0, 1 - 2 * M_PI * 0.14, 1, 3, 0.64);
  const double half_j = m.flight().rest_to_rest_j / 2;
  double search_j = 0;
  for (const auto& s : plan.segments) search_j += m.Segment(s.mode, s.waypoints).energy_j;
  EXPECT_NEAR(plan.total.energy_j, search_j, 1e-9);
  EXPECT_NEAR(plan.segments[1].energy_j, m.Segment(Mode::kTakeoff, plan.segments[1].waypoints).energy_j - half_j, 1e-9);
  EXPECT_NEAR(plan.segments[2].energy_j, m.Segment(Mode::kAir, plan.segments[2].waypoints).energy_j + 2 * half_j, 1e-9);
  EXPECT_NEAR(plan.segments[3].energy_j, m.Segment(Mode::kLanding, plan.segments[3].waypoints).energy_j - half_j, 1e-9);
  EXPECT_NEAR(plan.segments[2].duration_s, 1.0 + m.flight().rest_to_rest_s, 1e-12);
  EXPECT_LT(PricingError(m, plan), 1e-12);
}

// The take-off stop (plan.h): the wheels stop n = floor((L_s + 0.05) / 2 pi r) turns from
// the segment's start, L_s its length along the surface (as the optimizer counts them).
TEST(CostModel, TakeoffStopAWholeNumberOfWheelTurns) {
  const double r = 0.14, turn = 2 * M_PI * r;
  const TakeoffStop flat = TakeoffStopOf({{2, 8, 0.14}, {5.4, 8, 0.14}}, r);
  EXPECT_EQ(flat.turns, 3);  // floor(3.45 / 0.8796)
  EXPECT_NEAR(flat.wheel_waypoints.back().x(), 2 + 3 * turn, 1e-12);
  EXPECT_NEAR(flat.shift_W.x(), 2 + 3 * turn - 5.4, 1e-12);
  EXPECT_EQ(flat.shift_W.y(), 0);
  EXPECT_EQ(flat.shift_W.z(), 0);
  // A 10 degree ramp of 5 m (horizontal), then 2 m of flat: 7.077 m along the surface,
  // 8 turns (7.037 m), which is 5 / cos 10 deg + 1.960 m: the stop 0.040 m before the end.
  const double rise = 5 * std::tan(10 * M_PI / 180);
  const TakeoffStop ramp = TakeoffStopOf({{0, 0, 0.14}, {5, 0, 0.14 + rise}, {7, 0, 0.14 + rise}}, r);
  EXPECT_EQ(ramp.turns, 8);
  EXPECT_NEAR(ramp.wheel_waypoints.back().x(), 5 + 8 * turn - 5 / std::cos(10 * M_PI / 180), 1e-9);
  ASSERT_EQ(ramp.wheel_waypoints.size(), 3u);
  // 1.95 m of flat: 7.0 m horizontally with the window, 7 turns, but 7.077 m along the
  // surface, 8 turns: the stop 0.010 m past the end, inside the window ahead.
  const TakeoffStop surface = TakeoffStopOf({{0, 0, 0.14}, {5, 0, 0.14 + rise}, {6.95, 0, 0.14 + rise}}, r);
  EXPECT_EQ(surface.turns, 8);
  EXPECT_NEAR(surface.wheel_waypoints.back().x(), 5 + 8 * turn - 5 / std::cos(10 * M_PI / 180), 1e-9);
  EXPECT_GT(surface.shift_W.x(), 0);
  EXPECT_LT(surface.shift_W.x(), 0.05);
  // Less than a turn (minus the 5 cm window): the wheels do not roll at all.
  const TakeoffStop short_roll = TakeoffStopOf({{0, 0, 0.14}, {0, 0.5, 0.14}}, r);
  EXPECT_EQ(short_roll.turns, 0);
  EXPECT_NEAR(short_roll.shift_W.y(), -0.5, 1e-12);
  // Within the window ahead: the stop lies up to 5 cm past the planned point.
  const TakeoffStop ahead = TakeoffStopOf({{0, 0, 0.14}, {turn - 0.03, 0, 0.14}}, r);
  EXPECT_EQ(ahead.turns, 1);
  EXPECT_NEAR(ahead.shift_W.x(), 0.03, 1e-12);
}

// A plan prices the take-off stop: the wheel segment up to the stop, the take-off rising
// there and the air segment flying from above it. TakeoffStopObjective is the difference
// to the search's price of the same waypoints.
TEST(CostModel, PlanPricesTheTakeoffStop) {
  const CostModel m(robot::LoadRobot(""));
  const formats::Plan plan = RollFlyLand(m, 0, 2, 5.4, 7.4, 0.64);
  const TakeoffStop stop = TakeoffStopOf(plan.segments[0].waypoints, m.wheel_radius_m());
  const double back = -stop.shift_W.x();  // 0.761 m
  EXPECT_NEAR(back, 3.4 - 3 * 2 * M_PI * 0.14, 1e-12);
  EXPECT_NEAR(plan.segments[0].length_m, 3.4 - back, 1e-12);
  EXPECT_NEAR(plan.segments[0].energy_j, (3.4 - back) * kWheelJPerM, 1e-9);
  EXPECT_NEAR(plan.segments[1].energy_j,
              m.Segment(Mode::kTakeoff, plan.segments[1].waypoints).energy_j - m.flight().rest_to_rest_j / 2, 1e-9);
  const SegmentCost air = m.Segment(Mode::kAir, {{5.4 - back, 0, 0.64}, {7.4, 0, 0.64}});
  EXPECT_NEAR(plan.segments[2].energy_j, air.energy_j + m.flight().rest_to_rest_j, 1e-9);
  EXPECT_NEAR(plan.segments[2].length_m, 2 + back, 1e-12);
  double search_j = 0;
  for (const auto& s : plan.segments) search_j += m.Objective(m.Segment(s.mode, s.waypoints));
  EXPECT_NEAR(plan.objective - search_j, TakeoffStopObjective(m, plan.segments), 1e-9);
  EXPECT_NEAR(TakeoffStopObjective(m, plan.segments), back * (m.flight().cruise_j_per_m - kWheelJPerM), 1e-9);
  EXPECT_LT(PricingError(m, plan), 1e-12);
}

// A roll shorter than a turn (less the 5 cm window) stops where it began: the wheel
// segment costs nothing, the take-off rises at the roll's start and the air segment flies
// the roll's length more (the optimizer takes off there: the decision test's fly-over,
// 0.70 m of roll before the take-off).
TEST(CostModel, PlanPricesARollShorterThanATurnAsNoRoll) {
  const CostModel m(robot::LoadRobot(""));
  const formats::Plan plan = RollFlyLand(m, 1, 1.55, 2.25, 3.65, 0.55);
  EXPECT_EQ(plan.segments[0].energy_j, 0.0);
  EXPECT_EQ(plan.segments[0].duration_s, 0.0);
  EXPECT_EQ(plan.segments[0].length_m, 0.0);
  EXPECT_NEAR(plan.segments[1].energy_j,
              m.Segment(Mode::kTakeoff, plan.segments[1].waypoints).energy_j - m.flight().rest_to_rest_j / 2, 1e-9);
  const SegmentCost air = m.Segment(Mode::kAir, {{1.55, 1, 0.55}, {3.65, 1, 0.55}});
  EXPECT_NEAR(plan.segments[2].length_m, 2.1, 1e-12);
  EXPECT_NEAR(plan.segments[2].energy_j, air.energy_j + m.flight().rest_to_rest_j, 1e-9);
  EXPECT_NEAR(TakeoffStopObjective(m, plan.segments), 0.7 * (m.flight().cruise_j_per_m - kWheelJPerM), 1e-9);
  EXPECT_LT(PricingError(m, plan), 1e-12);
}

// The flight prices follow the robot file: body.mass_kg 1.8 -> 2.3 kg (+28 %) raises an
// air segment's cost by the model's own power ratio, which momentum theory puts near
// (2.3 / 1.8)^1.5 (the idle draw and the drag keep it a little below); a better
// propeller (figure of merit 0.5589 -> 0.7) lowers it by about the ratio of the two.
TEST(CostModel, FlightFollowsTheRobotFile) {
  const std::vector<Eigen::Vector3d> hop = {{0, 0, 1}, {3, 0, 1}};
  const std::vector<Eigen::Vector3d> landing = {{3, 0, 1.5}, {3, 0, 0.14}};
  const CostModel base(robot::LoadRobot(""));
  const CostModel heavy(robot::LoadRobot("", {"body.mass_kg=2.3"}));
  const CostModel better(robot::LoadRobot("", {"power.figure_of_merit=0.7"}));
  const double model_ratio = dynamics::FlightPower(robot::LoadRobot("", {"body.mass_kg=2.3"})).Level(2.0) /
                             dynamics::FlightPower(robot::LoadRobot("")).Level(2.0);
  const double hop_ratio = heavy.Segment(Mode::kAir, hop).energy_j / base.Segment(Mode::kAir, hop).energy_j;
  EXPECT_NEAR(hop_ratio, model_ratio, 1e-12);
  EXPECT_NEAR(hop_ratio, std::pow(2.3 / 1.8, 1.5), 0.02);
  const double landing_ratio =
      heavy.Segment(Mode::kLanding, landing).energy_j / base.Segment(Mode::kLanding, landing).energy_j;
  EXPECT_NEAR(landing_ratio, std::pow(2.3 / 1.8, 1.5), 0.03);
  const double fm_ratio = better.Segment(Mode::kAir, hop).energy_j / base.Segment(Mode::kAir, hop).energy_j;
  EXPECT_LT(fm_ratio, 1.0);
  EXPECT_NEAR(fm_ratio, 0.5589 / 0.7, 0.01);
  // Rolling does not change with the propeller.
  EXPECT_DOUBLE_EQ(better.Segment(Mode::kWheel, hop).energy_j, base.Segment(Mode::kWheel, hop).energy_j);
}

TEST(CostModel, QuietZonesBySphericalSpreading) {
  const CostModel m(robot::LoadRobot(""));
  const QuietZone z{{0, 0, 0}, 45.4};
  EXPECT_NEAR(m.MinDistance(Mode::kAir, z), 100.0, 1e-9);           // 85.4 - 40 dB
  EXPECT_NEAR(m.MinDistance(Mode::kWheel, z), std::pow(10.0, 7.7 / 20), 1e-9);  // 53.1 - 45.4 dB
  // A flight passing 99 m from the observer breaks the limit, at 101 m it does not.
  EXPECT_FALSE(m.Quiet(Mode::kAir, {-200, 99, 0}, {200, 99, 0}, {z}));
  EXPECT_TRUE(m.Quiet(Mode::kAir, {-200, 101, 0}, {200, 101, 0}, {z}));
  EXPECT_TRUE(m.Quiet(Mode::kWheel, {-200, 3, 0}, {200, 3, 0}, {z}));
  EXPECT_NEAR(PointSegmentDistance({0, 0, 0}, {1, -1, 0}, {1, 1, 0}), 1.0, 1e-12);
  EXPECT_NEAR(PointSegmentDistance({0, 0, 0}, {3, 4, 0}, {6, 8, 0}), 5.0, 1e-12);
}

TEST(CostModel, RejectsNonsense) {
  robot::Robot r = robot::LoadRobot("");
  r.planning.wheel_speed_mps = 0;
  EXPECT_THROW(CostModel{r}, std::invalid_argument);
  robot::Robot s = robot::LoadRobot("");
  s.planning.max_air_speed_mps = 0;
  EXPECT_THROW(CostModel{s}, std::invalid_argument);
}

}  // namespace
}  // namespace capsule::planner
