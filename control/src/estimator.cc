#include "capsule/control/estimator.h"

#include <algorithm>
#include <cmath>

namespace capsule::control {
namespace {

constexpr double kMaxSpecificForceMismatchMps2 = 2.0;
// Above this body rate the correction waits: the motion capture's filtered acceleration
// lags the COM's (6 cm from the axle, it swings with the pitch during a transition), and
// over the short spells of fast turning the gyro alone is the better reference.
constexpr double kMaxCorrectionRateRadS = 1.0;

// q (x) exp(rotation vector phi / 2): q turned by phi (rad) about its own body axes.
Vec4<double> TurnInBody(const Vec4<double>& q, const Vec3<double>& phi_B) {
  const double angle = phi_B.norm();
  if (angle < 1e-15) return q;
  const Vec3<double> axis = phi_B / angle;
  const Vec4<double> dq(std::cos(angle / 2), std::sin(angle / 2) * axis[0], std::sin(angle / 2) * axis[1],
                        std::sin(angle / 2) * axis[2]);
  return dynamics::QuaternionProduct<double>(q, dq).normalized();
}

double Yaw(const Vec4<double>& q) { return dynamics::YawPitchRollFromQuaternion(q)[0]; }

}  // namespace

Estimator::Estimator(const EstimatorParams& p, double dt_s, const Vec3<double>& p_W, const Vec3<double>& v_W,
                     const Vec4<double>& q_WB)
    : gains_(p.gains),
      dt_s_(dt_s),
      mocap_noise_m_(p.mocap_noise_m),
      delay_steps_(static_cast<int>(std::lround(p.mocap_delay_s / dt_s))),
      q_WB_(q_WB.normalized()) {
  state_.row(0) = p_W.transpose();
  state_.row(1) = v_W.transpose();
  state_.row(2).setZero();
  // Converged at rest: the measurement's variance in position, small in the rates.
  const double sigma = std::max(mocap_noise_m_, 1e-4);
  covariance_ = Mat3x3::Zero();
  covariance_.diagonal() << sigma * sigma, 1e-4, 1e-2;
  history_.assign(delay_steps_ + 1, Past{Vec3<double>(0, 0, robot::kGravity), q_WB_, 0.0});
}

Estimator::Mat3x3 Estimator::Transition(double T) {
  Mat3x3 F;
  F << 1, T, T * T / 2, 0, 1, T, 0, 0, 1;
  return F;
}

Vec3<double> Estimator::Position_W() const {
  return (Transition(t_now_s_ - t_filter_s_).row(0) * state_).transpose();
}

Vec3<double> Estimator::Velocity_W() const {
  return (Transition(t_now_s_ - t_filter_s_).row(1) * state_).transpose();
}

Vec3<double> Estimator::Acceleration_W() const { return state_.row(2).transpose(); }

void Estimator::PositionUpdate(const MocapSample& m) {
  // Predict from the filter's time to the sample's (a sample never precedes the last one).
  const double T = std::max(0.0, m.t_s - t_filter_s_);
  const Mat3x3 F = Transition(T);
  Mat3x3 Q;
  const double T2 = T * T, T3 = T2 * T;
  Q << T3 * T2 / 20, T2 * T2 / 8, T3 / 6, T2 * T2 / 8, T3 / 3, T2 / 2, T3 / 6, T2 / 2, T;
  state_ = F * state_;
  covariance_ = F * covariance_ * F.transpose() + gains_.jerk_noise_m2_s5 * Q;
  t_filter_s_ = std::max(t_filter_s_, m.t_s);
  // Update with the position: h = (1, 0, 0), the same gain for each axis.
  const double s = covariance_(0, 0) + mocap_noise_m_ * mocap_noise_m_;
  const Eigen::Vector3d K = covariance_.col(0) / s;
  const Eigen::RowVector3d innovation = m.p_W.transpose() - state_.row(0);
  state_ += K * innovation;
  covariance_ -= K * covariance_.row(0);
}

void Estimator::HeadingUpdate(const MocapSample& m) {
  // The attitude the filter had when the sample was taken (the history's nearest step).
  const Past* nearest = &history_[0];
  for (const Past& p : history_) {
    if (std::abs(p.t_s - m.t_s) < std::abs(nearest->t_s - m.t_s)) nearest = &p;
  }
  const double error = dynamics::WrapAngle(m.yaw_rad - Yaw(nearest->q_WB));
  const dynamics::Mat3<double> R = dynamics::RotationFromQuaternion<double>(q_WB_);
  const Vec3<double> z_B = R.transpose() * Vec3<double>(0, 0, 1);
  q_WB_ = TurnInBody(q_WB_, gains_.heading_gain * error * z_B);
  bias_B_ -= gains_.heading_bias_gain_rad_s * error * z_B;
}

void Estimator::AddMocap(const MocapSample& sample) {
  PositionUpdate(sample);
  HeadingUpdate(sample);
}

void Estimator::Update(double t_s, const Vec3<double>& gyro_B, const Vec3<double>& accel_B) {
  t_now_s_ = t_s;
  gyro_B_ = gyro_B;
  // The accelerometer's correction, from the step t_d ago: the oldest in the history
  // after this step's sample is stored.
  history_[head_] = Past{accel_B, q_WB_, t_s};
  head_ = (head_ + 1) % history_.size();
  const Past& past = history_[head_];
  Vec3<double> e = Vec3<double>::Zero();
  const Vec3<double> f_W = Acceleration_W() + Vec3<double>(0, 0, robot::kGravity);
  const double f_measured = past.accel_B.norm();
  // Near free fall the specific force's direction says nothing, and a sample whose size
  // disagrees with the estimate's (a wheel's jolt at a step or the foot of a ramp, which
  // the motion capture's filtered acceleration does not follow) would turn the attitude
  // the wrong way: no correction from either, nor while the body turns fast.
  const bool consistent = std::abs(f_measured - f_W.norm()) < kMaxSpecificForceMismatchMps2 &&
                          (gyro_B - bias_B_).norm() < kMaxCorrectionRateRadS;
  if (consistent && f_measured > 0.2 * robot::kGravity && f_W.norm() > 0.2 * robot::kGravity) {
    const Vec3<double> f_hat = dynamics::RotationFromQuaternion<double>(past.q_WB).transpose() * f_W;
    e = (past.accel_B / f_measured).cross(f_hat.normalized());
  }
  q_WB_ = TurnInBody(q_WB_, (gyro_B - bias_B_ + gains_.accel_gain_1_s * e) * dt_s_);
  bias_B_ -= gains_.gyro_bias_gain_1_s2 * e * dt_s_;
}

}  // namespace capsule::control
