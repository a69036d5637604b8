// The aerial fit on logs simulated here with the dynamics model (known parameters, ICM20608-
// like gyro/accelerometer noise and bias at 400 Hz, one sample of sensor delay), flown by a
// small attitude/altitude controller with excitation.
#include "capsule/sysid/aerial_fit.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "capsule/dynamics/aerial_model.h"
#include "capsule/dynamics/integrator.h"
#include "capsule/dynamics/mixer.h"
#include "capsule/dynamics/rotor.h"
#include "capsule/robot/robot_file.h"

namespace capsule::sysid {
namespace {

using dynamics::AerialIndex;

struct SimOptions {
  double duration_s = 40.0;
  unsigned seed = 1;
  double excitation = 1.0;
};

// Flies `truth` for duration_s and logs what a simulator's CSV would hold.
LogSeries Simulate(const robot::Robot& truth, const SimOptions& o) {
  using I = AerialIndex;
  const auto p = dynamics::AerialParamsFromRobot(truth);
  const auto mix = dynamics::MixerGeometryFromRobot(truth);
  const double rate = 400.0, dt = 1.0 / rate;
  const std::size_t n = static_cast<std::size_t>(o.duration_s * rate);
  std::mt19937 rng(o.seed);
  std::normal_distribution<double> gauss(0.0, 1.0);
  // ICM20608: gyro noise 0.008 deg/s/sqrt(Hz), accelerometer 100 ug/sqrt(Hz); 200 Hz band.
  const double gyro_sigma = 0.008 * M_PI / 180 * std::sqrt(200.0);
  const double accel_sigma = 100e-6 * 9.81 * std::sqrt(200.0);
  const double gyro_bias[3] = {0.01, -0.006, 0.004};
  const double accel_bias[3] = {0.08, -0.05, 0.12};
  const double voltage = truth.battery.nominal_voltage_v;
  dynamics::AerialState<double> x = dynamics::HoverState(p, {0, 0, 1.5});
  LogSeries log;
  log.source = "simulated";
  Eigen::MatrixXd gyro(n, 3), acc(n, 3), q(n, 4), vel(n, 3), motor(n, 2), servo(n, 2), bat(n, 1), mode(n, 1);
  std::vector<double> t_s(n);
  Eigen::Vector3d last_gyro = Eigen::Vector3d::Zero(), last_acc(0, 0, 9.81);  // one sample of delay
  double phase[6];
  for (double& ph : phase) ph = 2 * M_PI * std::uniform_real_distribution<double>(0, 1)(rng);
  for (std::size_t k = 0; k < n; ++k) {
    const double t = k * dt;
    // References: attitude and height wobbles of several frequencies.
    const double e = o.excitation;
    const double roll_ref = e * (0.25 * std::sin(2 * M_PI * 0.9 * t + phase[0]) + 0.1 * std::sin(2 * M_PI * 2.7 * t + phase[1]));
    const double pitch_ref = e * (0.25 * std::sin(2 * M_PI * 0.7 * t + phase[2]) + 0.1 * std::sin(2 * M_PI * 2.3 * t + phase[3]));
    const double yaw_rate_ref = e * 1.5 * std::sin(2 * M_PI * 0.35 * t + phase[4]);
    const double z_ref = 1.5 + e * 0.4 * std::sin(2 * M_PI * 0.45 * t + phase[5]);
    const Eigen::Vector4d qk = x.segment<4>(I::kQuaternion);
    const Eigen::Matrix3d R = dynamics::RotationFromQuaternion<double>(qk);
    const double roll = std::atan2(R(2, 1), R(2, 2));
    const double pitch = std::asin(std::clamp(-R(2, 0), -1.0, 1.0));
    const Eigen::Vector3d w = x.segment<3>(I::kRate);
    const Eigen::Vector3d J = p.inertia_kg_m2;
    dynamics::Wrench wr;
    wr.torque_n_m = Eigen::Vector3d(J[0] * (60 * (roll_ref - roll) - 12 * w[0]),
                                    J[1] * (60 * (pitch_ref - pitch) - 12 * w[1]),
                                    J[2] * (8 * (yaw_rate_ref - w[2])));
    const double az = 4 * (z_ref - x[I::kPosition + 2]) - 3 * x[I::kVelocity + 2];
    wr.force_n = p.mass_kg * (p.gravity_mps2 + az) / std::max(0.5, R(2, 2));
    const auto alloc = dynamics::MixerAllocate(mix, wr);
    dynamics::AerialInput<double> u;
    for (int i = 0; i < 2; ++i) {
      u[I::kMotorCommand + i] = dynamics::CommandForThrust(p.rotor, alloc.actuators.thrust_n[i], voltage);
      u[I::kTiltCommand + i] = alloc.actuators.tilt_rad[i];
    }
    // Log the state before the step with the command applied during it.
    const Eigen::Vector3d f = dynamics::AerialSpecificForce_B(p, x);
    Eigen::Vector3d g_meas, a_meas;
    for (int c = 0; c < 3; ++c) {
      g_meas[c] = w[c] + gyro_bias[c] + gyro_sigma * gauss(rng);
      a_meas[c] = f[c] + accel_bias[c] + accel_sigma * gauss(rng);
    }
    t_s[k] = t;
    gyro.row(k) = last_gyro.transpose();
    acc.row(k) = last_acc.transpose();
    last_gyro = g_meas;
    last_acc = a_meas;
    q.row(k) = qk.transpose();
    vel.row(k) = x.segment<3>(I::kVelocity).transpose();
    motor.row(k) << u[0], u[1];
    servo.row(k) << x[I::kTilt], x[I::kTilt + 1];
    bat(k, 0) = voltage;
    mode(k, 0) = static_cast<double>(LogMode::kAir);
    for (int sub = 0; sub < 4; ++sub) {
      x = dynamics::Rk4Step(x, dt / 4, [&](const dynamics::AerialState<double>& s) {
        return dynamics::AerialDerivative(p, s, u, voltage);
      });
      x.segment<4>(I::kQuaternion).normalize();
    }
  }
  auto series = [&](const Eigen::MatrixXd& v) {
    TimeSeries s;
    s.t_s = t_s;
    s.values = v;
    return s;
  };
  log.gyro_rad_s = series(gyro);
  log.accel_mps2 = series(acc);
  log.attitude_wxyz = series(q);
  log.velocity_mps = series(vel);
  log.motor_cmd = series(motor);
  log.servo_rad = series(servo);
  log.battery_v = series(bat);
  log.mode = series(mode);
  return log;
}

robot::Robot Truth() {
  robot::Robot r = robot::LoadRobot("");
  r.rotors.max_thrust_n *= 1.08;
  r.rotors.drag_torque_coeff_m *= 1.25;
  r.body.inertia_kg_m2 = {r.body.inertia_kg_m2[0] * 1.12, r.body.inertia_kg_m2[1] * 0.9, r.body.inertia_kg_m2[2] * 1.15};
  r.rotors.time_constant_s *= 1.3;
  return r;
}

const FitParameter& Param(const AerialFitResult& r, const std::string& key) {
  for (const auto& p : r.parameters) {
    if (p.key == key) return p;
  }
  throw std::out_of_range(key);
}

TEST(AerialFit, RecoversThrustInertiaAndDragTorqueFromASimulatedLog) {
  const robot::Robot prior = robot::LoadRobot("");
  const robot::Robot truth = Truth();
  const LogSeries log = Simulate(truth, {});
  const AerialFitResult fit = FitAerial(log, prior);
  ASSERT_EQ(fit.status, FitStatus::kConverged) << fit.summary;
  std::cout << fit.summary << "\n";
  // Every identifiable parameter: the true value inside the reported 3-sigma.
  for (const auto& p : fit.parameters) {
    const double truth_value = robot::GetParameter(truth, p.key);
    std::cout << p.key << " prior " << p.prior << " estimate " << p.estimate << " sigma " << p.sigma << " true "
              << truth_value << (p.identifiable ? "" : " (not identifiable)") << "\n";
    if (p.identifiable) EXPECT_LE(std::abs(p.estimate - truth_value), 3 * p.sigma + 1e-9) << p.key;
  }
  EXPECT_NEAR(fit.imu_delay_s, 1 / 400.0, 1e-9);
  const auto& fmax = Param(fit, "rotors.max_thrust_n");
  ASSERT_TRUE(fmax.identifiable);
  EXPECT_NEAR(fmax.estimate, truth.rotors.max_thrust_n, 0.02 * truth.rotors.max_thrust_n);
  EXPECT_NEAR(fmax.estimate, truth.rotors.max_thrust_n, 3 * fmax.sigma);
  for (int a : {0, 2}) {
    const auto& j = Param(fit, "body.inertia_kg_m2[" + std::to_string(a) + "]");
    ASSERT_TRUE(j.identifiable) << j.key;
    EXPECT_NEAR(j.estimate, truth.body.inertia_kg_m2[a], 0.05 * truth.body.inertia_kg_m2[a]) << j.key;
    EXPECT_NEAR(j.estimate, truth.body.inertia_kg_m2[a], 3 * j.sigma) << j.key;
  }
  const auto& h = Param(fit, "geometry.rotor_height_m");
  ASSERT_TRUE(h.identifiable);
  EXPECT_NEAR(h.estimate, truth.geometry.rotor_height_m, 0.1 * std::abs(truth.geometry.rotor_height_m));
  EXPECT_NEAR(Param(fit, "rotors.drag_torque_coeff_m").estimate, truth.rotors.drag_torque_coeff_m,
              0.05 * truth.rotors.drag_torque_coeff_m);
  EXPECT_NEAR(Param(fit, "rotors.time_constant_s").estimate, truth.rotors.time_constant_s,
              0.05 * truth.rotors.time_constant_s);
  // The fitted robot file carries the estimates.
  EXPECT_NEAR(fit.fitted.rotors.max_thrust_n, fmax.estimate, 1e-12);
  EXPECT_NO_THROW(robot::Validate(fit.fitted, "fitted"));
  // The fitted model predicts a second, held-out log better than the prior.
  SimOptions other;
  other.seed = 7;
  other.duration_s = 20.0;
  const LogSeries held_out = Simulate(truth, other);
  const PredictionError before = EvaluateAerial(held_out, prior);
  const PredictionError after = EvaluateAerial(held_out, fit.fitted);
  EXPECT_LT(after.angular_accel_rad_s2, before.angular_accel_rad_s2);
  EXPECT_LT(after.specific_force_mps2, before.specific_force_mps2);
}

// Hovering without excitation: one operating point cannot separate F_max from the curve's
// shape k, and the parameters it does not excite are reported as such, not as numbers.
TEST(AerialFit, ReportsUnexcitedParametersAsNotIdentifiable) {
  const robot::Robot prior = robot::LoadRobot("");
  SimOptions hover;
  hover.excitation = 0.0;
  hover.duration_s = 15.0;
  const AerialFitResult fit = FitAerial(Simulate(Truth(), hover), prior);
  std::size_t not_identifiable = 0;
  for (const auto& p : fit.parameters) {
    if (!p.identifiable) {
      ++not_identifiable;
      EXPECT_EQ(p.estimate, p.prior) << p.key;
      EXPECT_EQ(p.sigma, 0.0) << p.key;
      EXPECT_EQ(robot::GetParameter(fit.fitted, p.key), p.prior) << p.key;
    }
  }
  EXPECT_GE(not_identifiable, 1u) << fit.summary;
  EXPECT_FALSE(Param(fit, "rotors.max_thrust_n").identifiable && Param(fit, "rotors.thrust_curve_quadratic").identifiable);
}

TEST(AerialFit, NeedsTimeInTheAir) {
  SimOptions o;
  o.duration_s = 3.0;
  LogSeries log = Simulate(Truth(), o);
  log.mode.values.setConstant(static_cast<double>(LogMode::kWheel));
  EXPECT_EQ(FitAerial(log, robot::LoadRobot("")).status, FitStatus::kNotEnoughData);
}

TEST(AerialFit, SaysWhatIsMissing) {
  LogSeries log;
  log.source = "empty.csv";
  EXPECT_THROW(FitAerial(log, robot::LoadRobot("")), std::invalid_argument);
}

}  // namespace
}  // namespace capsule::sysid
