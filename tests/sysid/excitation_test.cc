// The identification flight of capsule excite (sysid/excitation.h): the file reads back,
// every setpoint keeps the robot's limits and the box, the channels are orthogonal, the
// project's simulator flies it, and bad requests are refused with their reason.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <set>
#include <string>

#include "capsule/control/terrain.h"
#include "capsule/control/trajectory_follower.h"
#include "capsule/formats/trajectory.h"
#include "capsule/robot/robot_file.h"
#include "capsule/sysid/excitation.h"
#include "support/error_text.h"

namespace capsule::sysid {
namespace {

const std::string kQuad = std::string(CAPSULE_SOURCE_DIR) + "/robot/examples/quad_f450.yaml";

ExcitationOptions Options() {
  ExcitationOptions o;
  o.box = ParseExcitationBox("2:8,4:10,0:3");
  o.sweep_duration_s = 40;
  return o;
}

// Every flight setpoint within the limits, independently of ExcitationLimitsOf for the
// tilt, the body rates and the box; the rest through it.
void ExpectWithinLimits(const robot::Robot& robot, const ExcitationDesign& d, const ExcitationBox& box) {
  const double deg = M_PI / 180;
  int flight = 0;
  for (const formats::Setpoint& sp : d.trajectory.setpoints) {
    for (int i = 0; i < 3; ++i) {
      ASSERT_GE(sp.p_WA[i], box.lo[i]) << "t = " << sp.t_s;
      ASSERT_LE(sp.p_WA[i], box.hi[i]) << "t = " << sp.t_s;
    }
    if (!formats::IsFlight(sp.mode)) continue;
    ++flight;
    const Eigen::Quaterniond q(sp.q_WB[0], sp.q_WB[1], sp.q_WB[2], sp.q_WB[3]);
    const double tilt = std::acos(q.normalized().toRotationMatrix()(2, 2));
    ASSERT_LE(tilt, robot.control.aerial.max_tilt_deg * deg) << "t = " << sp.t_s;
    ASSERT_LE(sp.w_WB_B.norm(), robot.control.aerial.max_rate_rad_s) << "t = " << sp.t_s;
    ASSERT_GT(sp.thrust_n, 0);
  }
  EXPECT_GT(flight, 1000);
  ASSERT_FALSE(d.limits.empty());
  for (const ExcitationLimit& l : ExcitationLimitsOf(robot, d.trajectory, box)) {
    EXPECT_LE(l.value, l.limit) << l.name << " at t = " << l.t_s;
    if (l.limit > 0) {
      EXPECT_LE(l.value, 0.85 * l.limit + 1e-9) << l.name;
    }
  }
}

void ExpectOrthogonalChannels(const ExcitationDesign& d) {
  std::set<long> harmonics;
  for (const ExcitationChannel& c : d.channels) {
    EXPECT_FALSE(c.parameters.empty()) << c.name;
    EXPECT_GT(c.amplitude, 0) << c.name;
    for (double f : c.frequencies_hz) {
      const long k = std::lround(f * d.period_s);
      EXPECT_NEAR(f * d.period_s, k, 1e-9);
      EXPECT_TRUE(harmonics.insert(k).second) << "harmonic " << k << " twice";
    }
  }
}

TEST(Excitation, BicopterFlightReadsBackAndKeepsTheLimits) {
  const robot::Robot robot = robot::LoadRobot("");
  const ExcitationDesign d = DesignExcitation(robot, Options());
  ASSERT_EQ(d.channels.size(), 4u);
  EXPECT_GT(d.wheel_step_speed_mps, 0.1);
  // Through the writer and the reader (its sequence checks included).
  const formats::Trajectory back =
      formats::TrajectoryFromJsonText(formats::TrajectoryToJsonText(d.trajectory), "excite.json");
  ASSERT_EQ(back.setpoints.size(), d.trajectory.setpoints.size());
  ASSERT_EQ(back.segments.size(), 5u);
  EXPECT_EQ(back.segments[1].mode, formats::Mode::kTakeoff);
  EXPECT_EQ(back.segments[2].mode, formats::Mode::kAir);
  EXPECT_NEAR(back.segments[2].duration_s, 40, 0.02);
  ExpectWithinLimits(robot, d, Options().box);
  ExpectOrthogonalChannels(d);
  // The sweeps use the excitation they were given: the tilt reaches a third of its limit.
  for (const ExcitationLimit& l : d.limits) {
    if (l.name == "tilt_rad") {
      EXPECT_GT(l.value, robot.control.aerial.max_tilt_deg * M_PI / 180 / 3);
    }
  }
}

TEST(Excitation, QuadrotorFlightKeepsTheLimitsWithoutWheelSteps) {
  const robot::Robot robot = robot::LoadRobot(kQuad);
  const ExcitationDesign d = DesignExcitation(robot, Options());
  EXPECT_EQ(d.wheel_step_speed_mps, 0);
  ExpectWithinLimits(robot, d, Options().box);
  ExpectOrthogonalChannels(d);
  bool noted = false;
  for (const std::string& n : d.notes) noted |= n.find("geometry.rotor_height_m") != std::string::npos;
  EXPECT_TRUE(noted);
}

TEST(Excitation, OnlyTheChannelsOfTheUnknownParameters) {
  ExcitationOptions o = Options();
  o.unknown = {"body.inertia_kg_m2[2]"};
  const ExcitationDesign d = DesignExcitation(robot::LoadRobot(""), o);
  ASSERT_EQ(d.channels.size(), 1u);
  EXPECT_EQ(d.channels[0].name, "yaw");
  EXPECT_EQ(d.wheel_step_speed_mps, 0);
  EXPECT_NE(ExcitingPart("body.inertia_kg_m2[2]").find("yaw sweep"), std::string::npos);
  EXPECT_NE(ExcitingPart("wheels.rolling_resistance").find("wheel speed steps"), std::string::npos);
  EXPECT_EQ(ExcitingPart("rotors.thrust_voltage_exponent"), "");
}

// Flown by the onboard controllers in the project's simulator on flat ground: no crash,
// the clock reaches the end, and the position is tracked within 0.1 m RMS in the air and
// 0.05 m on the wheels.
TEST(Excitation, TheSimulatorFliesItWithinTheStatedTrackingError) {
  const robot::Robot robot = robot::LoadRobot("");
  const ExcitationDesign d = DesignExcitation(robot, Options());
  const control::ProfileTerrain flat = control::FlatTerrain(0.0);
  const control::TrajectoryRun run = control::FlyTrajectory(robot, flat, d.trajectory.setpoints,
                                                            static_cast<int>(d.trajectory.segments.size()), 1);
  ASSERT_FALSE(run.crashed) << run.crash_reason;
  ASSERT_TRUE(run.completed);
  std::printf("excitation flight: air position RMSE %.4f m, wheel %.4f m, %.1f s\n", run.air_position_rmse_m,
              run.wheel_position_rmse_m, run.duration_s);
  EXPECT_LT(run.air_position_rmse_m, 0.1);
  EXPECT_LT(run.wheel_position_rmse_m, 0.05);
}

TEST(Excitation, BadRequestsSayWhatIsNeeded) {
  const robot::Robot robot = robot::LoadRobot("");
  // The ExcitationError of designing with `options` ("" when none).
  auto error_of = [&robot](const ExcitationOptions& options) {
    return test_support::ErrorText<ExcitationError>([&] { DesignExcitation(robot, options); });
  };
  ExcitationOptions o = Options();
  o.box = ParseExcitationBox("0:0.6,0:4,0:3");
  const std::string small_box = error_of(o);
  EXPECT_NE(small_box.find("--box too small: x span 0.60 m"), std::string::npos) << small_box;
  o = Options();
  o.box = ParseExcitationBox("0:4,0:4,0:0.8");
  EXPECT_THROW(DesignExcitation(robot, o), ExcitationError);
  o = Options();
  o.sweep_duration_s = 5;
  const std::string short_sweep = error_of(o);
  EXPECT_NE(short_sweep.find("too short: the sweeps need at least"), std::string::npos) << short_sweep;
  o = Options();
  o.unknown = {"body.mass"};
  EXPECT_THROW(DesignExcitation(robot, o), ExcitationError);
  EXPECT_THROW(ParseExcitationBox("0:4,0:4"), ExcitationError);
  EXPECT_THROW(ParseExcitationBox("0:4,4:0,0:3"), ExcitationError);
  EXPECT_THROW(ParseExcitationBox("0:4,0:x,0:3"), ExcitationError);
  EXPECT_THROW(ParseExcitationBox("0:4,0:4,0:3,0:1"), ExcitationError);
}

}  // namespace
}  // namespace capsule::sysid
