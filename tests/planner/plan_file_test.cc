// plan.json: writer and reader round trip, pricing agreement, and errors that name the
// file and the key.
#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>

#include "capsule/planner/plan.h"
#include "capsule/robot/robot_file.h"
#include "support/test_text.h"

namespace capsule::planner {
namespace {

using formats::Mode;
using formats::Plan;
using formats::PlanFileError;
using formats::PlanStatus;
using formats::PlanFromJsonText;
using formats::PlanToJsonText;
using formats::ReadPlanFile;
using formats::WritePlanFile;

constexpr double kTurnM = 2 * M_PI * 0.14;  // one turn of the 0.14 m wheels

Plan Example(const CostModel& m) {
  Plan p;
  p.status = PlanStatus::kSolved;
  p.planner = "lattice";
  p.planning_time_s = 0.25;
  p.pure_flight_time_s = 0.125;
  p.map = "x.bt";
  p.start_W = {2 - kTurnM, 2, 0.14};
  p.goal_W = {5, 2, 0.14};
  // The first roll is one wheel turn, so the take-off stop is the planned point (plan.h).
  p.segments = {{Mode::kWheel, 0, 0, 0, {{2 - kTurnM, 2, 0.14}, {2, 2, 0.14}}, std::nullopt},
                {Mode::kTakeoff, 0, 0, 0, {{2, 2, 0.14}, {2, 2, 1.0}}, std::nullopt},
                {Mode::kAir, 0, 0, 0, {{2, 2, 1.0}, {4, 2, 1.0}}, std::nullopt},
                {Mode::kLanding, 0, 0, 0, {{4, 2, 1.0}, {4, 2, 0.14}}, std::nullopt},
                {Mode::kWheel, 0, 0, 0, {{4, 2, 0.14}, {5, 2, 0.14}}, std::nullopt}};
  PriceSegments(m, &p);
  return p;
}

TEST(PlanFile, RoundTripAndPricing) {
  const CostModel m(robot::LoadRobot(""));
  const Plan p = Example(m);
  EXPECT_NEAR(p.total.length_m, kTurnM + 0.86 + 2 + 0.86 + 1, 1e-12);
  EXPECT_NEAR(p.EnergyOf(Mode::kWheel), (kTurnM + 1) * 5.25 / 0.6, 1e-12);
  // 2 m at the cruise speed (2 m/s) with the flight's rest-to-rest part (plan.h).
  EXPECT_NEAR(p.EnergyOf(Mode::kAir), 1.0 * m.flight().cruise_power_w + m.flight().rest_to_rest_j, 1e-9);
  const std::string path = std::string(CAPSULE_BINARY_DIR) + "/planner_round_trip.json";
  WritePlanFile(p, path);
  const Plan q = ReadPlanFile(path);
  std::remove(path.c_str());
  ASSERT_EQ(q.segments.size(), 5u);
  EXPECT_EQ(q.status, PlanStatus::kSolved);
  EXPECT_EQ(q.planner, "lattice");
  EXPECT_EQ(q.planning_time_s, 0.25);
  EXPECT_EQ(q.pure_flight_time_s, 0.125);
  // Files written before the key existed still read (0: not run).
  std::string old_text = PlanToJsonText(p);
  const std::string key = " \"pure_flight_time_s\": 0.125,\n";
  ASSERT_NE(old_text.find(key), std::string::npos) << old_text.substr(0, 300);
  old_text.erase(old_text.find(key), key.size());
  EXPECT_EQ(PlanFromJsonText(old_text, "old.json").pure_flight_time_s, 0.0);
  EXPECT_EQ(q.segments[1].mode, Mode::kTakeoff);
  EXPECT_EQ(q.segments[3].mode, Mode::kLanding);
  EXPECT_NEAR(q.total.energy_j, p.total.energy_j, 1e-9);
  EXPECT_NEAR(q.objective, p.objective, 1e-9);
  EXPECT_NEAR((q.segments[2].waypoints[1] - Eigen::Vector3d(4, 2, 1)).norm(), 0.0, 1e-12);
  EXPECT_LT(PricingError(m, q), 1e-12);
  // The state of charge along the plan (planner/charge.h) round-trips.
  ASSERT_TRUE(p.battery.has_value());
  ASSERT_TRUE(q.battery.has_value());
  EXPECT_EQ(q.battery->usable_energy_j, p.battery->usable_energy_j);
  EXPECT_EQ(q.battery->state_of_charge_end, p.battery->state_of_charge_end);
  EXPECT_LT(q.battery->state_of_charge_end, 1.0);
  for (size_t i = 0; i < q.segments.size(); ++i) EXPECT_EQ(q.segments[i].state_of_charge_end, p.segments[i].state_of_charge_end);
  Plan bad = q;
  bad.segments[2].energy_j *= 1.1;
  EXPECT_NEAR(PricingError(m, bad), 0.1, 1e-9);
}

void ExpectError(const std::string& text, const std::string& fragment) {
  try {
    PlanFromJsonText(text, "p.json");
    ADD_FAILURE() << "no error for " << text;
  } catch (const PlanFileError& e) {
    EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("p.json"), std::string::npos) << e.what();
  }
}

TEST(PlanFile, ErrorsNameTheKey) {
  const CostModel m(robot::LoadRobot(""));
  const std::string good = PlanToJsonText(Example(m));
  ExpectError("{", "not JSON");
  ExpectError("[1]", "not an object");
  ExpectError("{\"status\": \"maybe\"}", "'status'");
  auto replace = [&](const std::string& from, const std::string& to) {
    return test_support::ReplacedOnce(good, from, to);
  };
  ExpectError(replace("\"wheel\"", "\"swim\""), "segment 0 'mode'");
  ExpectError(replace("\"energy_j\"", "\"energy\""), "no key 'energy_j'");
  ExpectError(replace("\"waypoints\": [", "\"waypoints\": [[1, 2], "), "waypoint 0");
  EXPECT_THROW(ReadPlanFile("/nonexistent/plan.json"), PlanFileError);
}

}  // namespace
}  // namespace capsule::planner
