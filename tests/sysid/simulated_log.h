// A flight log simulated with the dynamics model for the sysid tests: known parameters,
// ICM20608-like gyro/accelerometer noise and bias at 400 Hz, one sample of IMU delay, flown
// by a small attitude/altitude controller with excitation. Also writes it as the
// flight-log CSV (docs/formats.md).
#pragma once

#include <algorithm>
#include <cmath>
#include <fstream>
#include <random>
#include <string>

#include "capsule/dynamics/aerial_model.h"
#include "capsule/dynamics/integrator.h"
#include "capsule/dynamics/mixer.h"
#include "capsule/dynamics/rotor.h"
#include "capsule/robot/robot_file.h"
#include "capsule/sysid/log_series.h"
#include "capsule/sysid/multirotor.h"

namespace capsule::sysid::testing {

using dynamics::AerialIndex;

struct SimOptions {
  double duration_s = 40.0;
  unsigned seed = 1;
  double excitation = 1.0;
  double payload_t_s = 1e300;  // at this time the mass grows by payload_kg
  double payload_kg = 0.0;
};

// The small flight controller both simulated logs are flown by: attitude and height
// wobbles of several frequencies (amplitude scaled by `excitation`, random phases),
// tracked by PD laws. Command() gives the body torque [N m] and collective force [N].
class ExcitationFlight {
 public:
  ExcitationFlight(double excitation, std::mt19937& rng) : e_(excitation) {
    for (double& ph : phase_) ph = 2 * M_PI * std::uniform_real_distribution<double>(0, 1)(rng);
  }
  void Command(double t, const Eigen::Matrix3d& R, const Eigen::Vector3d& w, double z, double vz,
               const Eigen::Vector3d& J, double mass_kg, double gravity_mps2, Eigen::Vector3d* torque,
               double* force) const {
    const double roll_ref = e_ * (0.25 * std::sin(2 * M_PI * 0.9 * t + phase_[0]) + 0.1 * std::sin(2 * M_PI * 2.7 * t + phase_[1]));
    const double pitch_ref = e_ * (0.25 * std::sin(2 * M_PI * 0.7 * t + phase_[2]) + 0.1 * std::sin(2 * M_PI * 2.3 * t + phase_[3]));
    const double yaw_rate_ref = e_ * 1.5 * std::sin(2 * M_PI * 0.35 * t + phase_[4]);
    const double z_ref = 1.5 + e_ * 0.4 * std::sin(2 * M_PI * 0.45 * t + phase_[5]);
    const double roll = std::atan2(R(2, 1), R(2, 2));
    const double pitch = std::asin(std::clamp(-R(2, 0), -1.0, 1.0));
    *torque = Eigen::Vector3d(J[0] * (60 * (roll_ref - roll) - 12 * w[0]), J[1] * (60 * (pitch_ref - pitch) - 12 * w[1]),
                              J[2] * (8 * (yaw_rate_ref - w[2])));
    const double az = 4 * (z_ref - z) - 3 * vz;
    *force = mass_kg * (gravity_mps2 + az) / std::max(0.5, R(2, 2));
  }

 private:
  double e_;
  double phase_[6];
};

// ICM20608-like IMU: gyro noise 0.008 deg/s/sqrt(Hz), accelerometer 100 ug/sqrt(Hz) over
// a 200 Hz band, constant biases, and one sample of delay (Measure returns the previous
// sample's reading); the servo angles are read with it (the same delay).
class SimulatedImu {
 public:
  void Measure(const Eigen::Vector3d& w_B, const Eigen::Vector3d& f_B, std::mt19937& rng,
               std::normal_distribution<double>& gauss, Eigen::Vector3d* gyro, Eigen::Vector3d* accel) {
    *gyro = last_gyro_;
    *accel = last_accel_;
    for (int c = 0; c < 3; ++c) {
      last_gyro_[c] = w_B[c] + kGyroBias[c] + kGyroSigma * gauss(rng);
      last_accel_[c] = f_B[c] + kAccelBias[c] + kAccelSigma * gauss(rng);
    }
  }

 private:
  const double kGyroSigma = 0.008 * M_PI / 180 * std::sqrt(200.0);
  const double kAccelSigma = 100e-6 * 9.81 * std::sqrt(200.0);
  const double kGyroBias[3] = {0.01, -0.006, 0.004};
  const double kAccelBias[3] = {0.08, -0.05, 0.12};
  Eigen::Vector3d last_gyro_ = Eigen::Vector3d::Zero(), last_accel_ = Eigen::Vector3d(0, 0, 9.81);
};

// Flies `truth` for duration_s and logs what a simulator's CSV would hold.
inline LogSeries Simulate(const robot::Robot& truth, const SimOptions& o) {
  using I = AerialIndex;
  auto p = dynamics::AerialParamsFromRobot(truth);
  const auto mix = dynamics::MixerGeometryFromRobot(truth);
  const double rate = 400.0, dt = 1.0 / rate;
  const std::size_t n = static_cast<std::size_t>(o.duration_s * rate);
  std::mt19937 rng(o.seed);
  std::normal_distribution<double> gauss(0.0, 1.0);
  const double voltage = truth.battery.nominal_voltage_v;
  dynamics::AerialState<double> x = dynamics::HoverState(p, {0, 0, 1.5});
  LogSeries log;
  log.source = "simulated";
  Eigen::MatrixXd gyro(n, 3), acc(n, 3), q(n, 4), vel(n, 3), motor(n, 2), servo(n, 2), bat(n, 1), mode(n, 1);
  std::vector<double> t_s(n);
  SimulatedImu imu;
  const ExcitationFlight flight(o.excitation, rng);
  Eigen::Vector2d last_servo(x[I::kTilt], x[I::kTilt + 1]);
  for (std::size_t k = 0; k < n; ++k) {
    const double t = k * dt;
    if (t >= o.payload_t_s) p.mass_kg = truth.body.mass_kg + o.payload_kg;  // a point mass at the COM
    const Eigen::Vector4d qk = x.segment<4>(I::kQuaternion);
    const Eigen::Matrix3d R = dynamics::RotationFromQuaternion<double>(qk);
    const Eigen::Vector3d w = x.segment<3>(I::kRate);
    dynamics::Wrench wr;
    flight.Command(t, R, w, x[I::kPosition + 2], x[I::kVelocity + 2], p.inertia_kg_m2, p.mass_kg, p.gravity_mps2,
                   &wr.torque_n_m, &wr.force_n);
    const auto alloc = dynamics::MixerAllocate(mix, wr);
    dynamics::AerialInput<double> u;
    for (int i = 0; i < 2; ++i) {
      u[I::kMotorCommand + i] = dynamics::CommandForThrust(p.rotor, alloc.actuators.thrust_n[i], voltage);
      u[I::kTiltCommand + i] = alloc.actuators.tilt_rad[i];
    }
    // Log the state before the step with the command applied during it.
    const Eigen::Vector3d f = dynamics::AerialSpecificForce_B(p, x);
    Eigen::Vector3d g_meas, a_meas;
    imu.Measure(w, f, rng, gauss, &g_meas, &a_meas);
    t_s[k] = t;
    gyro.row(k) = g_meas.transpose();
    acc.row(k) = a_meas.transpose();
    q.row(k) = qk.transpose();
    vel.row(k) = x.segment<3>(I::kVelocity).transpose();
    motor.row(k) << u[0], u[1];
    servo.row(k) = last_servo.transpose();  // the servo reading, sampled with the IMU
    last_servo << x[I::kTilt], x[I::kTilt + 1];
    bat(k, 0) = voltage;
    mode(k, 0) = static_cast<double>(LogMode::kAir);
    for (int sub = 0; sub < 4; ++sub) {
      x = dynamics::Rk4Step(x, dt / 4, [&](const dynamics::AerialState<double>& s) {
        return dynamics::AerialDerivative(p, s, u, voltage);
      });
      x.segment<4>(I::kQuaternion).normalize();
    }
  }
  log.gyro_rad_s = TimeSeries{t_s, gyro};
  log.accel_mps2 = TimeSeries{t_s, acc};
  log.attitude_wxyz = TimeSeries{t_s, q};
  log.velocity_mps = TimeSeries{t_s, vel};
  log.motor_cmd = TimeSeries{t_s, motor};
  log.servo_rad = TimeSeries{t_s, servo};
  log.battery_v = TimeSeries{t_s, bat};
  log.mode = TimeSeries{t_s, mode};
  return log;
}

inline robot::Robot Truth() {
  robot::Robot r = robot::LoadRobot("");
  r.rotors.max_thrust_n *= 1.08;
  r.rotors.drag_torque_coeff_m *= 1.25;
  r.body.inertia_kg_m2 = {r.body.inertia_kg_m2[0] * 1.12, r.body.inertia_kg_m2[1] * 0.9, r.body.inertia_kg_m2[2] * 1.15};
  r.rotors.time_constant_s *= 1.3;
  return r;
}

// A multirotor of fixed rotors (robot.airframe, model multirotor) flown for duration_s:
// the rigid body of aerial_model.h with the wrench of multirotor.h, each rotor's thrust a
// first-order lag of F_ss(u_i) (rotor.h), linear drag; the same controller, sensors and
// one sample of IMU delay as Simulate(). The thrusts are allocated by the pseudo-inverse
// of the rotors' (F_z, tau) columns. Logs no servo angles.
inline LogSeries SimulateMultirotor(const robot::Robot& truth, const SimOptions& o) {
  const Airframe frame = AirframeOf(truth);
  const std::size_t nr = frame.rotors.size();
  const auto rp = dynamics::RotorParamsFromRobot(truth);
  const double m = truth.body.mass_kg, g = robot::kGravity, c_d = truth.body.linear_drag_n_s_m;
  const Eigen::Vector3d J(truth.body.inertia_kg_m2[0], truth.body.inertia_kg_m2[1], truth.body.inertia_kg_m2[2]);
  const double cx = truth.geometry.com_offset_x_m, H = truth.geometry.rotor_height_m, cq = truth.rotors.drag_torque_coeff_m;
  const Eigen::VectorXd no_tilt = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(nr));
  auto wrench = [&](const Eigen::VectorXd& F, Eigen::Vector3d* f_B, Eigen::Vector3d* tau_B) {
    MultirotorWrench_B(frame, F, no_tilt, cx, H, cq, f_B, tau_B);
  };
  // Allocation: columns (F_z, tau_x, tau_y, tau_z) of unit thrust on each rotor.
  Eigen::MatrixXd B(4, static_cast<Eigen::Index>(nr));
  for (std::size_t i = 0; i < nr; ++i) {
    Eigen::VectorXd e = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(nr));
    e[static_cast<Eigen::Index>(i)] = 1.0;
    Eigen::Vector3d f, tau;
    wrench(e, &f, &tau);
    B.col(static_cast<Eigen::Index>(i)) << f[2], tau;
  }
  const Eigen::MatrixXd B_pinv = B.completeOrthogonalDecomposition().pseudoInverse();
  // State: p (3), v (3), q (4), w (3), F (nr).
  const Eigen::Index kF = 13;
  using State = Eigen::VectorXd;
  auto flow = [&](const State& x, const Eigen::VectorXd& u) {
    State dx = State::Zero(x.size());
    const Eigen::Vector4d q = x.segment<4>(6);
    const Eigen::Matrix3d R = dynamics::RotationFromQuaternion<double>(q);
    const Eigen::Vector3d v = x.segment<3>(3), w = x.segment<3>(10);
    Eigen::Vector3d f_B, tau_B;
    wrench(x.segment(kF, static_cast<Eigen::Index>(nr)), &f_B, &tau_B);
    dx.segment<3>(0) = v;
    dx.segment<3>(3) = (R * f_B - c_d * v) / m - Eigen::Vector3d(0, 0, g);
    dx.segment<4>(6) = dynamics::QuaternionDerivative<double>(q, w);
    dx.segment<3>(10) = (tau_B - w.cross(Eigen::Vector3d(J.cwiseProduct(w)))).cwiseQuotient(J);
    for (std::size_t i = 0; i < nr; ++i) {
      const Eigen::Index ii = static_cast<Eigen::Index>(i);
      dx[kF + ii] = (dynamics::SteadyThrust(rp, u[ii], rp.nominal_voltage_v) - x[kF + ii]) / rp.time_constant_s;
    }
    return dx;
  };
  const double rate = 400.0, dt = 1.0 / rate;
  const std::size_t n = static_cast<std::size_t>(o.duration_s * rate);
  std::mt19937 rng(o.seed);
  std::normal_distribution<double> gauss(0.0, 1.0);
  State x = State::Zero(kF + static_cast<Eigen::Index>(nr));
  x[2] = 1.5;
  x[6] = 1.0;
  // Start in hover: the allocation of the weight.
  x.segment(kF, static_cast<Eigen::Index>(nr)) = B_pinv * Eigen::Vector4d(m * g, 0, 0, 0);
  LogSeries log;
  log.source = "simulated multirotor";
  Eigen::MatrixXd gyro(n, 3), acc(n, 3), qs(n, 4), vel(n, 3), motor(n, static_cast<Eigen::Index>(nr)), bat(n, 1),
      mode(n, 1);
  std::vector<double> t_s(n);
  SimulatedImu imu;
  const ExcitationFlight flight(o.excitation, rng);
  Eigen::VectorXd u(static_cast<Eigen::Index>(nr));
  for (std::size_t k = 0; k < n; ++k) {
    const double t = k * dt;
    const Eigen::Vector4d qk = x.segment<4>(6);
    const Eigen::Matrix3d R = dynamics::RotationFromQuaternion<double>(qk);
    const Eigen::Vector3d w = x.segment<3>(10);
    Eigen::Vector3d torque;
    double force = 0;
    flight.Command(t, R, w, x[2], x[5], J, m, g, &torque, &force);
    const Eigen::VectorXd F = B_pinv * Eigen::Vector4d(force, torque[0], torque[1], torque[2]);
    for (std::size_t i = 0; i < nr; ++i) {
      const Eigen::Index ii = static_cast<Eigen::Index>(i);
      u[ii] = dynamics::CommandForThrust(rp, std::max(F[ii], 0.0), rp.nominal_voltage_v);
    }
    Eigen::Vector3d f_B, tau_B;
    wrench(x.segment(kF, static_cast<Eigen::Index>(nr)), &f_B, &tau_B);
    const Eigen::Vector3d f = (f_B - c_d * R.transpose() * Eigen::Vector3d(x.segment<3>(3))) / m;
    Eigen::Vector3d g_meas, a_meas;
    imu.Measure(w, f, rng, gauss, &g_meas, &a_meas);
    t_s[k] = t;
    gyro.row(k) = g_meas.transpose();
    acc.row(k) = a_meas.transpose();
    qs.row(k) = qk.transpose();
    vel.row(k) = x.segment<3>(3).transpose();
    motor.row(k) = u.transpose();
    bat(k, 0) = truth.battery.nominal_voltage_v;
    mode(k, 0) = static_cast<double>(LogMode::kAir);
    for (int sub = 0; sub < 4; ++sub) {
      x = dynamics::Rk4Step(x, dt / 4, [&](const State& s) { return flow(s, u); });
      x.segment<4>(6).normalize();
    }
  }
  log.gyro_rad_s = TimeSeries{t_s, gyro};
  log.accel_mps2 = TimeSeries{t_s, acc};
  log.attitude_wxyz = TimeSeries{t_s, qs};
  log.velocity_mps = TimeSeries{t_s, vel};
  log.motor_cmd = TimeSeries{t_s, motor};
  log.battery_v = TimeSeries{t_s, bat};
  log.mode = TimeSeries{t_s, mode};
  return log;
}

#ifdef CAPSULE_SOURCE_DIR
// The shipped quadrotor file (robot/examples/quad_f450.yaml).
inline robot::Robot QuadPrior() {
  return robot::LoadRobot(std::string(CAPSULE_SOURCE_DIR) + "/robot/examples/quad_f450.yaml");
}

// The quadrotor truth: the shipped file perturbed, COM 1 cm ahead of the rotors' centre.
inline robot::Robot QuadTruth() {
  robot::Robot r = QuadPrior();
  r.rotors.max_thrust_n *= 0.93;
  r.rotors.drag_torque_coeff_m *= 1.2;
  r.body.inertia_kg_m2 = {r.body.inertia_kg_m2[0] * 1.1, r.body.inertia_kg_m2[1] * 0.92, r.body.inertia_kg_m2[2] * 1.08};
  r.rotors.time_constant_s *= 0.8;
  r.geometry.com_offset_x_m = 0.01;
  return r;
}
#endif

// Writes the columns of `log` the simulator writes (those the fit reads) as CSV.
inline void WriteCsv(const LogSeries& log, const std::string& path) {
  std::ofstream out(path);
  out << "t_s,mode,gyro_x_rad_s,gyro_y_rad_s,gyro_z_rad_s,accel_x_mps2,accel_y_mps2,accel_z_mps2,"
         "q_w,q_x,q_y,q_z,vx_mps,vy_mps,vz_mps,motor1_cmd,motor2_cmd,servo1_rad,servo2_rad,battery_v\n";
  out.precision(10);
  for (std::size_t k = 0; k < log.gyro_rad_s.size(); ++k) {
    const auto i = static_cast<Eigen::Index>(k);
    out << log.gyro_rad_s.t_s[k] << "," << LogModeName(static_cast<LogMode>(static_cast<int>(log.mode.values(i, 0))));
    for (const TimeSeries* s : {&log.gyro_rad_s, &log.accel_mps2, &log.attitude_wxyz, &log.velocity_mps,
                                &log.motor_cmd, &log.servo_rad, &log.battery_v}) {
      for (int c = 0; c < s->dims(); ++c) out << "," << s->values(i, c);
    }
    out << "\n";
  }
}

}  // namespace capsule::sysid::testing
