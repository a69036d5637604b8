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
  // The attitude and velocity logged with the IMU's one sample of delay (the navigation
  // estimate sampled with the IMU, as the fit takes it); else undelayed.
  bool navigation_with_imu = false;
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

// The signals both simulated logs hold, one row a control step, handed to a LogSeries
// at the end.
class LogRecorder {
 public:
  LogRecorder(std::size_t n, Eigen::Index rotors, bool servos)
      : t_s_(n), gyro_(n, 3), acc_(n, 3), q_(n, 4), vel_(n, 3), motor_(n, rotors), bat_(n, 1), mode_(n, 1) {
    if (servos) servo_.resize(static_cast<Eigen::Index>(n), 2);
  }

  // Row k: the IMU's readings, the attitude and velocity, the rotor commands and the
  // battery voltage at time t, in the air.
  void Record(std::size_t k, double t, const Eigen::Vector3d& gyro, const Eigen::Vector3d& accel,
              const Eigen::Vector4d& q, const Eigen::Vector3d& v_W, const Eigen::VectorXd& motor, double battery_v) {
    const Eigen::Index i = static_cast<Eigen::Index>(k);
    t_s_[k] = t;
    gyro_.row(i) = gyro.transpose();
    acc_.row(i) = accel.transpose();
    q_.row(i) = q.transpose();
    vel_.row(i) = v_W.transpose();
    motor_.row(i) = motor.transpose();
    bat_(i, 0) = battery_v;
    mode_(i, 0) = static_cast<double>(formats::Mode::kAir);
  }
  void RecordServo(std::size_t k, const Eigen::Vector2d& servo_rad) {
    servo_.row(static_cast<Eigen::Index>(k)) = servo_rad.transpose();
  }

  void WriteTo(LogSeries* log) const {
    log->gyro_rad_s = TimeSeries{t_s_, gyro_};
    log->accel_mps2 = TimeSeries{t_s_, acc_};
    log->attitude_wxyz = TimeSeries{t_s_, q_};
    log->velocity_mps = TimeSeries{t_s_, vel_};
    log->motor_cmd = TimeSeries{t_s_, motor_};
    if (servo_.rows() > 0) log->servo_rad = TimeSeries{t_s_, servo_};
    log->battery_v = TimeSeries{t_s_, bat_};
    log->mode = TimeSeries{t_s_, mode_};
  }

 private:
  std::vector<double> t_s_;
  Eigen::MatrixXd gyro_, acc_, q_, vel_, motor_, servo_, bat_, mode_;
};

// The actuator outputs a flight controller logs for rotor commands u in [0, 1]: output
// airframe.motor_outputs[i] is lo + u_i (hi - lo) with (lo, hi) = command_range, the
// other `outputs` - N outputs read `other` (a disarmed or unused channel).
inline Eigen::VectorXd LoggedOutputs(const Eigen::VectorXd& u, const robot::Airframe& airframe, int outputs,
                                     double other) {
  Eigen::VectorXd out = Eigen::VectorXd::Constant(outputs, other);
  const double lo = airframe.command_range[0], hi = airframe.command_range[1];
  for (std::size_t i = 0; i < airframe.motor_outputs.size(); ++i) {
    out[airframe.motor_outputs[i]] = lo + u[static_cast<Eigen::Index>(i)] * (hi - lo);
  }
  return out;
}

// `r` as a rigid body: no propeller spin, assemblies of negligible inertia (the robot
// file's least). What the fits of Simulate's logs take as the prior's, the plant's.
inline robot::Robot RigidBody(robot::Robot r) {
  r.rotors.spin_inertia_kg_m2 = 0;
  r.wheels.inertia_kg_m2 = 1e-7;
  return r;
}

// Flies `truth` for duration_s and logs what a simulator's CSV would hold: the rigid
// body (RigidBody; the servo's tilt is a state without its reaction on the body, as
// this plant applies no tilt-rate impulse), so the fits take RigidBody priors.
inline LogSeries Simulate(const robot::Robot& truth, const SimOptions& o) {
  using I = AerialIndex;
  auto p = dynamics::AerialParamsFromRobot(truth);
  p.assembly_inertia_kg_m2 = 0;
  p.rotor.spin_inertia_kg_m2 = 0;
  const auto mix = dynamics::MixerGeometryFromRobot(truth);
  const double rate = 400.0, dt = 1.0 / rate;
  const std::size_t n = static_cast<std::size_t>(o.duration_s * rate);
  std::mt19937 rng(o.seed);
  std::normal_distribution<double> gauss(0.0, 1.0);
  const double voltage = truth.battery.nominal_voltage_v;
  dynamics::AerialState<double> x = dynamics::HoverState(p, {0, 0, 1.5});
  LogSeries log;
  log.source = "simulated";
  LogRecorder recorder(n, 2, true);
  SimulatedImu imu;
  const ExcitationFlight flight(o.excitation, rng);
  Eigen::Vector2d last_servo(x[I::kTilt], x[I::kTilt + 1]);
  Eigen::Vector4d last_q = x.segment<4>(I::kQuaternion);
  Eigen::Vector3d last_v = x.segment<3>(I::kVelocity);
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
    const bool delayed = o.navigation_with_imu;
    recorder.Record(k, t, g_meas, a_meas, delayed ? last_q : qk,
                    delayed ? last_v : Eigen::Vector3d(x.segment<3>(I::kVelocity)), Eigen::Vector2d(u[0], u[1]),
                    voltage);
    recorder.RecordServo(k, last_servo);  // the servo reading, sampled with the IMU
    last_servo << x[I::kTilt], x[I::kTilt + 1];
    last_q = qk;
    last_v = x.segment<3>(I::kVelocity);
    for (int sub = 0; sub < 4; ++sub) {
      x = dynamics::Rk4Step(x, dt / 4, [&](const dynamics::AerialState<double>& s) {
        return dynamics::AerialDerivative(p, s, u, voltage);
      });
      x.segment<4>(I::kQuaternion).normalize();
    }
  }
  recorder.WriteTo(&log);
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

// `r` with the rotor drag the rotor-drag fits recover: c_rd 0.2 N s/m and c_rm
// 0.01 N m s/m per rotor at full speed.
inline robot::Robot WithRotorDrag(robot::Robot r) {
  r.rotors.rotor_drag_n_s_m = 0.2;
  r.rotors.rotor_drag_moment_n_s = 0.01;
  return r;
}

// The multirotor of SimulateMultirotor: the rigid body of aerial_model.h with the wrench
// of multirotor.h, each rotor's thrust a first-order lag of F_ss(u_i) (rotor.h), linear
// drag and the rotor drag of multirotor.h (RotorDragWrench_B; zero unless the robot's
// rotors.rotor_drag_* are). State: p (3), v (3), q (4), w (3), F (one a rotor).
class MultirotorPlant {
 public:
  static constexpr Eigen::Index kF = 13;

  explicit MultirotorPlant(const robot::Robot& truth)
      : frame_(AirframeOf(truth)),
        nr_(static_cast<Eigen::Index>(frame_.rotors.size())),
        rp_(dynamics::RotorParamsFromRobot(truth)),
        m_(truth.body.mass_kg),
        c_d_(truth.body.linear_drag_n_s_m),
        J_(truth.body.inertia_kg_m2[0], truth.body.inertia_kg_m2[1], truth.body.inertia_kg_m2[2]),
        cx_(truth.geometry.com_offset_x_m),
        H_(truth.geometry.rotor_height_m),
        cq_(truth.rotors.drag_torque_coeff_m),
        no_tilt_(Eigen::VectorXd::Zero(nr_)) {
    rotor_drag_.max_thrust_n = truth.rotors.max_thrust_n;
    rotor_drag_.com_offset_x_m = cx_;
    rotor_drag_.rotor_height_m = H_;
    rotor_drag_.drag_n_s_m = truth.rotors.rotor_drag_n_s_m;
    rotor_drag_.moment_n_s = truth.rotors.rotor_drag_moment_n_s;
    // Allocation: columns (F_z, tau_x, tau_y, tau_z) of unit thrust on each rotor.
    Eigen::MatrixXd B(4, nr_);
    for (Eigen::Index i = 0; i < nr_; ++i) {
      Eigen::VectorXd e = Eigen::VectorXd::Zero(nr_);
      e[i] = 1.0;
      Eigen::Vector3d f, tau;
      Wrench(e, &f, &tau);
      B.col(i) << f[2], tau;
    }
    B_pinv_ = B.completeOrthogonalDecomposition().pseudoInverse();
  }

  Eigen::Index rotors() const { return nr_; }
  double mass_kg() const { return m_; }
  double gravity() const { return g_; }
  const Eigen::Vector3d& inertia() const { return J_; }
  const dynamics::RotorParams<double>& rotor() const { return rp_; }

  void Wrench(const Eigen::VectorXd& F, Eigen::Vector3d* f_B, Eigen::Vector3d* tau_B) const {
    MultirotorWrench_B(frame_, F, no_tilt_, cx_, H_, cq_, f_B, tau_B);
  }
  // The rotors' wrench with their drag at body velocity v_B.
  void WrenchInFlight(const Eigen::VectorXd& F, const Eigen::Vector3d& v_B, Eigen::Vector3d* f_B,
                      Eigen::Vector3d* tau_B) const {
    Wrench(F, f_B, tau_B);
    Eigen::Vector3d f_rd, tau_rd;
    RotorDragWrench_B(frame_, F, no_tilt_, rotor_drag_, v_B, &f_rd, &tau_rd);
    *f_B += f_rd;
    *tau_B += tau_rd;
  }
  // The rotor thrusts of a collective force and body torque (pseudo-inverse allocation).
  Eigen::VectorXd Allocate(double force, const Eigen::Vector3d& torque) const {
    return B_pinv_ * Eigen::Vector4d(force, torque[0], torque[1], torque[2]);
  }
  // Hovering at p = (0, 0, 1.5), level: the allocation of the weight.
  Eigen::VectorXd HoverState() const {
    Eigen::VectorXd x = Eigen::VectorXd::Zero(kF + nr_);
    x[2] = 1.5;
    x[6] = 1.0;
    x.segment(kF, nr_) = B_pinv_ * Eigen::Vector4d(m_ * g_, 0, 0, 0);
    return x;
  }
  // The specific force in B of state x.
  Eigen::Vector3d SpecificForce_B(const Eigen::VectorXd& x, const Eigen::Matrix3d& R) const {
    const Eigen::Vector3d v_B = R.transpose() * Eigen::Vector3d(x.segment<3>(3));
    Eigen::Vector3d f_B, tau_B;
    WrenchInFlight(x.segment(kF, nr_), v_B, &f_B, &tau_B);
    return (f_B - c_d_ * v_B) / m_;
  }
  Eigen::VectorXd Derivative(const Eigen::VectorXd& x, const Eigen::VectorXd& u) const {
    Eigen::VectorXd dx = Eigen::VectorXd::Zero(x.size());
    const Eigen::Vector4d q = x.segment<4>(6);
    const Eigen::Matrix3d R = dynamics::RotationFromQuaternion<double>(q);
    const Eigen::Vector3d v = x.segment<3>(3), w = x.segment<3>(10);
    Eigen::Vector3d f_B, tau_B;
    WrenchInFlight(x.segment(kF, nr_), R.transpose() * v, &f_B, &tau_B);
    dx.segment<3>(0) = v;
    dx.segment<3>(3) = (R * f_B - c_d_ * v) / m_ - Eigen::Vector3d(0, 0, g_);
    dx.segment<4>(6) = dynamics::QuaternionDerivative<double>(q, w);
    dx.segment<3>(10) = (tau_B - w.cross(Eigen::Vector3d(J_.cwiseProduct(w)))).cwiseQuotient(J_);
    for (Eigen::Index i = 0; i < nr_; ++i) {
      dx[kF + i] = (dynamics::SteadyThrust(rp_, u[i], rp_.nominal_voltage_v) - x[kF + i]) / rp_.time_constant_s;
    }
    return dx;
  }

 private:
  Airframe frame_;
  Eigen::Index nr_;
  dynamics::RotorParams<double> rp_;
  double m_, g_ = robot::kGravity, c_d_;
  Eigen::Vector3d J_;
  double cx_, H_, cq_;
  RotorDragParams rotor_drag_;
  Eigen::VectorXd no_tilt_;
  Eigen::MatrixXd B_pinv_;
};

// A multirotor of fixed rotors (robot.airframe, model multirotor; MultirotorPlant) flown
// for duration_s by the same controller, sensors and one sample of IMU delay as
// Simulate(). The thrusts are allocated by the pseudo-inverse of the rotors' (F_z, tau)
// columns. Logs no servo angles.
inline LogSeries SimulateMultirotor(const robot::Robot& truth, const SimOptions& o) {
  const MultirotorPlant plant(truth);
  const Eigen::Index nr = plant.rotors();
  const double m = plant.mass_kg(), g = plant.gravity();
  const double rate = 400.0, dt = 1.0 / rate;
  const std::size_t n = static_cast<std::size_t>(o.duration_s * rate);
  std::mt19937 rng(o.seed);
  std::normal_distribution<double> gauss(0.0, 1.0);
  Eigen::VectorXd x = plant.HoverState();
  LogSeries log;
  log.source = "simulated multirotor";
  LogRecorder recorder(n, nr, false);
  SimulatedImu imu;
  const ExcitationFlight flight(o.excitation, rng);
  Eigen::VectorXd u(nr);
  Eigen::Vector4d last_q = x.segment<4>(6);
  Eigen::Vector3d last_v = x.segment<3>(3);
  for (std::size_t k = 0; k < n; ++k) {
    const double t = k * dt;
    const Eigen::Vector4d qk = x.segment<4>(6);
    const Eigen::Matrix3d R = dynamics::RotationFromQuaternion<double>(qk);
    const Eigen::Vector3d w = x.segment<3>(10);
    Eigen::Vector3d torque;
    double force = 0;
    flight.Command(t, R, w, x[2], x[5], plant.inertia(), m, g, &torque, &force);
    const Eigen::VectorXd F = plant.Allocate(force, torque);
    for (Eigen::Index i = 0; i < nr; ++i) {
      u[i] = dynamics::CommandForThrust(plant.rotor(), std::max(F[i], 0.0), plant.rotor().nominal_voltage_v);
    }
    Eigen::Vector3d g_meas, a_meas;
    imu.Measure(w, plant.SpecificForce_B(x, R), rng, gauss, &g_meas, &a_meas);
    const bool delayed = o.navigation_with_imu;
    recorder.Record(k, t, g_meas, a_meas, delayed ? last_q : qk, delayed ? last_v : Eigen::Vector3d(x.segment<3>(3)),
                    LoggedOutputs(u, truth.airframe, static_cast<int>(nr), truth.airframe.command_range[0]),
                    truth.battery.nominal_voltage_v);
    last_q = qk;
    last_v = x.segment<3>(3);
    for (int sub = 0; sub < 4; ++sub) {
      x = dynamics::Rk4Step(x, dt / 4, [&](const Eigen::VectorXd& s) { return plant.Derivative(s, u); });
      x.segment<4>(6).normalize();
    }
  }
  recorder.WriteTo(&log);
  log.motor_unit = truth.airframe.command_unit;
  return log;
}

#ifdef CAPSULE_SOURCE_DIR
// The shipped quadrotor file (robot/examples/quad_f450.yaml).
inline robot::Robot QuadPrior() {
  return robot::LoadRobot(std::string(CAPSULE_SOURCE_DIR) + "/robot/examples/quad_f450.yaml");
}

// The quadrotor truth: the shipped file perturbed (J_z below J_x + J_y, as in any
// body), COM 1 cm ahead of the rotors' centre.
inline robot::Robot QuadTruth() {
  robot::Robot r = QuadPrior();
  r.rotors.max_thrust_n *= 0.93;
  r.rotors.drag_torque_coeff_m *= 1.2;
  r.body.inertia_kg_m2 = {r.body.inertia_kg_m2[0] * 1.1, r.body.inertia_kg_m2[1] * 0.92, r.body.inertia_kg_m2[2] * 1.04};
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
    out << log.gyro_rad_s.t_s[k] << "," << formats::ToString(static_cast<formats::Mode>(static_cast<int>(log.mode.values(i, 0))));
    for (const TimeSeries* s : {&log.gyro_rad_s, &log.accel_mps2, &log.attitude_wxyz, &log.velocity_mps,
                                &log.motor_cmd, &log.servo_rad, &log.battery_v}) {
      for (int c = 0; c < s->dims(); ++c) out << "," << s->values(i, c);
    }
    out << "\n";
  }
}

}  // namespace capsule::sysid::testing
