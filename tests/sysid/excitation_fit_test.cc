// The acceptance of capsule excite's flight: its sweeps flown by a rigid bi-copter (the
// project's simulator and onboard controllers) and by a quadrotor (the tests' multirotor
// plant), each with rotor drag (c_rd 0.2 N s/m, c_rm 0.01 N m s/m) and the ICM20608-like
// IMU, the aerial fit with the rotor-drag terms gives the inertia within 5 %, both
// rotor-drag coefficients within 10 %, F_max within 2 % and every truth inside 3 sigma;
// and the whole flight flown by the shipped robot (propeller spin, the assemblies'
// inertia) identifies the torque side inside 3 sigma.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <string>

#include "capsule/control/simulator.h"
#include "capsule/control/terrain.h"
#include "capsule/control/trajectory_follower.h"
#include "capsule/formats/trajectory.h"
#include "capsule/robot/robot_file.h"
#include "capsule/sysid/excitation.h"
#include "capsule/sysid/flight_csv.h"
#include "fit_check.h"
#include "simulated_log.h"
#include "simulator_logs.h"

namespace capsule::sysid {
namespace {

ExcitationOptions Options() {
  ExcitationOptions o;
  o.box = ParseExcitationBox("0:6,0:6,0:3");
  o.sweep_duration_s = 40;
  return o;
}

TEST(ExcitationFit, BicopterFlownThroughTheExcitationSweepsGivesInertiaAndRotorDrag) {
  const robot::Robot prior = testing::RigidBody(robot::LoadRobot(""));
  robot::Robot truth = testing::Truth();
  truth.rotors.rotor_drag_n_s_m = 0.2;
  truth.rotors.rotor_drag_moment_n_s = 0.01;
  testing::SetIcm20608(&truth);
  // A rigid body (no propeller spin, assemblies of negligible inertia), and the fit told so.
  truth.rotors.spin_inertia_kg_m2 = 0;
  truth.wheels.inertia_kg_m2 = 1e-7;
  const ExcitationDesign design = DesignExcitation(robot::LoadRobot(""), Options());
  const std::string path = std::string(CAPSULE_BINARY_DIR) + "/excitation_fit_bicopter.csv";
  {
    control::CsvLogWriter writer(path);
    const control::ProfileTerrain flat = control::FlatTerrain(0.0);
    // The sweeps (the air segment), from a hover at their first setpoint: a truth without
    // the assemblies' inertia cannot balance on its wheels for the take-off.
    std::vector<formats::Setpoint> sweeps;
    for (const formats::Setpoint& sp : design.trajectory.setpoints) {
      if (sp.mode == formats::Mode::kAir) sweeps.push_back(sp);
    }
    const control::TrajectoryRun run =
        control::FlyTrajectory(truth, flat, sweeps, 1, 3, [&](const control::LogRow& row) { writer.Write(row); });
    for (const auto& [t, what] : run.events) std::printf("  t = %.2f s %s\n", t, what.c_str());
    ASSERT_FALSE(run.crashed) << run.crash_reason;
    ASSERT_TRUE(run.completed) << run.duration_s << " s";
    writer.Commit();
  }
  const FlightCsv csv = ReadFlightCsv(path);
  AerialFitOptions options;
  options.fit_rotor_drag = true;
  const AerialFitResult fit = FitAerial(csv.series, prior, options);
  ASSERT_EQ(fit.status, FitStatus::kConverged) << fit.summary;
  testing::PrintAgainstTruth(fit, truth);
  for (int a = 0; a < 3; ++a) testing::ExpectWithin(fit, truth, "body.inertia_kg_m2[" + std::to_string(a) + "]", 0.05);
  testing::ExpectWithin(fit, truth, "rotors.rotor_drag_n_s_m", 0.1);
  testing::ExpectWithin(fit, truth, "rotors.rotor_drag_moment_n_s", 0.1);
  testing::ExpectWithin(fit, truth, "rotors.max_thrust_n", 0.02);
  // Every truth inside 3 sigma.
  for (const FitParameter& p : fit.parameters) {
    if (!p.identifiable) continue;
    const double error = std::abs(p.estimate - robot::GetParameter(truth, p.key));
    std::printf("%s: %.2f sigma from the truth\n", p.key.c_str(), error / p.sigma);
    EXPECT_LE(error, 3 * p.sigma + 1e-9) << p.key;
  }
  std::remove(path.c_str());
}

// capsule excite's whole flight (wheel steps, take-off, sweeps, landing) flown by the
// project's simulator with the shipped robot (propeller spin, the assemblies' inertia, the
// servos' reaction on the body) and the ICM20608-like IMU, logged by its CsvLogWriter and
// fitted from a prior with the torque side off (J x0.9/1.1/0.9, c_q x0.8, H -5 cm, c_x
// 5 mm): J, c_q, H and c_x each inside 3 sigma of the robot file's truth, J within 1 %.
TEST(ExcitationFit, TheShippedRobotsWholeExcitationFlightIdentifiesTheTorqueSide) {
  robot::Robot truth = robot::LoadRobot("");
  testing::SetIcm20608(&truth);
  robot::Robot prior = robot::LoadRobot("");
  prior.body.inertia_kg_m2 = {truth.body.inertia_kg_m2[0] * 0.9, truth.body.inertia_kg_m2[1] * 1.1,
                              truth.body.inertia_kg_m2[2] * 0.9};
  prior.rotors.drag_torque_coeff_m *= 0.8;
  prior.geometry.rotor_height_m = -0.05;
  prior.geometry.com_offset_x_m = 0.005;
  const ExcitationDesign design = DesignExcitation(truth, Options());
  const std::string path = std::string(CAPSULE_BINARY_DIR) + "/excitation_fit_whole_flight.csv";
  {
    control::CsvLogWriter writer(path);
    const control::ProfileTerrain flat = control::FlatTerrain(0.0);
    const control::TrajectoryRun run = control::FlyTrajectory(truth, flat, design.trajectory.setpoints, 1, 5,
                                                              [&](const control::LogRow& row) { writer.Write(row); });
    for (const auto& [t, what] : run.events) std::printf("  t = %.2f s %s\n", t, what.c_str());
    ASSERT_FALSE(run.crashed) << run.crash_reason;
    ASSERT_TRUE(run.completed) << run.duration_s << " s";
    writer.Commit();
  }
  const FlightCsv csv = ReadFlightCsv(path);
  std::remove(path.c_str());
  // The rigid body's model (no propeller spin, assemblies of negligible inertia), for
  // comparison: the residual the momentum terms remove.
  robot::Robot rigid = prior;
  rigid.rotors.spin_inertia_kg_m2 = 0;
  rigid.wheels.inertia_kg_m2 = 1e-7;
  const AerialFitResult without = FitAerial(csv.series, rigid);
  std::printf("rigid-body model: angular acceleration %.4g -> %.4g rad/s^2 RMS\n",
              without.prior_error.angular_accel_rad_s2, without.fitted_error.angular_accel_rad_s2);
  const AerialFitResult fit = FitAerial(csv.series, prior);
  ASSERT_EQ(fit.status, FitStatus::kConverged) << fit.summary;
  testing::PrintAgainstTruth(fit, truth);
  std::printf("with the rotors' momentum: angular acceleration %.4g -> %.4g rad/s^2 RMS\n",
              fit.prior_error.angular_accel_rad_s2, fit.fitted_error.angular_accel_rad_s2);
  for (int a = 0; a < 3; ++a) testing::ExpectWithin(fit, truth, "body.inertia_kg_m2[" + std::to_string(a) + "]", 0.01);
  for (const char* key : {"body.inertia_kg_m2[0]", "body.inertia_kg_m2[1]", "body.inertia_kg_m2[2]",
                          "rotors.drag_torque_coeff_m", "geometry.rotor_height_m", "geometry.com_offset_x_m"}) {
    const FitParameter& p = testing::Param(fit, key);
    ASSERT_TRUE(p.identifiable) << key << ": " << p.reason;
    const double error = std::abs(p.estimate - robot::GetParameter(truth, key));
    std::printf("%s: %.2f sigma from the truth\n", key, error / p.sigma);
    EXPECT_LE(error, 3 * p.sigma) << key;
  }
  EXPECT_LT(fit.fitted_error.angular_accel_rad_s2, 0.5 * without.fitted_error.angular_accel_rad_s2);
}

// The air setpoints of `design` interpolated at time t from the first: the COM's
// position and velocity, the acceleration between items, the attitude, thrust and body
// rates of the feed-forward.
struct SweepReference {
  Eigen::Vector3d p_WB, v_W, a_W, w_B;
  Eigen::Matrix3d R_WB;
  double thrust_n = 0;
};

SweepReference ReferenceAt(const std::vector<formats::Setpoint>& sps, const robot::Robot& robot, double t) {
  const double dt = sps[1].t_s - sps[0].t_s;
  const size_t k = std::min(sps.size() - 2, static_cast<size_t>(std::max(0.0, t / dt)));
  const double s = std::clamp((t - (sps[k].t_s - sps[0].t_s)) / dt, 0.0, 1.0);
  const formats::Setpoint &a = sps[k], &b = sps[k + 1];
  SweepReference r;
  const Eigen::Quaterniond qa(a.q_WB[0], a.q_WB[1], a.q_WB[2], a.q_WB[3]), qb(b.q_WB[0], b.q_WB[1], b.q_WB[2], b.q_WB[3]);
  r.R_WB = qa.slerp(s, qb).normalized().toRotationMatrix();
  const Eigen::Vector3d com_B(robot.geometry.com_offset_x_m, 0, -robot.geometry.rotor_height_m);
  r.p_WB = (1 - s) * a.p_WA + s * b.p_WA + r.R_WB * com_B;
  r.v_W = (1 - s) * a.v_W + s * b.v_W;
  r.a_W = (b.v_W - a.v_W) / dt;
  r.w_B = (1 - s) * a.w_WB_B + s * b.w_WB_B;
  r.thrust_n = (1 - s) * a.thrust_n + s * b.thrust_n;
  return r;
}

// The quadrotor plant of simulated_log.h flying the sweeps: the thrust vector of the
// feed-forward plus a PD on the position error, an attitude PD about the feed-forward's
// body rates, the pseudo-inverse allocation; the ICM20608-like IMU and the attitude and
// velocity logged with its sample, as SimulateMultirotor logs.
LogSeries FlyQuadrotorThroughTheSweeps(const robot::Robot& truth, const std::vector<formats::Setpoint>& sps) {
  const testing::MultirotorPlant plant(truth);
  const Eigen::Index nr = plant.rotors();
  const double m = plant.mass_kg(), g = plant.gravity();
  const Eigen::Vector3d J = plant.inertia();
  const double rate = 400.0, dt = 1.0 / rate;
  const double duration = sps.back().t_s - sps.front().t_s;
  const std::size_t n = static_cast<std::size_t>(duration * rate);
  std::mt19937 rng(11);
  std::normal_distribution<double> gauss(0.0, 1.0);
  Eigen::VectorXd x = plant.HoverState();
  x.segment<3>(0) = ReferenceAt(sps, truth, 0).p_WB;
  LogSeries log;
  log.source = "simulated multirotor (capsule excite's sweeps)";
  testing::LogRecorder recorder(n, nr, false);
  testing::SimulatedImu imu;
  Eigen::VectorXd u(nr);
  Eigen::Vector4d last_q = x.segment<4>(6);
  Eigen::Vector3d last_v = x.segment<3>(3);
  for (std::size_t k = 0; k < n; ++k) {
    const double t = k * dt;
    const SweepReference ref = ReferenceAt(sps, truth, t);
    const Eigen::Vector4d qk = x.segment<4>(6);
    const Eigen::Matrix3d R = dynamics::RotationFromQuaternion<double>(qk);
    const Eigen::Vector3d p = x.segment<3>(0), v = x.segment<3>(3), w = x.segment<3>(10);
    const Eigen::Vector3d f_W = ref.thrust_n * ref.R_WB.col(2) + m * (4.0 * (ref.p_WB - p) + 3.0 * (ref.v_W - v));
    const Eigen::Vector3d z_d = f_W.normalized();
    const Eigen::Vector3d y_d = z_d.cross(ref.R_WB.col(0)).normalized();
    Eigen::Matrix3d R_d;
    R_d << y_d.cross(z_d), y_d, z_d;
    const Eigen::Matrix3d E = R_d.transpose() * R - R.transpose() * R_d;
    const Eigen::Vector3d e_R = 0.5 * Eigen::Vector3d(E(2, 1), E(0, 2), E(1, 0));
    const Eigen::Vector3d torque =
        J.cwiseProduct(-60.0 * e_R - 12.0 * (w - R.transpose() * R_d * ref.w_B)) + w.cross(Eigen::Vector3d(J.cwiseProduct(w)));
    const Eigen::VectorXd F = plant.Allocate(f_W.dot(R.col(2)), torque);
    for (Eigen::Index i = 0; i < nr; ++i) {
      u[i] = dynamics::CommandForThrust(plant.rotor(), std::max(F[i], 0.0), plant.rotor().nominal_voltage_v);
    }
    Eigen::Vector3d g_meas, a_meas;
    imu.Measure(w, plant.SpecificForce_B(x, R), rng, gauss, &g_meas, &a_meas);
    recorder.Record(k, t, g_meas, a_meas, last_q, last_v,
                    testing::LoggedOutputs(u, truth.airframe, static_cast<int>(nr), truth.airframe.command_range[0]),
                    truth.battery.nominal_voltage_v);
    last_q = qk;
    last_v = v;
    for (int sub = 0; sub < 4; ++sub) {
      x = dynamics::Rk4Step(x, dt / 4, [&](const Eigen::VectorXd& s) { return plant.Derivative(s, u); });
      x.segment<4>(6).normalize();
    }
    EXPECT_LT((x.segment<3>(0) - ref.p_WB).norm(), 0.5) << "t = " << t;
    if ((x.segment<3>(0) - ref.p_WB).norm() > 0.5) break;
  }
  recorder.WriteTo(&log);
  log.motor_unit = truth.airframe.command_unit;
  (void)g;
  return log;
}

TEST(ExcitationFit, QuadrotorFlownThroughTheExcitationSweepsGivesInertiaAndRotorDrag) {
  const robot::Robot prior = testing::QuadPrior();
  robot::Robot truth = testing::QuadTruth();
  truth.rotors.rotor_drag_n_s_m = 0.2;
  truth.rotors.rotor_drag_moment_n_s = 0.01;
  const ExcitationDesign design = DesignExcitation(prior, Options());
  std::vector<formats::Setpoint> sweeps;
  for (const formats::Setpoint& sp : design.trajectory.setpoints) {
    if (sp.mode == formats::Mode::kAir) sweeps.push_back(sp);
  }
  const LogSeries log = FlyQuadrotorThroughTheSweeps(truth, sweeps);
  testing::ExpectRotorDragRecovered(log, prior, truth);
}

}  // namespace
}  // namespace capsule::sysid
