// The onboard estimator: what the controllers know of the robot's state (paper II-B: a
// Kalman filter updates the attitude at 400 Hz on the STM32F427 from the ICM20608; the
// paper flies by remote control and names no position source, so capsule's position loop
// takes one from a motion-capture system, robot file `sim.mocap_*`).
//
// Frames and units: W world (z up), B body at the COM (FLU); SI units.
// Inputs, at the control rate (step dt): the gyro w_m (rad/s, in B) and the accelerometer
// f_m (m/s^2, in B, the specific force R_WB^T (a_W + g z_W)); at the motion capture's
// rate: the COM position p_m (m, in W) and the heading psi_m (rad), both measured t_d
// before they arrive.
//
// Position and velocity: per axis of W (the same model and noise for each), a Kalman
// filter on the motion capture alone, state (p, v, a) driven by white jerk of spectral
// density q_j:
//   x_k+1 = F(T) x_k + w_k,  F(T) = [1 T T^2/2; 0 1 T; 0 0 1],
//   Q(T) = q_j [T^5/20 T^4/8 T^3/6; T^4/8 T^3/3 T^2/2; T^3/6 T^2/2 T],
//   z_k = p + n_k,  n_k ~ N(0, sigma_m^2),
// updated at each sample's own time t_m and extrapolated to now by F(t - t_m): the model
// has no input, so this is exact and the delay needs no replay.
// Attitude: a complementary filter (Mahony et al. 2008, explicit form, on the unit
// quaternion q of R_WB):
//   w_hat = w_m - b,   q_dot = 1/2 q * (0, w_hat + k_a e),   b_dot = -k_b e,
//   e = f_m / |f_m| x f_hat / |f_hat|,   f_hat = R(q)^T (a_hat_W + g z_W),
// with a_hat_W the position filter's acceleration, so that the tilt's reference is the
// specific force's direction, not gravity's, and holds while the robot accelerates. The
// two sides of e are taken t_d ago (accelerometer and attitude from a short history),
// the time the position filter's acceleration refers to. The correction pauses near free
// fall, when |f_m| and |f_hat| disagree by more than 2 m/s^2 (a wheel's jolt), and while
// |w_hat| exceeds 1 rad/s (the filtered acceleration lags a fast swing). The heading, which the
// accelerometer cannot see: at each motion-capture sample the error e_psi = psi_m -
// psi_hat(t_m) is turned out by the fraction k_psi about z_W, and the gyro's bias along
// z_W moves by -k_psi,b e_psi.
// The estimator starts at the true state (the robot at rest, converged), with zero bias.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "capsule/control/aerial_controller.h"
#include "capsule/control/params.h"

namespace capsule::control {

// One motion-capture sample as it arrives (measured at t_s).
struct MocapSample {
  double t_s = 0;
  Vec3<double> p_W = Vec3<double>::Zero();  // COM, m
  double yaw_rad = 0;
};

class Estimator {
 public:
  // `dt_s`: the control period; the initial state is the estimate's until the filters move it.
  Estimator(const EstimatorParams& params, double dt_s, const Vec3<double>& p_W, const Vec3<double>& v_W,
            const Vec4<double>& q_WB);

  // A motion-capture sample that arrived (before this step's Update).
  void AddMocap(const MocapSample& sample);
  // One control step at time t_s with the IMU's sample: the estimate at t_s, then the
  // attitude carried over the step.
  void Update(double t_s, const Vec3<double>& gyro_B, const Vec3<double>& accel_B);

  // The estimate at the last Update's time.
  Vec3<double> Position_W() const;
  Vec3<double> Velocity_W() const;
  Vec3<double> Acceleration_W() const;
  const Vec4<double>& Attitude_WB() const { return q_WB_; }
  Vec3<double> BodyRate_B() const { return gyro_B_ - bias_B_; }
  const Vec3<double>& GyroBias_B() const { return bias_B_; }

 private:
  using Mat3x3 = Eigen::Matrix3d;
  void PositionUpdate(const MocapSample& m);
  void HeadingUpdate(const MocapSample& m);
  // F(T) for the (p, v, a) model.
  static Mat3x3 Transition(double T);

  robot::EstimatorGains gains_;
  double dt_s_;
  double mocap_noise_m_;
  int delay_steps_;
  // Position filter: per-axis states (rows p, v, a; columns x, y, z) at time t_filter_s_,
  // one covariance shared by the three axes (same model, same noise).
  Eigen::Matrix3d state_;
  Mat3x3 covariance_;
  double t_filter_s_ = 0;
  double t_now_s_ = 0;
  // Attitude filter.
  Vec4<double> q_WB_;
  Vec3<double> bias_B_ = Vec3<double>::Zero();
  Vec3<double> gyro_B_ = Vec3<double>::Zero();
  // The last delay_steps_ + 1 steps' accelerometer samples and attitudes (ring buffer).
  struct Past {
    Vec3<double> accel_B = Vec3<double>::Zero();
    Vec4<double> q_WB = Vec4<double>(1, 0, 0, 0);
    double t_s = 0;
  };
  std::vector<Past> history_;
  size_t head_ = 0;
};

}  // namespace capsule::control
