// mission/sim_adapters.h: the ground model as the simulator's terrain on the shipped
// incline_cliff map, and trajectory.json setpoints as the follower's.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "capsule/maps/map_file.h"
#include "capsule/mission/sim_adapters.h"
#include "capsule/robot/robot_file.h"

namespace capsule::mission {
namespace {

// incline_cliff (docs/maps.md): z 0 for x < 3, 10 degree ramp to z 1.0 at x 8.671,
// platform to the cliff at x 11, low ground z 0 beyond; 0.05 m voxels.
TEST(MapTerrain, FollowsTheInclineCliffProfile) {
  const maps::LoadedMap map = maps::LoadMap(std::string(CAPSULE_SOURCE_DIR) + "/maps/scenarios/incline_cliff.bt");
  const maps::GroundModel ground(map.grid, maps::FromRobot(robot::LoadRobot("")));
  const MapTerrain terrain(ground);
  const double tan10 = std::tan(10 * M_PI / 180);
  EXPECT_NEAR(terrain.Height(1.0, 2.0), 0.0, 0.05);
  EXPECT_NEAR(terrain.Height(6.0, 2.0), 3 * tan10, 0.05);
  EXPECT_NEAR(terrain.Height(10.0, 2.0), 1.0, 0.05);
  EXPECT_NEAR(terrain.Height(13.0, 2.0), 0.0, 0.05);
  // Slope on the ramp, flat elsewhere (the footprint plane's gradient).
  EXPECT_NEAR(terrain.Gradient(6.0, 2.0)[0], tan10, 0.02);
  EXPECT_NEAR(terrain.Gradient(6.0, 2.0)[1], 0.0, 0.02);
  EXPECT_NEAR(terrain.Gradient(1.0, 2.0)[0], 0.0, 0.02);
  // Outside the map: flat at z 0.
  EXPECT_EQ(terrain.Height(-50.0, -50.0), 0.0);
}

TEST(FollowerSetpoints, MapsEveryModeNameAndCopiesTheFields) {
  ocp::TrajectoryFile tf;
  const char* names[] = {"wheel", "transition", "takeoff", "air", "landing"};
  const control::TrajectoryMode modes[] = {control::TrajectoryMode::kWheel, control::TrajectoryMode::kTransition,
                                           control::TrajectoryMode::kTakeoff, control::TrajectoryMode::kAir,
                                           control::TrajectoryMode::kLanding};
  for (int i = 0; i < 5; ++i) {
    ocp::Setpoint s;
    s.t_s = 0.02 * i;
    s.mode = names[i];
    s.position_m = Eigen::Vector3d(i, 2 * i, 3 * i);
    s.velocity_mps = Eigen::Vector3d(0.5, 0, -0.1 * i);
    s.yaw_rad = 0.1 * i;
    s.forward_speed_mps = 0.3;
    s.yaw_rate_rad_s = -0.2;
    s.attitude_wxyz = Eigen::Vector4d(1, 0, 0, 0);
    s.thrust_n = 20 + i;
    s.body_rates_rad_s = Eigen::Vector3d(0.01, 0.02, 0.03);
    tf.setpoints.push_back(s);
    tf.setpoint_segment.push_back(i / 2);
  }
  const std::vector<control::TrajectorySetpoint> out = FollowerSetpoints(tf);
  ASSERT_EQ(out.size(), 5u);
  for (int i = 0; i < 5; ++i) {
    EXPECT_EQ(out[i].mode, modes[i]) << names[i];
    EXPECT_EQ(out[i].segment, i / 2);
    EXPECT_DOUBLE_EQ(out[i].t_s, 0.02 * i);
    EXPECT_DOUBLE_EQ(out[i].position_m[2], 3 * i);
    EXPECT_DOUBLE_EQ(out[i].velocity_mps[2], -0.1 * i);
    EXPECT_DOUBLE_EQ(out[i].yaw_rad, 0.1 * i);
    EXPECT_DOUBLE_EQ(out[i].forward_speed_mps, 0.3);
    EXPECT_DOUBLE_EQ(out[i].yaw_rate_rad_s, -0.2);
    EXPECT_DOUBLE_EQ(out[i].thrust_n, 20 + i);
    EXPECT_DOUBLE_EQ(out[i].body_rates_rad_s[2], 0.03);
  }
}

TEST(FollowerSetpoints, RejectsAnUnknownModeNamingIt) {
  ocp::TrajectoryFile tf;
  ocp::Setpoint s;
  s.mode = "hover";
  tf.setpoints.push_back(s);
  tf.setpoint_segment.push_back(0);
  try {
    FollowerSetpoints(tf);
    FAIL() << "no error";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("'hover'"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(TrajectoryModeFromName("Wheel").has_value());
}

}  // namespace
}  // namespace capsule::mission
