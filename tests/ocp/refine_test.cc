// Whole plans refined segment by segment on the shipped scenario maps: every limit at
// every knot, continuity at the joins, clearance, the trajectory.json it writes, and a
// robot that cannot fly failing with the binding limit named.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <string>

#include "capsule/dynamics/centre.h"
#include "capsule/ocp/refine.h"
#include "capsule/ocp/sampling.h"
#include "test_problems.h"

namespace capsule::ocp {
namespace {

using dynamics::AerialIndex;
using dynamics::WheelIndex;

// The robot centre of an aerial state.
Eigen::Vector3d Centre(const OcpParams& p, const dynamics::AerialState<double>& x) {
  return dynamics::CentreFromCom(p.aerial, Eigen::Vector3d(x.segment<3>(AerialIndex::kPosition)),
                                 dynamics::RotationFromQuaternion<double>(
                                     Eigen::Vector4d(x.segment<4>(AerialIndex::kQuaternion).normalized())));
}

void CheckTrajectory(const OcpParams& p, const OcpSettings& s, const maps::DistanceField& field, const Trajectory& t) {
  const dynamics::WheelParams<double>& wheel = p.wheel;
  std::optional<Eigen::Vector3d> last_end;
  bool last_was_wheel = false;
  for (const auto& seg : t.segments) {
    EXPECT_TRUE(Succeeded(seg.status)) << "segment " << seg.index;
    if (seg.flight) {
      const auto& k = *seg.flight;
      const Eigen::Vector3d start = Centre(p, k.x.front());
      // After wheels the join is in the plane (the wheel state has no height).
      if (last_end) {
        EXPECT_LT((start - *last_end).head(last_was_wheel ? 2 : 3).norm(), 0.02) << "join before segment " << seg.index;
      }
      last_was_wheel = false;
      for (size_t i = 0; i < k.x.size(); ++i) {
        const auto& x = k.x[i];
        for (int j = 0; j < 2; ++j) {
          EXPECT_LE(x[AerialIndex::kThrust + j], p.aerial.rotor.max_thrust_n + 1e-5);
          EXPECT_LE(std::abs(x[AerialIndex::kTilt + j]), p.tilt_limit_rad + 1e-5);
        }
        EXPECT_LE(x.segment<3>(AerialIndex::kVelocity).norm(), s.max_air_speed_mps + 1e-4);
        if (seg.mode == formats::Mode::kAir) {
          Eigen::Vector3d g;
          EXPECT_GE(field.SmoothDistance(x.segment<3>(0), &g), p.clearance_m - 1e-4) << "segment " << seg.index << " knot " << i;
        }
      }
      // Between knots: the linear interpolation at 10 points an interval keeps the clearance
      // of the cruise within 2 cm.
      if (seg.mode == formats::Mode::kAir) {
        for (size_t i = 0; i + 1 < k.x.size(); ++i) {
          for (int m = 1; m < 10; ++m) {
            const Eigen::Vector3d q = k.x[i].segment<3>(0) + m / 10.0 * (k.x[i + 1].segment<3>(0) - k.x[i].segment<3>(0));
            EXPECT_GE(field.Distance(q), p.clearance_m - 0.02);
          }
        }
      }
      last_end = Centre(p, k.x.back());
    } else {
      const auto& k = *seg.wheel;
      const Eigen::Vector2d start(k.x.front()[WheelIndex::kX], k.x.front()[WheelIndex::kY]);
      if (last_end) {
        EXPECT_LT((start - last_end->head<2>()).norm(), 0.02) << "join before segment " << seg.index;
      }
      for (size_t i = 0; i < k.x.size(); ++i) {
        const auto& x = k.x[i];
        EXPECT_LE(std::abs(x[WheelIndex::kSpeed]), s.max_wheel_speed_mps + 1e-5);
        EXPECT_LE(std::abs(x[WheelIndex::kPitch] - RestPitch(wheel, k.slope_rad[i])), p.max_pitch_rad + 1e-5);
        EXPECT_LE(dynamics::ServoTorque(wheel, x, k.u[i]).cwiseAbs().maxCoeff(), wheel.servo_torque_limit_n_m + 1e-5);
      }
      last_end = Eigen::Vector3d(k.x.back()[WheelIndex::kX], k.x.back()[WheelIndex::kY], 0);
      last_was_wheel = true;
    }
  }
}

// tests/ocp/plans/<plan>.json refined on maps/scenarios/<map>.bt with the default robot:
// every segment solved (five of them), every limit checked.
RefineResult RefineAndCheck(const std::string& map_name, const std::string& plan_name) {
  const OcpParams& p = testing::DefaultParams();
  const OcpSettings s = SettingsFromRobot(testing::DefaultRobot());
  const testing::ScenarioMap m(map_name, testing::DefaultRobot());
  const formats::Plan plan = formats::ReadPlanFile(std::string(CAPSULE_SOURCE_DIR) + "/tests/ocp/plans/" + plan_name + ".json");
  RefineResult r = RefinePlan(p, plan, {&m.field, &m.ground}, s);
  EXPECT_FALSE(r.failure.has_value()) << r.failure->message;
  EXPECT_EQ(r.trajectory.segments.size(), 5u);
  if (!r.failure) CheckTrajectory(p, s, m.field, r.trajectory);
  return r;
}

TEST(OcpRefine, InclineCliffPlan) {
  const RefineResult r = RefineAndCheck("incline_cliff", "incline_cliff");
  ASSERT_FALSE(r.failure.has_value());
  ASSERT_EQ(r.trajectory.segments.size(), 5u);
  // The incline's slope reached the wheel problem: about 10 degrees in the middle of the climb.
  const auto& w = *r.trajectory.segments[0].wheel;
  double max_slope = 0;
  for (double b : w.slope_rad) max_slope = std::max(max_slope, b);
  EXPECT_NEAR(max_slope * 180 / M_PI, 10, 1.5);
  const nlohmann::json j = nlohmann::json::parse(formats::TrajectoryToJsonText(ToFormatsTrajectory(testing::DefaultParams(), r.trajectory, 50)));
  EXPECT_EQ(j["format"], "capsule-trajectory");
  EXPECT_EQ(j["segments"].size(), 5u);
  EXPECT_NEAR(j["setpoints"]["items"].size(), r.trajectory.duration_s * 50, 2);
  EXPECT_GT(r.trajectory.predicted_energy_j, 0);
  for (const auto& seg : r.trajectory.segments) {
    std::printf("segment %d %-8s T %6.2f s  E %7.1f J  %3d iterations  %.2f s  (%d variables)\n", seg.index,
                ToString(seg.mode), seg.duration_s, seg.predicted_energy_j, seg.iterations, seg.solve_time_s, seg.variables);
  }
}

TEST(OcpRefine, WallPlanOverTheWall) {
  const RefineResult r = RefineAndCheck("wall", "wall_over");
  ASSERT_FALSE(r.failure.has_value());
  ASSERT_EQ(r.trajectory.segments.size(), 5u);
  // The cruise crosses the wall (x 14.0 .. 14.4, 2.5 m high) above it.
  const auto& air = *r.trajectory.segments[2].flight;
  bool crossed = false;
  for (const auto& x : air.x) crossed |= x[0] > 14.0 && x[0] < 14.4 && x[2] > 2.5 + testing::DefaultParams().clearance_m - 1e-3;
  EXPECT_TRUE(crossed);
}

TEST(OcpRefine, TooLittleThrustFailsNamingTheLimit) {
  robot::Robot robot = testing::DefaultRobot();
  robot.rotors.max_thrust_n = 8.0;  // 16 N for a 17.7 N robot
  const OcpSettings s = SettingsFromRobot(robot);
  const formats::Plan plan = formats::ReadPlanFile(std::string(CAPSULE_SOURCE_DIR) + "/tests/ocp/plans/incline_cliff.json");
  const RefineResult r = RefinePlan(robot, plan, {}, s);
  ASSERT_TRUE(r.failure.has_value());
  EXPECT_EQ(r.failure->segment, 1);
  EXPECT_EQ(r.failure->status, SolveStatus::kInfeasible);
  EXPECT_EQ(r.failure->limit, "rotors.max_thrust_n");
  EXPECT_NE(r.failure->message.find("cannot fly"), std::string::npos) << r.failure->message;
}

// The hand-written incline_cliff plan refined on its map by `robot` with `s`: it stops at
// the climb (segment 0), which a contact limit makes impossible.
RefineFailure ClimbFailure(const robot::Robot& robot, const OcpSettings& s) {
  const testing::ScenarioMap m("incline_cliff", robot);
  const formats::Plan plan = formats::ReadPlanFile(std::string(CAPSULE_SOURCE_DIR) + "/tests/ocp/plans/incline_cliff.json");
  const RefineResult r = RefinePlan(robot, plan, {&m.field, &m.ground}, s);
  EXPECT_TRUE(r.failure.has_value());
  if (!r.failure) return {};
  EXPECT_EQ(r.failure->segment, 0);
  EXPECT_TRUE(r.failure->t_s.has_value());
  std::printf("%s\n", r.failure->message.c_str());
  return *r.failure;
}

// Holding still on the 10 degree incline takes a friction of tan(10 deg) = 0.18 of the
// normal force; with mu = 0.1 the climb is refused, naming the friction.
TEST(OcpRefine, TooLittleFrictionForTheInclineFailsNamingTheFriction) {
  robot::Robot robot = testing::DefaultRobot();
  robot.wheels.friction_coefficient = 0.1;
  const RefineFailure f = ClimbFailure(robot, SettingsFromRobot(robot));
  EXPECT_TRUE(f.limit == "wheel 1 friction" || f.limit == "wheel 2 friction") << f.limit;
  EXPECT_NE(f.message.find("binding limit: wheel"), std::string::npos) << f.message;
  EXPECT_NE(f.message.find("mu 0.10 allows"), std::string::npos) << f.message;
}

// A normal-force margin above what the incline leaves a standing wheel (M g cos(10 deg) / 2
// = 0.985 of its level-ground load) cannot be kept on it: refused, naming the normal force.
TEST(OcpRefine, ANormalForceMarginAboveTheSlopesLoadFailsNamingTheNormalForce) {
  const robot::Robot& robot = testing::DefaultRobot();
  OcpSettings s = SettingsFromRobot(robot);
  s.wheel_normal_force_margin = 0.99;
  const RefineFailure f = ClimbFailure(robot, s);
  EXPECT_TRUE(f.limit == "wheel 1 normal force" || f.limit == "wheel 2 normal force") << f.limit;
  EXPECT_NE(f.message.find(" s: the motion needs "), std::string::npos) << f.message;
  EXPECT_NE(f.message.find("; margin 8.74 N"), std::string::npos) << f.message;
}

// The message of the error that plan.json text raises, read and checked for refining
// ("" when it is accepted).
std::string PlanError(const std::string& text) {
  try {
    CheckRefinable(formats::PlanFromJsonText(text, "x.json"), "x.json");
  } catch (const formats::PlanFileError& e) {
    return e.what();
  } catch (const PlanInputError& e) {
    return e.what();
  }
  return "";
}

TEST(OcpRefine, BadPlanFilesSayWhatIsWrong) {
  EXPECT_THROW(formats::PlanFromJsonText("{", "x.json"), formats::PlanFileError);
  const std::string swim = PlanError(
      R"({"status":"solved","segments":[{"mode":"swim","energy_j":1,"duration_s":1,"length_m":1,"waypoints":[[0,0,0],[1,0,0]]}]})");
  EXPECT_NE(swim.find("'x.json': segment 0 'mode'"), std::string::npos) << swim;
  const std::string flat = PlanError(
      R"({"status":"solved","segments":[{"mode":"air","energy_j":1,"duration_s":1,"length_m":1,"waypoints":[[0,0]]}]})");
  EXPECT_NE(flat.find("waypoint 0"), std::string::npos) << flat;
  const std::string one = PlanError(
      R"({"status":"solved","segments":[{"mode":"air","energy_j":1,"duration_s":1,"length_m":1,"waypoints":[[0,0,1]]}]})");
  EXPECT_NE(one.find("'x.json' segment 0: 'waypoints' must hold at least two"), std::string::npos) << one;
  const std::string no_path = PlanError(R"({"status":"no_path","segments":[]})");
  EXPECT_NE(no_path.find("not 'solved'"), std::string::npos) << no_path;
  EXPECT_EQ(PlanError(
                R"({"status":"solved","segments":[{"mode":"air","energy_j":1,"duration_s":1,"length_m":1,"waypoints":[[0,0,1],[1,0,1]]}]})"),
            "");
}

}  // namespace
}  // namespace capsule::ocp
