// A quadrotor hop as PX4 logs one, for the sysid tests: on the ground disarmed and armed
// at idle, a spool-up on the ground, lift-off, 12 s of excited flight, a descent, a
// touch-down and a spool-down on the ground. The plant is MultirotorPlant (simulated_log.h)
// on a spring-damper ground; the IMU is ICM20608-like (SimulatedImu).
//
// Written as a ULog the way PX4 writes one (ulog_writer.h): sensor_combined at 200 Hz (the
// mean of two 400 Hz IMU samples, as PX4 integrates them), vehicle_attitude at 100 Hz,
// vehicle_local_position at 50 Hz, actuator_outputs at 100 Hz with 8 outputs (the rotors
// on the airframe's four, the other four servo-like channels moving), battery_status at
// 10 Hz and vehicle_land_detected at 1 Hz and on change, its `landed` flag 0.6 s late at
// lift-off and 1.5 s late at touch-down (PX4's detector waits for low thrust and no
// motion); NED and FRD. Or as another tool's CSV: timestamps in microseconds, gyro in
// deg/s and accelerations in m/s^2 in FRD, the NED quaternion q0..q3, PWM u0..u3, no mode.
#pragma once

#include <cmath>
#include <cstdint>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "simulated_log.h"
#include "ulog_writer.h"

namespace capsule::sysid::testing {

struct HopOptions {
  unsigned seed = 5;
  double excitation_s = 12.0;  // of excited flight at 1.5 m
};

// The hop's times (s since the log's start).
struct HopTimeline {
  double arm_s = 1.0, spool_up_s = 2.0, climb_s = 3.5, excite_s = 5.5;
  double descend_s = 0, spool_down_s = 0, disarm_s = 0, end_s = 0;  // from the options
};

// What the flight controller measured and commanded, at 400 Hz.
struct HopRecord {
  std::vector<double> t_s;
  std::vector<Eigen::Vector3d> gyro_B, accel_B;  // the IMU (FLU)
  std::vector<Eigen::Vector4d> q_WB;
  std::vector<Eigen::Vector3d> p_W, v_W;
  std::vector<Eigen::VectorXd> outputs;          // 8 PWM outputs, us
  std::vector<bool> landed;                      // the land detector's flag
  std::vector<bool> on_ground;                   // truth: touching the ground
  double battery_v = 16.0;
  HopTimeline timeline;
};

// The quadrotor on the ground: a spring-damper under z = 0 (stiff, damped), friction
// against horizontal motion and a restoring torque towards level while in contact.
class GroundedQuad {
 public:
  explicit GroundedQuad(const robot::Robot& truth) : plant_(truth) {}
  const MultirotorPlant& plant() const { return plant_; }

  Eigen::VectorXd Derivative(const Eigen::VectorXd& x, const Eigen::VectorXd& u) const {
    Eigen::VectorXd dx = plant_.Derivative(x, u);
    const double z = x[2];
    if (z >= 0.0) return dx;
    const double m = plant_.mass_kg();
    const Eigen::Vector3d v = x.segment<3>(3), w = x.segment<3>(10);
    const double normal = std::max(0.0, -4000.0 * z - 120.0 * v[2]);
    dx.segment<3>(3) += Eigen::Vector3d(-6.0 * v[0], -6.0 * v[1], normal / m);
    // Level the body: roll and pitch from the quaternion, about the body axes.
    const Eigen::Matrix3d R = dynamics::RotationFromQuaternion<double>(Eigen::Vector4d(x.segment<4>(6)));
    const Eigen::Vector3d tilt(R(2, 1), -R(2, 0), 0.0);  // small-angle roll, pitch
    const Eigen::Vector3d torque = -0.6 * (normal / (m * 9.81)) * (40.0 * tilt + 3.0 * w);
    dx.segment<3>(10) += torque.cwiseQuotient(plant_.inertia());
    return dx;
  }

 private:
  MultirotorPlant plant_;
};

// The hop's times from the options.
inline HopTimeline HopTimelineOf(const HopOptions& o) {
  HopTimeline tl;
  tl.descend_s = tl.excite_s + o.excitation_s;
  tl.spool_down_s = tl.descend_s + 3.5;
  tl.disarm_s = tl.spool_down_s + 3.0;
  tl.end_s = tl.disarm_s + 1.0;
  return tl;
}

// The hop's pilot: idle, a ramp to 1.1 m g, the excited flight's height and attitude
// loops (its reference climbing from the ground, then descending into it), a ramp to zero.
class HopPilot {
 public:
  HopPilot(const HopTimeline& tl, const ExcitationFlight& flight, const MultirotorPlant& plant)
      : tl_(tl), flight_(flight), plant_(plant) {}

  // The collective force and the torque at t, the body at attitude R, rate w and state x;
  // touched_down once the body has come down after the excited flight.
  void Command(double t, bool touched_down, const Eigen::Matrix3d& R, const Eigen::Vector3d& w,
               const Eigen::VectorXd& x, Eigen::Vector3d* torque_out, double* force_out) {
    const double m = plant_.mass_kg(), g = plant_.gravity();
    Eigen::Vector3d torque = Eigen::Vector3d::Zero();
    double force = 0.0;
    if (t >= tl_.spool_up_s && t < tl_.spool_down_s) {
      flight_.Command(t, R, w, x[2], x[5], plant_.inertia(), m, g, &torque, &force);
      const bool excited = t >= tl_.excite_s && t < tl_.descend_s;
      if (!excited) {
        // Level, at the height of the climb or descent profile.
        const double z_ref = t < tl_.excite_s ? std::min(1.5, 1.5 * (t - tl_.climb_s) / (tl_.excite_s - tl_.climb_s))
                                              : 1.5 - 0.6 * (t - tl_.descend_s);
        const double roll = std::atan2(R(2, 1), R(2, 2)), pitch = std::asin(std::clamp(-R(2, 0), -1.0, 1.0));
        const Eigen::Vector3d J = plant_.inertia();
        torque = Eigen::Vector3d(J[0] * (-60 * roll - 12 * w[0]), J[1] * (-60 * pitch - 12 * w[1]), J[2] * (-8 * w[2]));
        force = m * (g + 4 * (z_ref - x[2]) - 3 * x[5]) / std::max(0.5, R(2, 2));
      }
      if (t < tl_.climb_s) force = std::min(force, 1.1 * m * g * (t - tl_.spool_up_s) / (tl_.climb_s - tl_.spool_up_s));
      if (touched_down) spool_down_force_ = force;
    } else if (t >= tl_.spool_down_s && t < tl_.disarm_s) {
      force = std::max(0.0, spool_down_force_ * (1.0 - (t - tl_.spool_down_s)));
    }
    *torque_out = torque;
    *force_out = force;
  }

 private:
  const HopTimeline& tl_;
  const ExcitationFlight& flight_;
  const MultirotorPlant& plant_;
  double spool_down_force_ = 0.0;  // the force at the touch-down, ramped to zero
};

// The 8 logged outputs (us): the rotors' commands u on the airframe's outputs (900 us
// disarmed, the command range's low end armed at idle), servo-like channels on the rest.
inline Eigen::VectorXd HopOutputs(const Eigen::VectorXd& u, const robot::Robot& truth, double t, bool armed,
                                  double force) {
  const double lo = truth.airframe.command_range[0];
  Eigen::VectorXd out = LoggedOutputs(u, truth.airframe, 8, 1500.0);
  for (int j = 0; j < 8; ++j) {
    const bool rotor = std::find(truth.airframe.motor_outputs.begin(), truth.airframe.motor_outputs.end(), j) !=
                       truth.airframe.motor_outputs.end();
    if (!rotor) out[j] = 1500.0 + 200.0 * std::sin(2 * M_PI * 0.3 * (j + 1) * t);  // servo-like channels
    if (rotor && !armed) out[j] = 900.0;                                            // PWM_MAIN_DISARM
    if (rotor && armed && force <= 0) out[j] = lo;                                  // armed idle
  }
  return out;
}

inline HopRecord FlyHop(const robot::Robot& truth, const HopOptions& o) {
  HopRecord rec;
  rec.timeline = HopTimelineOf(o);
  const HopTimeline& tl = rec.timeline;
  const GroundedQuad quad(truth);
  const MultirotorPlant& plant = quad.plant();
  const Eigen::Index nr = plant.rotors();
  const double m = plant.mass_kg(), g = plant.gravity(), dt = 1.0 / 400.0;
  std::mt19937 rng(o.seed);
  std::normal_distribution<double> gauss(0.0, 1.0);
  const ExcitationFlight flight(1.0, rng);
  HopPilot pilot(tl, flight, plant);
  SimulatedImu imu;
  Eigen::VectorXd x = plant.HoverState();
  x.segment(MultirotorPlant::kF, nr).setZero();
  x[2] = -m * g / 4000.0;  // resting on the ground spring
  Eigen::VectorXd u = Eigen::VectorXd::Zero(nr), dx = Eigen::VectorXd::Zero(x.size());
  double lifted_s = -1.0, touched_s = -1.0;
  bool landed = true;
  const std::size_t n = static_cast<std::size_t>(tl.end_s / dt);
  for (std::size_t k = 0; k < n; ++k) {
    const double t = static_cast<double>(k) * dt;
    const Eigen::Matrix3d R = dynamics::RotationFromQuaternion<double>(Eigen::Vector4d(x.segment<4>(6)));
    const Eigen::Vector3d w = x.segment<3>(10);
    const bool touching = x[2] < 0.0;
    if (!touching && lifted_s < 0 && t > tl.spool_up_s) lifted_s = t;
    if (touching && lifted_s > 0 && touched_s < 0 && t > tl.descend_s) touched_s = t;
    Eigen::Vector3d torque;
    double force = 0.0;
    pilot.Command(t, touched_s > 0, R, w, x, &torque, &force);
    const Eigen::VectorXd F = plant.Allocate(force, torque);
    for (Eigen::Index i = 0; i < nr; ++i) {
      u[i] = force > 0 ? dynamics::CommandForThrust(plant.rotor(), std::max(F[i], 0.0), plant.rotor().nominal_voltage_v)
                       : 0.0;
    }
    // The accelerometer reads R^T (a + g z_W), the ground's push included.
    dx = quad.Derivative(x, u);
    const Eigen::Vector3d f_B = R.transpose() * (Eigen::Vector3d(dx.segment<3>(3)) + Eigen::Vector3d(0, 0, g));
    Eigen::Vector3d gyro, accel;
    imu.Measure(w, f_B, rng, gauss, &gyro, &accel);
    if (landed && lifted_s > 0 && t > lifted_s + 0.6) landed = false;
    if (!landed && touched_s > 0 && t > touched_s + 1.5) landed = true;
    const bool armed = t >= tl.arm_s && t < tl.disarm_s;
    rec.t_s.push_back(t);
    rec.gyro_B.push_back(gyro);
    rec.accel_B.push_back(accel);
    rec.q_WB.push_back(x.segment<4>(6));
    rec.p_W.push_back(x.segment<3>(0));
    rec.v_W.push_back(x.segment<3>(3));
    rec.outputs.push_back(HopOutputs(u, truth, t, armed, force));
    rec.landed.push_back(landed);
    rec.on_ground.push_back(touching);
    for (int sub = 0; sub < 4; ++sub) {
      x = dynamics::Rk4Step(x, dt / 4, [&](const Eigen::VectorXd& s) { return quad.Derivative(s, u); });
      x.segment<4>(6).normalize();
    }
  }
  rec.battery_v = truth.battery.nominal_voltage_v;
  return rec;
}

// C = diag(1, -1, -1): FLU -> FRD and z-up W -> NED (as px4_log_series.h).
inline Eigen::Vector3d Frd(const Eigen::Vector3d& v) { return {v[0], -v[1], -v[2]}; }
inline Eigen::Vector4d NedQuaternion(const Eigen::Vector4d& q) { return {q[0], q[1], -q[2], -q[3]}; }

// The hop as PX4 writes it (see the header comment).
inline std::vector<std::uint8_t> Px4LikeUlog(const HopRecord& rec, const robot::Robot& truth) {
  UlogWriter w;
  const std::uint64_t t0 = 1000000;  // the writer's start time, us
  w.ParamInt("SYS_AUTOSTART", 4001);
  w.ParamInt("PWM_MAIN_MIN", static_cast<std::int32_t>(truth.airframe.command_range[0]));
  w.ParamInt("PWM_MAIN_MAX", static_cast<std::int32_t>(truth.airframe.command_range[1]));
  w.ParamInt("PWM_MAIN_DISARM", 900);
  w.Format("sensor_combined:uint64_t timestamp;float[3] gyro_rad;uint32_t gyro_integral_dt;"
           "int32_t accelerometer_timestamp_relative;float[3] accelerometer_m_s2;uint32_t accelerometer_integral_dt;"
           "uint8_t accelerometer_clipping;uint8_t[3] _padding0;");
  w.Format("vehicle_attitude:uint64_t timestamp;uint64_t timestamp_sample;float[4] q;");
  w.Format("vehicle_local_position:uint64_t timestamp;uint64_t timestamp_sample;bool xy_valid;bool z_valid;"
           "bool v_xy_valid;bool v_z_valid;float x;float y;float z;float vx;float vy;float vz;");
  w.Format("actuator_outputs:uint64_t timestamp;uint32_t noutputs;float[16] output;");
  w.Format("battery_status:uint64_t timestamp;float voltage_v;float current_a;");
  w.Format("vehicle_land_detected:uint64_t timestamp;bool landed;uint8_t[7] _padding0;");
  const char* topics[] = {"sensor_combined", "vehicle_attitude", "vehicle_local_position", "actuator_outputs",
                          "battery_status", "vehicle_land_detected"};
  for (std::uint16_t id = 0; id < 6; ++id) w.Subscribe(0, id, topics[id]);
  auto us = [&](double t) { return t0 + static_cast<std::uint64_t>(std::llround(t * 1e6)); };
  double last_land_s = -1e9;
  for (std::size_t k = 1; k < rec.t_s.size(); ++k) {
    const double t = rec.t_s[k];
    if (k % 2 == 1) {  // 200 Hz: the mean of the two IMU samples since the last
      const Eigen::Vector3d g = Frd(0.5 * (rec.gyro_B[k] + rec.gyro_B[k - 1]));
      const Eigen::Vector3d a = Frd(0.5 * (rec.accel_B[k] + rec.accel_B[k - 1]));
      w.Data(0, Packer().Add<std::uint64_t>(us(t)).Add<float>(g[0]).Add<float>(g[1]).Add<float>(g[2])
                    .Add<std::uint32_t>(5000).Add<std::int32_t>(0).Add<float>(a[0]).Add<float>(a[1]).Add<float>(a[2])
                    .Add<std::uint32_t>(5000).Add<std::uint8_t>(0).bytes());
    }
    if (k % 4 == 0) {  // 100 Hz
      const Eigen::Vector4d q = NedQuaternion(rec.q_WB[k]);
      w.Data(1, Packer().Add<std::uint64_t>(us(t)).Add<std::uint64_t>(us(t)).Add<float>(q[0]).Add<float>(q[1])
                    .Add<float>(q[2]).Add<float>(q[3]).bytes());
      Packer out;
      out.Add<std::uint64_t>(us(t)).Add<std::uint32_t>(8);
      for (int j = 0; j < 16; ++j) out.Add<float>(j < 8 ? static_cast<float>(rec.outputs[k][j]) : 0.0f);
      w.Data(3, out.bytes());
    }
    if (k % 8 == 0) {  // 50 Hz
      const Eigen::Vector3d p = Frd(rec.p_W[k]), v = Frd(rec.v_W[k]);
      w.Data(2, Packer().Add<std::uint64_t>(us(t)).Add<std::uint64_t>(us(t)).Add<std::uint8_t>(1).Add<std::uint8_t>(1)
                    .Add<std::uint8_t>(1).Add<std::uint8_t>(1).Add<float>(p[0]).Add<float>(p[1]).Add<float>(p[2])
                    .Add<float>(v[0]).Add<float>(v[1]).Add<float>(v[2]).bytes());
    }
    if (k % 40 == 0) {  // 10 Hz
      w.Data(4, Packer().Add<std::uint64_t>(us(t)).Add<float>(static_cast<float>(rec.battery_v)).Add<float>(-1.0f).bytes());
    }
    if (rec.landed[k] != rec.landed[k - 1] || t - last_land_s >= 1.0) {
      w.Data(5, Packer().Add<std::uint64_t>(us(t)).Add<std::uint8_t>(rec.landed[k] ? 1 : 0).Zeros(7).bytes());
      last_land_s = t;
    }
  }
  return w.bytes();
}

// The hop as another tool writes it: `timestamp` in microseconds since boot, gyro `gx..gz`
// in deg/s and `ax..az` in m/s^2 in FRD, the NED/FRD quaternion `q0..q3`, NED `vn, ve, vd`,
// the four rotors' PWM `u0..u3` (us), `vbat`; 200 Hz, no mode.
inline std::string OtherToolCsv(const HopRecord& rec, const robot::Robot& truth) {
  std::ostringstream out;
  out.precision(9);
  out << "timestamp,gx,gy,gz,ax,ay,az,q0,q1,q2,q3,vn,ve,vd,u0,u1,u2,u3,vbat\n";
  for (std::size_t k = 1; k < rec.t_s.size(); k += 2) {
    const Eigen::Vector3d g = Frd(0.5 * (rec.gyro_B[k] + rec.gyro_B[k - 1])) * 180.0 / M_PI;
    const Eigen::Vector3d a = Frd(0.5 * (rec.accel_B[k] + rec.accel_B[k - 1]));
    const Eigen::Vector4d q = NedQuaternion(rec.q_WB[k - k % 4]);
    const Eigen::Vector3d v = Frd(rec.v_W[k - k % 8]);
    out << static_cast<std::uint64_t>(1000000 + std::llround(rec.t_s[k] * 1e6));
    for (const double x : {g[0], g[1], g[2], a[0], a[1], a[2], q[0], q[1], q[2], q[3], v[0], v[1], v[2]}) out << "," << x;
    for (int i : truth.airframe.motor_outputs) out << "," << rec.outputs[k - k % 4][i];
    out << "," << rec.battery_v << "\n";
  }
  return out.str();
}

// The shipped quadrotor file with its rotors on outputs 4..7 of eight, PWM 1100..1900 us.
inline robot::Robot WithVtolOutputs(robot::Robot r) {
  r.airframe.motor_outputs = {4, 5, 6, 7};
  r.airframe.command_unit = robot::MotorCommandUnit::kPwmUs;
  r.airframe.command_range = {1100, 1900};
  return r;
}

}  // namespace capsule::sysid::testing
