// The closed-loop simulator: the paper's scenarios run through, the power model
// reproduces the paper's table, and the log follows the documented CSV schema.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>

#include "capsule/control/scenarios.h"
#include "capsule/control/simulator.h"
#include "capsule/robot/robot_file.h"
#include "support/default_robot.h"

namespace capsule::control {

using formats::Mode;

namespace {

using test_support::DefaultRobot;

double MeanPower(const ScenarioResult& r, Mode mode) {
  const ModeTotals& t = r.totals[static_cast<int>(mode)];
  return t.time_s > 0 ? t.energy_j / t.time_s : 0;
}

TEST(Simulator, ReproducesThePapersPowerTableWithin3Percent) {
  const double p_wheel = MeanPower(RunScenario("circle", DefaultRobot()), Mode::kWheel);
  const double p_air = MeanPower(RunScenario("fly", DefaultRobot()), Mode::kAir);
  EXPECT_NEAR(p_wheel, 5.2, 0.03 * 5.2);
  EXPECT_NEAR(p_air, 480.6, 0.03 * 480.6);
  EXPECT_NEAR(1 - p_wheel / p_air, 0.989, 0.03 * 0.989);
}

TEST(Simulator, CircleFollowsTheCircle) {
  const ScenarioResult r = RunScenario("circle", DefaultRobot());
  ASSERT_EQ(r.metrics.size(), 2u);
  EXPECT_LT(r.metrics[0].second, 0.02);   // speed RMSE, m/s
  EXPECT_LT(r.metrics[1].second, 0.02);   // yaw-rate RMSE, rad/s
}

TEST(Simulator, CliffMissionRunsThroughEveryMode) {
  const ScenarioResult r = RunScenario("cliff", DefaultRobot());
  EXPECT_TRUE(r.completed);
  EXPECT_FALSE(r.crashed);
  for (int m = 0; m < formats::kOnboardModeCount; ++m) {
    EXPECT_GT(r.totals[m].time_s, 0.0) << formats::ToString(static_cast<Mode>(m));
  }
  bool lifted = false, landed = false;
  for (const auto& [t, what] : r.events) {
    lifted |= what == "lift-off";
    landed |= what.rfind("touch-down", 0) == 0;
  }
  EXPECT_TRUE(lifted);
  EXPECT_TRUE(landed);
  for (const auto& [k, v] : r.metrics) {
    if (k == "final_x_m") {
      EXPECT_GT(v, 8.5);  // landed beyond the cliff and rolled on
    }
    if (k == "air_position_rmse_m") {
      EXPECT_LT(v, 0.10);
    }
  }
}

robot::Robot NoisyRobot(double sensor_delay_s) {
  robot::Robot noisy = DefaultRobot();
  noisy.sim.gyro_noise_rad_s = 0.002;   // ICM20608 at 400 Hz
  noisy.sim.accel_noise_mps2 = 0.014;
  noisy.sim.gyro_bias_rad_s = 0.002;
  noisy.sim.sensor_delay_s = sensor_delay_s;
  return noisy;
}

TEST(Simulator, CliffMissionSurvivesSensorNoiseBiasAndDelay) {
  for (unsigned seed : {1u, 2u, 3u}) {
    const ScenarioResult r = RunScenario("cliff", NoisyRobot(0.0025), seed);
    std::string events;
    for (const auto& [t, what] : r.events) events += "\n  " + std::to_string(t) + " s: " + what;
    EXPECT_TRUE(r.completed) << "seed " << seed << events;
    EXPECT_FALSE(r.crashed) << "seed " << seed << events;
  }
}

// With 5 ms of sensor delay the wheel balance before the edge (wheel mode, about 11.5 s,
// x 5.5 m) needs more than the ground gives: friction above mu, then a wheel's normal
// force below zero. The simulator ends the run there (kWheelLifted) in all three seeds.
TEST(Simulator, CliffMissionWithFiveMillisecondsOfDelayNeedsAGroundThatPulls) {
  for (unsigned seed : {1u, 2u, 3u}) {
    const ScenarioResult r = RunScenario("cliff", NoisyRobot(0.005), seed);
    ASSERT_FALSE(r.events.empty());
    const auto& [t, what] = r.events.back();
    std::printf("seed %u: %.3f s: %s\n", seed, t, what.c_str());
    EXPECT_TRUE(r.crashed);
    EXPECT_EQ(what.rfind("crash: wheel ", 0), 0u) << what;
    EXPECT_NE(what.find(" lifted at "), std::string::npos) << what;
  }
}

// The simulator flies the aerial model's rotor drag (dynamics/aerial_model.h; c_rd 0.2 N s/m
// and c_rm 0.01 N m s/m, the size aerial_fit_test identifies): the controllers, which do not
// model it, still take the cliff mission through and track the air path as closely, and the
// drag shows in the flight.
TEST(Simulator, CliffMissionFliesWithRotorDrag) {
  robot::Robot dragged = DefaultRobot();
  dragged.rotors.rotor_drag_n_s_m = 0.2;
  dragged.rotors.rotor_drag_moment_n_s = 0.01;
  const ScenarioResult with = RunScenario("cliff", dragged);
  const ScenarioResult without = RunScenario("cliff", DefaultRobot());
  EXPECT_TRUE(with.completed);
  EXPECT_FALSE(with.crashed) << with.crash_reason;
  auto metric = [](const ScenarioResult& r, const std::string& key) {
    for (const auto& [k, v] : r.metrics) {
      if (k == key) return v;
    }
    ADD_FAILURE() << key << " missing";
    return 0.0;
  };
  const double rmse_with = metric(with, "air_position_rmse_m"), rmse_without = metric(without, "air_position_rmse_m");
  std::cout << "air position RMSE " << rmse_without << " m without rotor drag, " << rmse_with << " m with it\n";
  EXPECT_LT(rmse_with, 0.10);
  EXPECT_NE(rmse_with, rmse_without);
  EXPECT_GT(metric(with, "final_x_m"), 8.5);
}

TEST(Simulator, EnergyIsThePowerIntegral) {
  double integral = 0;
  const ScenarioResult r = RunScenario("hover", DefaultRobot(), 1, [&](const LogRow& row) {
    integral += row.power_w / DefaultRobot().sim.control_rate_hz;
  });
  double total = 0;
  for (const auto& t : r.totals) total += t.energy_j;
  EXPECT_NEAR(total, integral, 1e-6 * total);
}

// A control rate the loops cannot be stable at (robot check refuses it; set here in the
// value itself) diverges: the run is a crash with its reason, and its energy and time
// stay those of the physical part of the run.
TEST(Simulator, DivergenceIsACrashWithItsReason) {
  robot::Robot coarse = DefaultRobot();
  coarse.sim.control_rate_hz = 10;
  const ScenarioResult r = RunScenario("fly", coarse);
  EXPECT_TRUE(r.crashed);
  EXPECT_NE(r.crash_reason.find("diverged"), std::string::npos) << r.crash_reason;
  EXPECT_NE(r.crash_reason.find("control rate 10 Hz"), std::string::npos) << r.crash_reason;
  for (const auto& t : r.totals) {
    EXPECT_TRUE(std::isfinite(t.energy_j));
    EXPECT_TRUE(std::isfinite(t.time_s));
  }
}

// The diverged run's tracking figures are undefined, and say why; a run at the robot
// file's rate has defined ones.
TEST(Simulator, ADivergedRunHasNoTrackingFigures) {
  robot::Robot coarse = DefaultRobot();
  coarse.sim.control_rate_hz = 10;
  const ScenarioResult r = RunScenario("fly", coarse);
  ASSERT_TRUE(r.crashed);
  EXPECT_EQ(r.metrics_undefined_reason.rfind("the run diverged", 0), 0u) << r.metrics_undefined_reason;
  EXPECT_NE(r.metrics_undefined_reason.find(r.crash_reason), std::string::npos) << r.metrics_undefined_reason;
  const ScenarioResult fine = RunScenario("fly", DefaultRobot());
  EXPECT_EQ(fine.metrics_undefined_reason, "");
  for (const auto& [key, value] : fine.metrics) EXPECT_TRUE(std::isfinite(value)) << key;
}

TEST(Simulator, LogFollowsTheCsvSchema) {
  const std::string path = ::testing::TempDir() + "/capsule_sim_log.csv";
  {
    CsvLogWriter writer(path);
    RunScenario("hover", DefaultRobot(), 1, [&](const LogRow& row) { writer.Write(row); });
    writer.Commit();
  }
  std::ifstream in(path);
  std::string header;
  std::getline(in, header);
  EXPECT_EQ(header, CsvLogHeader());
  // The documented schema lists the same columns in the same order.
  std::ifstream doc(std::string(CAPSULE_SOURCE_DIR) + "/docs/formats.md");
  std::stringstream text;
  text << doc.rdbuf();
  std::stringstream cols(header);
  size_t last = 0;
  for (std::string col; std::getline(cols, col, ',');) {
    const size_t at = text.str().find("`" + col + "`", last);
    EXPECT_NE(at, std::string::npos) << col << " is not documented (in order) in docs/formats.md";
    if (at != std::string::npos) last = at;
  }
  std::string line;
  int rows = 0, columns = 0;
  while (std::getline(in, line)) {
    ++rows;
    columns = 1 + static_cast<int>(std::count(line.begin(), line.end(), ','));
  }
  EXPECT_EQ(rows, 4000);  // 10 s at 400 Hz
  EXPECT_EQ(columns, 1 + static_cast<int>(std::count(header.begin(), header.end(), ',')));
  std::remove(path.c_str());
}

TEST(Simulator, SensorNoiseIsSeededAndShowsInTheLog) {
  robot::Robot noisy = DefaultRobot();
  noisy.sim.gyro_noise_rad_s = 0.002;
  noisy.sim.accel_noise_mps2 = 0.014;
  // The truth to the controllers: with the estimator in the loop the motion capture's
  // noise moves the hovering robot too, and the gyro would read that as well.
  noisy.sim.estimator_in_loop = 0;
  std::vector<double> a, b;
  RunScenario("hover", noisy, 7, [&](const LogRow& row) { a.push_back(row.gyro_B[0]); });
  RunScenario("hover", noisy, 7, [&](const LogRow& row) { b.push_back(row.gyro_B[0]); });
  EXPECT_EQ(a, b);
  double sum2 = 0;
  for (double g : a) sum2 += g * g;
  EXPECT_NEAR(std::sqrt(sum2 / a.size()), 0.002, 0.0005);
}

TEST(Simulator, AttitudeModeWithoutItsAttitudeIsAnError) {
  const ProfileTerrain ground = FlatTerrain();
  InitialState init;
  init.mode = Mode::kAir;
  init.p_WB = Vec3<double>(0, 0, 2);
  Simulator sim(DefaultRobot(), ground, init);
  Reference ref;
  ref.locomotion = Locomotion::kAir;
  ref.air.attitude_mode = true;
  EXPECT_THROW(sim.Step(ref), std::invalid_argument);
}

TEST(Simulator, AnInitialAttitudeThatIsNoRotationIsAnError) {
  const ProfileTerrain ground = FlatTerrain();
  InitialState init;
  init.mode = Mode::kAir;
  init.p_WB = Vec3<double>(0, 0, 2);
  init.q_WB = Vec4<double>::Zero();
  EXPECT_THROW(Simulator rejected(DefaultRobot(), ground, init), std::invalid_argument);
  // A quaternion of any other size is normalised: the run starts at its rotation.
  init.q_WB = 3 * dynamics::QuaternionFromYawPitchRoll(0.4, 0.2, -0.3);
  const Simulator sim(DefaultRobot(), ground, init);
  EXPECT_LT((sim.Attitude_WB() - *init.q_WB / 3).norm(), 1e-12);
}

TEST(Simulator, UnknownScenarioIsAnError) {
  EXPECT_THROW(RunScenario("loop-the-loop", DefaultRobot()), std::invalid_argument);
}

}  // namespace
}  // namespace capsule::control
