// The state of charge along a plan (planner/charge.h) from the robot file's battery
// (dynamics/battery.h): the usable energy in closed form, a hover drawn with the
// internal resistance's loss, and a plan longer than the battery.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "capsule/dynamics/battery.h"
#include "capsule/planner/charge.h"
#include "capsule/robot/robot_file.h"

namespace capsule::planner {
namespace {

formats::PlanSegment SegmentOf(formats::Mode mode, double energy_j, double duration_s,
                               std::vector<Eigen::Vector3d> waypoints) {
  formats::PlanSegment s;
  s.mode = mode;
  s.energy_j = energy_j;
  s.duration_s = duration_s;
  s.waypoints = std::move(waypoints);
  return s;
}

// The shipped 6S 3 A h pack, 25.2 V full, 21.0 V empty, 20 % reserve: the usable charge
// is 2.4 A h between V_oc 21.84 V and 25.2 V, 8640 C x 23.52 V = 203.2 kJ.
TEST(Charge, UsableEnergyOfTheShippedBattery) {
  const robot::Battery b = robot::LoadRobot("").battery;
  EXPECT_NEAR(dynamics::UsableEnergyJ(b), 2.4 * 3600 * 0.5 * (21.84 + 25.2), 1e-6);
  EXPECT_NEAR(dynamics::EnergyBetweenJ(b, 0, 3), 3 * 3600 * 23.1, 1e-6);
}

// 100 s of hover (480 W) from full: the charge drawn is P t / V with V the terminal
// voltage, a little below V_oc (I R = 0.5 V at 20 A): between P t / V_oc(full) and
// P t / (V_oc(end) - I R).
TEST(Charge, HoverDrawsThroughTheInternalResistance) {
  const robot::Battery b = robot::LoadRobot("").battery;
  const PlanCharge c = ChargeAlongPlan(b, {SegmentOf(formats::Mode::kAir, 48000, 100, {{0, 0, 1}, {200, 0, 1}})});
  ASSERT_EQ(c.state_of_charge_end.size(), 1u);
  const double drawn_ah = (1 - c.state_of_charge_end[0]) * 3;
  const double v_end = dynamics::OpenCircuitVoltage(b, 3 - drawn_ah);
  EXPECT_GT(drawn_ah, 48000 / 25.2 / 3600);
  EXPECT_LT(drawn_ah, 48000 / (v_end - 20 * 0.025) / 3600);
  EXPECT_GT(drawn_ah, 48000 / v_end / 3600);  // the resistance's loss shows
  EXPECT_EQ(c.missing_energy_j, 0);
  EXPECT_FALSE(c.reserve_reached.has_value());
}

// A 30 mA h battery (2032 J usable) under a 1000 J wheel segment and a 2000 J flight:
// the charge reaches the reserve in the flight, about a half of the way along it, and
// the missing energy is about the plan's energy less the usable (more: the losses).
TEST(Charge, APlanLongerThanTheBatteryReachesTheReserve) {
  robot::Battery b = robot::LoadRobot("").battery;
  b.capacity_ah = 0.03;
  const PlanCharge c = ChargeAlongPlan(b, {SegmentOf(formats::Mode::kWheel, 1000, 100, {{0, 0, 0}, {50, 0, 0}}),
                                           SegmentOf(formats::Mode::kAir, 2000, 4, {{50, 0, 0}, {58, 0, 0}})});
  EXPECT_NEAR(c.usable_energy_j, 0.024 * 3600 * 0.5 * (21.84 + 25.2), 1e-9);
  ASSERT_TRUE(c.reserve_reached.has_value());
  EXPECT_EQ(c.reserve_reached->segment, 1u);
  EXPECT_GT(c.reserve_reached->time_s, 100);
  EXPECT_LT(c.reserve_reached->time_s, 104);
  EXPECT_NEAR(c.reserve_reached->p_W.x(), 50 + 8 * (c.reserve_reached->time_s - 100) / 4, 1e-9);
  EXPECT_GT(c.missing_energy_j, 3000 - c.usable_energy_j);
  EXPECT_LT(c.missing_energy_j, 1.1 * (3000 - c.usable_energy_j));
  EXPECT_LT(c.state_of_charge_end[1], b.reserve_fraction);
}

}  // namespace
}  // namespace capsule::planner
