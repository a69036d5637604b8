// A flight whose robot stands blocked short of its trajectory's end has not flown its
// mission (formats/arrival.h). The blocked case, cheaply: a small generated map (0.1 m
// voxels, flat ground z = 0, 5 x 2 m) with a wall 0.4 m thick and 0.3 m high across the
// whole width at x 2.0..2.4, and a straight wheel trajectory through it, (1, 1) ->
// (3.5, 1) at 0.5 m/s, as a refined path that cuts a corner would run. In the closed loop
// (MapTerrain, the mission's) the robot stops at the wall's face; the balance loop then
// leans ever harder against it until a wheel lifts, which the simulator reports as a
// crash (control/simulator.h). Either way the run is not a success: the arrival check
// says the robot ended 1.6 m short, and `capsule simulate --trajectory` exits 1 with
// reached_end false. The same trajectory on the map without the wall ends at its end
// (exit 0), so the check does not refuse a flight that arrives.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "capsule/control/trajectory_follower.h"
#include "capsule/formats/arrival.h"
#include "capsule/formats/trajectory.h"
#include "capsule/maps/ground_rules.h"
#include "capsule/maps/map_file.h"
#include "capsule/maps/map_models.h"
#include "capsule/maps/voxel_grid.h"
#include "capsule/mission/sim_adapters.h"
#include "support/default_robot.h"
#include "support/test_text.h"

namespace capsule {
namespace {

namespace fs = std::filesystem;

constexpr double kResolutionM = 0.1;
constexpr double kWallX0M = 2.0, kWallX1M = 2.4, kWallHeightM = 0.3;
constexpr double kStartXM = 1.0, kEndXM = 3.5, kYM = 1.0;
constexpr double kSpeedMps = 0.5, kAccelMps2 = 0.5, kRateHz = 50;

int Cells(double m) { return static_cast<int>(std::lround(m / kResolutionM)); }

maps::VoxelGrid WallMap(bool wall) {
  const int nx = Cells(5.0), ny = Cells(2.0), k_floor = Cells(-0.3), nz = Cells(2.0) - k_floor;
  const int ground_top = -k_floor;
  maps::VoxelGrid g(kResolutionM, {0, 0, k_floor}, {nx, ny, nz});
  g.FillBox({0, 0, 0}, {nx, ny, ground_top}, maps::Voxel::kOccupied);
  g.FillBox({0, 0, ground_top}, {nx, ny, nz}, maps::Voxel::kFree);
  if (wall) {
    g.FillBox({Cells(kWallX0M), 0, ground_top}, {Cells(kWallX1M), ny, ground_top + Cells(kWallHeightM)},
              maps::Voxel::kOccupied);
  }
  return g;
}

// One wheel segment along +x at y = kYM: accelerate, cruise, brake (trapezoid).
formats::Trajectory StraightWheelRun(const robot::Robot& robot) {
  const double length = kEndXM - kStartXM, t_ramp = kSpeedMps / kAccelMps2;
  const double t_cruise = (length - kSpeedMps * t_ramp) / kSpeedMps, t_end = 2 * t_ramp + t_cruise;
  formats::Trajectory tf;
  tf.robot = robot.name;
  tf.status = "solved";
  tf.rate_hz = kRateHz;
  tf.duration_s = t_end;
  formats::TrajectorySegment seg;
  seg.mode = formats::Mode::kWheel;
  seg.duration_s = t_end;
  tf.segments.push_back(seg);
  const int n = static_cast<int>(std::lround(t_end * kRateHz));
  for (int k = 0; k <= n; ++k) {
    const double t = k / kRateHz;
    double s, v;
    if (t < t_ramp) {
      v = kAccelMps2 * t, s = 0.5 * kAccelMps2 * t * t;
    } else if (t < t_ramp + t_cruise) {
      v = kSpeedMps, s = 0.5 * kSpeedMps * t_ramp + kSpeedMps * (t - t_ramp);
    } else {
      const double tb = std::min(t - t_ramp - t_cruise, t_ramp);
      v = kSpeedMps - kAccelMps2 * tb, s = 0.5 * kSpeedMps * t_ramp + kSpeedMps * t_cruise + kSpeedMps * tb - 0.5 * kAccelMps2 * tb * tb;
    }
    formats::Setpoint sp;
    sp.t_s = t;
    sp.mode = formats::Mode::kWheel;
    sp.p_WA = {kStartXM + s, kYM, robot.geometry.wheel_radius_m};
    sp.v_W = {v, 0, 0};
    sp.forward_speed_mps = v;
    tf.setpoints.push_back(sp);
  }
  tf.mode_switches.push_back({0.0, formats::Mode::kWheel});
  return tf;
}

struct Case {
  fs::path dir, map, trajectory;
};

Case Write(const std::string& name, bool wall) {
  Case c;
  c.dir = fs::path(CAPSULE_BINARY_DIR) / "tests" / "mission" / ("arrival_" + name);
  fs::create_directories(c.dir);
  c.map = c.dir / "map.bt";
  c.trajectory = c.dir / "trajectory.json";
  maps::WriteMapBt(WallMap(wall), c.map.string());
  formats::Trajectory tf = StraightWheelRun(test_support::DefaultRobot());
  tf.map = c.map.string();
  formats::WriteTrajectoryFile(tf, c.trajectory.string());
  return c;
}

using test_support::ReadText;

// Runs capsule simulate --trajectory on the case; returns the exit code.
int Simulate(const Case& c, bool json) {
  const std::string cmd = std::string(CAPSULE_BINARY_DIR) + "/capsule simulate --trajectory " + c.trajectory.string() +
                          " --map " + c.map.string() + (json ? " --json" : "") + " > " + (c.dir / "out.txt").string() +
                          " 2> " + (c.dir / "err.txt").string();
  const int rc = std::system(cmd.c_str());
  EXPECT_TRUE(WIFEXITED(rc)) << cmd;
  return WEXITSTATUS(rc);
}

TEST(Arrival, ClosedLoopBlockedByTheWallEndsShortOfTheEnd) {
  const robot::Robot& robot = test_support::DefaultRobot();
  const maps::MapModels models = maps::BuildMapModels(WallMap(true), maps::FromRobot(robot),
                                                      maps::MapModelOptions::GroundOnly());
  const mission::MapTerrain terrain(models.ground);
  const formats::Trajectory tf = StraightWheelRun(robot);
  const control::TrajectoryRun run = control::FlyTrajectory(robot, terrain, tf.setpoints, 1, 1);
  const formats::Arrival a = formats::ArrivalOf(run.final_p_WA, tf.setpoints.back().p_WA,
                                                formats::ArrivalToleranceM(kResolutionM));
  std::printf("blocked: completed %d crashed %d (%s), %s\n", run.completed, run.crashed, run.crash_reason.c_str(),
              a.Text().c_str());
  EXPECT_FALSE(run.completed && !run.crashed && a.reached) << "a blocked run is not a success";
  EXPECT_FALSE(a.reached);
  EXPECT_LT(run.final_p_WA.x(), kWallX0M) << "held at the wall's face";
  EXPECT_GT(a.distance_m, kEndXM - kWallX0M);
  EXPECT_DOUBLE_EQ(a.tolerance_m, formats::kArrivalMinM);
}

TEST(Arrival, SimulateOfTheBlockedRunExitsOne) {
  const Case c = Write("wall", true);
  EXPECT_EQ(Simulate(c, false), 1);
  EXPECT_FALSE(ReadText(c.dir / "err.txt").empty()) << "the failure is said";
  EXPECT_EQ(Simulate(c, true), 1);
  const nlohmann::json j = nlohmann::json::parse(ReadText(c.dir / "out.txt"));
  EXPECT_FALSE(j["reached_end"].get<bool>());
  EXPECT_GT(j["distance_to_end_m"].get<double>(), kEndXM - kWallX0M);
  EXPECT_LT(j["end_m"][0].get<double>(), kWallX0M);
}

TEST(Arrival, SimulateWithoutTheWallEndsAtTheEnd) {
  const Case c = Write("open", false);
  EXPECT_EQ(Simulate(c, true), 0) << ReadText(c.dir / "err.txt");
  const nlohmann::json j = nlohmann::json::parse(ReadText(c.dir / "out.txt"));
  EXPECT_TRUE(j["reached_end"].get<bool>());
  EXPECT_LT(j["distance_to_end_m"].get<double>(), formats::kArrivalMinM);
  std::printf("open: %.3f m from the end\n", j["distance_to_end_m"].get<double>());
}

}  // namespace
}  // namespace capsule
