// A PX4-like quadrotor hop (px4_like_log.h: the land detector at 1 Hz, 8 outputs with the
// rotors on 4 of them, spool-up and touch-down on the ground) fitted as a user would: the
// ULog read as PX4 wrote it, the robot file naming the rotors' outputs, no hand trimming.
#include <gtest/gtest.h>

#include <iostream>

#include "capsule/sysid/aerial_fit.h"
#include "capsule/sysid/csv_column_map.h"
#include "capsule/sysid/flight_csv.h"
#include "capsule/sysid/px4_log_series.h"
#include "capsule/sysid/ulog.h"
#include "fit_check.h"
#include "px4_like_log.h"

namespace capsule::sysid {
namespace {

TEST(Px4LikeLog, FitsAHopWithoutTrimmingAndLeavesTheGroundOut) {
  const robot::Robot truth = testing::WithVtolOutputs(testing::QuadTruth());
  const robot::Robot prior = testing::WithVtolOutputs(testing::QuadPrior());
  const testing::HopRecord hop = testing::FlyHop(truth, {});
  const std::vector<std::uint8_t> bytes = testing::Px4LikeUlog(hop, truth);
  const LogSeries log = LogSeriesFromUlog(ParseUlog(bytes.data(), bytes.size(), "hop.ulg"));
  const AerialFitResult fit = FitAerial(log, prior);
  ASSERT_EQ(fit.status, FitStatus::kConverged) << fit.summary;
  // The log's rates bias the lag's shape (the 100 Hz outputs interpolated, the 200 Hz IMU
  // averaged): tau_m and k come out a few % off, outside their sigmas, the thrust and the
  // inertia hold.
  testing::PrintAgainstTruth(fit, truth);
  testing::ExpectWithin(fit, truth, "rotors.max_thrust_n", 0.02);
  for (int a = 0; a < 3; ++a) testing::ExpectWithin(fit, truth, "body.inertia_kg_m2[" + std::to_string(a) + "]", 0.05);
  // Every sample fitted as air was off the ground, and the ground phases are not air:
  // the true flight (lift-off to touch-down) is found but for the margins.
  double airborne_s = 0.0, lift_off_s = -1.0, touch_down_s = -1.0;
  for (std::size_t k = 0; k < hop.on_ground.size(); ++k) {
    airborne_s += hop.on_ground[k] ? 0.0 : 1.0 / 400.0;
    if (!hop.on_ground[k] && lift_off_s < 0) lift_off_s = hop.t_s[k];
    if (!hop.on_ground[k]) touch_down_s = hop.t_s[k];
  }
  std::cout << "lift-off " << lift_off_s << " s, touch-down " << touch_down_s << " s\n";
  const FlightPhases& ph = fit.phases;
  std::cout << "truly airborne " << airborne_s << " s; " << ph.Summary() << "\n";
  for (std::size_t k = 0; k < ph.phase.size(); ++k) {
    if (ph.phase[k] != FlightPhase::kAir) continue;
    const std::size_t i = static_cast<std::size_t>(std::lround(fit.phase_t_s[k] * 400.0));
    ASSERT_FALSE(hop.on_ground[std::min(i, hop.on_ground.size() - 1)]) << "air at " << fit.phase_t_s[k] << " s";
  }
  EXPECT_GT(ph.seconds[static_cast<int>(FlightPhase::kAir)], airborne_s - 1.5);
  // Spool-up (1.5 s) and spool-down (1 s) under thrust on the ground are contact.
  EXPECT_GT(ph.seconds[static_cast<int>(FlightPhase::kContact)], 2.0);
  EXPECT_NE(fit.summary.find("outputs 0, 1, 2, 3 vary but are no rotor"), std::string::npos) << fit.summary;
}

// The same hop as another tool's CSV (px4_like_log.h, OtherToolCsv: us timestamps, deg/s
// FRD gyro, FRD accelerations, the NED quaternion, PWM u0..u3, no mode) read through the
// shipped mapping fits like the ULog: the same parameters identifiable, and each one's two
// 1-sigma intervals overlap (the data are the same; what differs is the sampling: the CSV
// holds the 100 Hz attitude and outputs on its 200 Hz rows where the ULog has them at
// 100 Hz, which moves the delays and, through the delay/lag ridge, tau_m most).
TEST(Px4LikeLog, AnotherToolsCsvReadThroughTheMappingFitsLikeTheUlog) {
  const robot::Robot truth = testing::WithVtolOutputs(testing::QuadTruth());
  const robot::Robot prior = testing::WithVtolOutputs(testing::QuadPrior());
  const testing::HopRecord hop = testing::FlyHop(truth, {});
  const std::vector<std::uint8_t> bytes = testing::Px4LikeUlog(hop, truth);
  const AerialFitResult ulog_fit = FitAerial(LogSeriesFromUlog(ParseUlog(bytes.data(), bytes.size(), "hop.ulg")), prior);
  ASSERT_EQ(ulog_fit.status, FitStatus::kConverged) << ulog_fit.summary;

  const CsvColumnMap map =
      LoadCsvColumnMap(std::string(CAPSULE_SOURCE_DIR) + "/sysid/examples/other_tool_columns.yaml");
  const FlightCsv csv = ParseFlightCsv(testing::OtherToolCsv(hop, truth), "hop.csv", &map);
  EXPECT_TRUE(csv.warnings.empty());
  EXPECT_EQ(csv.series.motor_unit, robot::MotorCommandUnit::kPwmUs);
  ASSERT_EQ(csv.series.motor_cmd.dims(), 4);
  EXPECT_NEAR(csv.series.gyro_rad_s.MeanRateHz(), 200.0, 0.1);
  // The CSV has the four rotors' columns only: the airframe's outputs index them.
  robot::Robot csv_prior = prior;
  csv_prior.airframe.motor_outputs = {0, 1, 2, 3};
  const AerialFitResult csv_fit = FitAerial(csv.series, csv_prior);
  ASSERT_EQ(csv_fit.status, FitStatus::kConverged) << csv_fit.summary;
  std::cout << "CSV through the mapping:\n";
  testing::PrintAgainstTruth(csv_fit, truth);
  testing::ExpectWithin(csv_fit, truth, "rotors.max_thrust_n", 0.02);
  ASSERT_EQ(csv_fit.parameters.size(), ulog_fit.parameters.size());
  for (std::size_t i = 0; i < csv_fit.parameters.size(); ++i) {
    const FitParameter& c = csv_fit.parameters[i];
    const FitParameter& u = ulog_fit.parameters[i];
    ASSERT_EQ(c.key, u.key);
    EXPECT_EQ(c.identifiable, u.identifiable) << c.key;
    if (!c.identifiable || !u.identifiable) continue;
    std::cout << c.key << ": CSV " << c.estimate << " +- " << c.sigma << ", ULog " << u.estimate << " +- " << u.sigma
              << "\n";
    EXPECT_LE(std::abs(c.estimate - u.estimate), c.sigma + u.sigma) << c.key;
  }
}

}  // namespace
}  // namespace capsule::sysid
