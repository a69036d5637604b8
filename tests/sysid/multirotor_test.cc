// The generic multirotor model of the aerial fit: the rotor list of the robot file, its
// wrench against the bi-copter's (dynamics::RotorWrench_B), a fit of a quadrotor log
// simulated with known parameters, and the real F450 log of the shared data.
#include "capsule/sysid/multirotor.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <random>

#include "capsule/dynamics/aerial_model.h"
#include "capsule/robot/robot_file.h"
#include "capsule/sysid/aerial_fit.h"
#include "capsule/sysid/px4_log_series.h"
#include "capsule/sysid/ulog.h"
#include "fit_check.h"
#include "simulated_log.h"
#include "support/shared_data.h"

namespace capsule::sysid {
namespace {

using testing::Param;

TEST(Multirotor, BicopterLayoutGivesTheDynamicsModelsWrench) {
  robot::Robot r = robot::LoadRobot("");
  r.geometry.com_offset_x_m = 0.013;
  const Airframe frame = AirframeOf(r);
  ASSERT_EQ(frame.rotors.size(), 2u);
  const auto p = dynamics::AerialParamsFromRobot(r);
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> thrust(0, 25), tilt(-0.6, 0.6);
  for (int trial = 0; trial < 20; ++trial) {
    const dynamics::Vec2<double> F(thrust(rng), thrust(rng)), theta(tilt(rng), tilt(rng));
    dynamics::Vec3<double> f_ref, tau_ref;
    dynamics::RotorWrench_B(p, F, theta, &f_ref, &tau_ref);
    Eigen::Vector3d f, tau;
    MultirotorWrench_B(frame, Eigen::Vector2d(F), Eigen::Vector2d(theta), r.geometry.com_offset_x_m,
                       r.geometry.rotor_height_m, r.rotors.drag_torque_coeff_m, &f, &tau);
    EXPECT_LT((f - f_ref).norm(), 1e-12);
    EXPECT_LT((tau - tau_ref).norm(), 1e-12);
  }
}

// The rotor drag the simulator and the optimizer fly (dynamics::RotorDragWrench_B) is the
// fit's (RotorDragWrench_B of the bi-copter layout), tilted rotors and COM offset included.
TEST(Multirotor, BicopterRotorDragIsTheDynamicsModels) {
  robot::Robot r = robot::LoadRobot("");
  r.geometry.com_offset_x_m = 0.013;
  r.rotors.rotor_drag_n_s_m = 0.2;
  r.rotors.rotor_drag_moment_n_s = 0.01;
  const Airframe frame = AirframeOf(r);
  const auto p = dynamics::AerialParamsFromRobot(r);
  RotorDragParams drag;
  drag.max_thrust_n = r.rotors.max_thrust_n;
  drag.com_offset_x_m = r.geometry.com_offset_x_m;
  drag.rotor_height_m = r.geometry.rotor_height_m;
  drag.drag_n_s_m = r.rotors.rotor_drag_n_s_m;
  drag.moment_n_s = r.rotors.rotor_drag_moment_n_s;
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> thrust(0.1, 25), tilt(-0.6, 0.6), speed(-3, 3);
  for (int trial = 0; trial < 20; ++trial) {
    const dynamics::Vec2<double> F(thrust(rng), thrust(rng)), theta(tilt(rng), tilt(rng));
    const dynamics::Vec3<double> v_B(speed(rng), speed(rng), speed(rng));
    dynamics::Vec3<double> f_ref, tau_ref;
    dynamics::RotorDragWrench_B(p, F, theta, v_B, &f_ref, &tau_ref);
    Eigen::Vector3d f, tau;
    RotorDragWrench_B(frame, Eigen::Vector2d(F), Eigen::Vector2d(theta), drag, v_B, &f, &tau);
    EXPECT_GT(f_ref.norm(), 0.01);
    EXPECT_LT((f - f_ref).norm(), 1e-12);
    EXPECT_LT((tau - tau_ref).norm(), 1e-12);
  }
}

TEST(Multirotor, QuadFileLoadsAndBadRotorsAreNamed) {
  const robot::Robot quad = testing::QuadPrior();
  ASSERT_EQ(quad.airframe.model, robot::AirframeModel::kMultirotor);
  const Airframe frame = AirframeOf(quad);
  ASSERT_EQ(frame.rotors.size(), 4u);
  EXPECT_FALSE(frame.tilting());
  // Equal thrusts: no torque (the spins cancel, the layout is symmetric).
  Eigen::Vector3d f, tau;
  MultirotorWrench_B(frame, Eigen::Vector4d::Constant(4.0), Eigen::Vector4d::Zero(), 0, 0.03, 0.016, &f, &tau);
  EXPECT_NEAR(f[2], 16.0, 1e-12);
  EXPECT_LT(tau.norm(), 1e-12);
  // More thrust on the CCW pair (1, 2) yaws clockwise seen from above (-z).
  MultirotorWrench_B(frame, Eigen::Vector4d(5, 5, 4, 4), Eigen::Vector4d::Zero(), 0, 0.03, 0.016, &f, &tau);
  EXPECT_NEAR(tau[2], -2 * 0.016, 1e-12);
  // Round trip through the writer.
  const robot::Robot back = robot::ParseRobotYaml(robot::EmitRobotYaml(quad), "emitted");
  ASSERT_EQ(back.airframe.rotors.size(), 4u);
  EXPECT_EQ(back.airframe.rotors[2].position_m, quad.airframe.rotors[2].position_m);
  EXPECT_EQ(back.airframe.rotors[3].spin, -1);
  // Errors name the rotor and the key.
  auto expect_error = [&](const std::string& assignment, const std::string& words) {
    robot::Robot r = quad;
    try {
      robot::ApplyOverride(r, assignment);
      robot::Validate(r, "test");
      FAIL() << assignment << " was accepted";
    } catch (const robot::RobotFileError& e) {
      EXPECT_NE(std::string(e.what()).find(words), std::string::npos) << e.what();
    }
  };
  expect_error("airframe.rotors=[{position_m: [0, 0, 0], axis: [0, 0, 1], spin: 2}]", "airframe.rotors[0].spin");
  expect_error("airframe.rotors=[{position_m: [0, 0, 0], axis: [0, 1, 1], spin: 1}]", "airframe.rotors[0].axis");
  expect_error("airframe.rotors=[{position_m: [0, 0, 0], axis: [0, 0, 1], spin: 1, tilt_axis: [0, 1, 0]}]",
               "airframe.rotors[0].servo");
  expect_error("airframe.rotors=[{position_m: [0, 0, 0], spin: 1}]", "needs position_m, axis and spin");
  expect_error("airframe.rotors=[]", "needs its rotors listed");
  expect_error("airframe.model=bicopter", "listed, but airframe.model is bicopter");
}

TEST(Multirotor, TiltingRotorTurnsItsThrust) {
  RotorLayout r;
  r.tilt_axis = Eigen::Vector3d::UnitY();
  r.servo = 0;
  const Eigen::Vector3d t = ThrustDirection(r, 0.3);
  EXPECT_NEAR(t[0], std::sin(0.3), 1e-12);
  EXPECT_NEAR(t[2], std::cos(0.3), 1e-12);
  r.servo.reset();  // fixed: the angle is ignored
  EXPECT_NEAR(ThrustDirection(r, 0.3)[2], 1.0, 1e-12);
}

// A quadrotor log from the generic model with known parameters.
TEST(Multirotor, FitsASimulatedQuadrotorLog) {
  const robot::Robot prior = testing::QuadPrior();
  const robot::Robot truth = testing::QuadTruth();
  testing::SimOptions o;
  o.duration_s = 30.0;
  const LogSeries log = testing::SimulateMultirotor(truth, o);
  const AerialFitResult fit = FitAerial(log, prior);
  ASSERT_EQ(fit.status, FitStatus::kConverged) << fit.summary;
  EXPECT_EQ(fit.model, "multirotor (4 rotors)");
  testing::ExpectTruthInside3Sigma(fit, truth);
  EXPECT_NEAR(fit.gyro_delay_s, 1 / 400.0, 1e-9);
  EXPECT_NEAR(fit.accel_delay_s, 1 / 400.0, 1e-9);
  testing::ExpectWithin(fit, truth, "rotors.max_thrust_n", 0.02);
  for (int a = 0; a < 3; ++a) testing::ExpectWithin(fit, truth, "body.inertia_kg_m2[" + std::to_string(a) + "]", 0.05);
  EXPECT_NEAR(Param(fit, "geometry.com_offset_x_m").estimate, 0.01, 0.002);
  // Vertical rotors: their height above the COM makes no torque, so it is not a number.
  EXPECT_FALSE(Param(fit, "geometry.rotor_height_m").identifiable);
  // The fitted model predicts a held-out log better than the prior.
  testing::SimOptions other;
  other.seed = 11;
  other.duration_s = 15.0;
  testing::ExpectHeldOutPredictedBetter(testing::SimulateMultirotor(truth, other), prior, fit.fitted, 0.7);
}

// A quadrotor with rotor drag (multirotor.h: c_rd 0.2 N s/m and c_rm 0.01 N m s/m per rotor
// at full speed, about 0.5 N and 0.03 N m at 1 m/s near hover): with fit_rotor_drag the
// inertia comes out within 5 % and both rotor-drag coefficients within 10 %, every truth
// inside 3 sigma. The same log fitted without the rotor-drag terms is printed for
// comparison (the moment goes into the inertia).
TEST(Multirotor, FitsRotorDragOfASimulatedQuadrotor) {
  const robot::Robot prior = testing::QuadPrior();
  const robot::Robot truth = testing::WithRotorDrag(testing::QuadTruth());
  testing::SimOptions o;
  o.duration_s = 30.0;
  // The velocity sampled with the IMU, as the fit reads it: logged 2.5 ms early, the
  // flapping moment's error follows the acceleration and biases J_x, J_y by 0.25 % (4 sigma).
  o.navigation_with_imu = true;
  const LogSeries log = testing::SimulateMultirotor(truth, o);
  testing::ExpectRotorDragRecovered(log, prior, truth);
}

// The verdicts do not depend on the prior: the quadrotor log fitted from priors of 0.5 and
// 2 times the truth (F_max, c_q, J, tau_m, drag; k stays inside [0, 1] at the truth's)
// marks the same parameters identifiable as the fit from the truth, with estimates within
// 1 sigma of it.
TEST(Multirotor, PriorsFromHalfToTwiceTheTruthGiveTheSameVerdicts) {
  const robot::Robot truth = testing::QuadTruth();
  testing::SimOptions o;
  o.duration_s = 30.0;
  const LogSeries log = testing::SimulateMultirotor(truth, o);
  auto scaled = [&](double factor) {
    robot::Robot r = truth;
    r.rotors.max_thrust_n *= factor;
    r.rotors.drag_torque_coeff_m *= factor;
    for (double& j : r.body.inertia_kg_m2) j *= factor;
    r.rotors.time_constant_s *= factor;
    r.body.linear_drag_n_s_m *= factor;
    return r;
  };
  const AerialFitResult reference = FitAerial(log, truth);
  ASSERT_EQ(reference.status, FitStatus::kConverged) << reference.summary;
  std::cout << "prior = truth: " << reference.summary << "\n";
  for (double factor : {0.5, 2.0}) {
    const AerialFitResult fit = FitAerial(log, scaled(factor));
    ASSERT_EQ(fit.status, FitStatus::kConverged) << "prior x" << factor << ": " << fit.summary;
    std::cout << "prior x" << factor << ": " << fit.summary << "\n";
    ASSERT_EQ(fit.parameters.size(), reference.parameters.size());
    for (std::size_t i = 0; i < fit.parameters.size(); ++i) {
      const FitParameter& p = fit.parameters[i];
      const FitParameter& q = reference.parameters[i];
      std::cout << "prior x" << factor << " " << p.key << " estimate " << p.estimate << " sigma " << p.sigma
                << (p.identifiable ? "" : " (not identifiable)") << "; from the truth " << q.estimate << " sigma "
                << q.sigma << (q.identifiable ? "" : " (not identifiable)") << "\n";
      EXPECT_EQ(p.identifiable, q.identifiable) << "prior x" << factor << ": " << p.key;
      if (p.identifiable && q.identifiable) {
        EXPECT_LE(std::abs(p.estimate - q.estimate), q.sigma) << "prior x" << factor << ": " << p.key;
      }
    }
  }
}

// The robot file's airframe says which outputs are rotors and what their commands mean:
// a VTOL-like log of 8 PWM outputs with the rotors on outputs 4..7.
TEST(Multirotor, TheAirframeSelectsAndScalesTheRotorOutputs) {
  LogSeries log;
  log.source = "vtol.ulg";
  log.motor_unit = robot::MotorCommandUnit::kPwmUs;
  log.motor_cmd.t_s = {0.0, 0.01};
  log.motor_cmd.values.resize(2, 8);
  log.motor_cmd.values.row(0) << 900, 1500, 900, 900, 1100, 1500, 1900, 2000;
  log.motor_cmd.values.row(1) << 900, 1400, 900, 900, 1000, 1300, 1700, 1950;
  robot::Robot quad = testing::QuadPrior();
  quad.airframe.motor_outputs = {4, 5, 6, 7};
  quad.airframe.command_range = {1100, 1900};
  const Airframe frame = AirframeOf(quad);
  const TimeSeries u = RotorCommands(log, frame);
  ASSERT_EQ(u.dims(), 4);
  EXPECT_NEAR(u.values(0, 0), 0.0, 1e-12);
  EXPECT_NEAR(u.values(0, 1), 0.5, 1e-12);
  EXPECT_NEAR(u.values(0, 2), 1.0, 1e-12);
  EXPECT_NEAR(u.values(0, 3), 1.0, 1e-12);   // above the range: clamped
  EXPECT_NEAR(u.values(1, 0), 0.0, 1e-12);   // below it
  EXPECT_NEAR(u.values(1, 2), 0.75, 1e-12);
  // Output 1 varies and is no rotor: said, so that a wrong list is seen.
  EXPECT_EQ(ActiveOutputsNotRotors(log, frame), std::vector<int>{1});
  // An output the log does not have, and a unit that is not the log's, are named.
  auto expect_error = [&](const Airframe& f, const std::string& words) {
    try {
      RotorCommands(log, f);
      FAIL() << "accepted";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(words), std::string::npos) << e.what();
    }
  };
  Airframe beyond = frame;
  beyond.outputs[3] = 8;
  expect_error(beyond, "airframe.motor_outputs[3] is output 8, but the log has 8 motor outputs (0 to 7)");
  Airframe normalised = frame;
  normalised.command_unit = robot::MotorCommandUnit::kNormalised;
  expect_error(normalised, "the log's motor outputs are pwm_us, the robot file's airframe.command_unit is normalised");
}

// The real F450 hops (9 s, two hops of 1-2 s by the land detector, motor outputs at
// 10 Hz): the outputs as logged never carry the weight (1000-1350 us against the log's
// PWM_MAIN_MIN 1230 and MAX 1950 us, with rows of a constant 1500 us between), so the data
// find no free flight although the land detector says air for 2.7 s. The fit says so
// instead of fitting the ground contact (an 8 m/s^2 accelerometer bias absorbed the
// missing thrust when the land flag alone decided).
TEST(Multirotor, RealF450LogHasNoFreeFlightAndSaysWhy) {
  CAPSULE_SHARED_FILE_OR_SKIP(path, "logs/px4_f450_hops.ulg");
  const LogSeries log = LogSeriesFromUlog(ReadUlogFile(path));
  double detector_air_s = 0.0;
  for (std::size_t i = 0; i + 1 < log.mode.size(); ++i) {
    if (log.mode.values(static_cast<Eigen::Index>(i), 0) == static_cast<double>(formats::Mode::kAir)) {
      detector_air_s += log.mode.t_s[i + 1] - log.mode.t_s[i];
    }
  }
  std::cout << "land detector: " << detector_air_s << " s in the air\n";
  EXPECT_GT(detector_air_s, 2.0);
  const AerialFitResult fit = FitAerial(log, testing::QuadPrior());
  std::cout << fit.summary << "\n";
  EXPECT_EQ(fit.status, FitStatus::kNotEnoughData);
  EXPECT_LT(fit.phases.seconds[static_cast<int>(FlightPhase::kAir)], 1.0);
  EXPECT_GT(fit.phases.seconds[static_cast<int>(FlightPhase::kGround)], 6.0);
  EXPECT_NE(fit.summary.find("land detector"), std::string::npos);
}

}  // namespace
}  // namespace capsule::sysid
