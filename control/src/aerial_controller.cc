#include "capsule/control/aerial_controller.h"

#include "capsule/dynamics/aerial_model.h"

#include <algorithm>
#include <cmath>

namespace capsule::control {
namespace {

constexpr double kDegToRad = M_PI / 180;
constexpr double kRateDerivativeCutoffHz = 40;

Vec3<double> FromArray(const std::array<double, 3>& a) { return Vec3<double>(a[0], a[1], a[2]); }

// q_WB of the rotation whose columns are (x_d, y_d, z_d).
Vec4<double> QuaternionFromRotation(const dynamics::Mat3<double>& R) {
  Eigen::Quaterniond q(R);
  q.normalize();
  return Vec4<double>(q.w(), q.x(), q.y(), q.z());
}

}  // namespace

AerialController::AerialController(const AerialControllerParams& p, double dt_s)
    : gains_(p.gains),
      mass_kg_(p.mass_kg),
      dt_s_(dt_s),
      mixer_(p.mixer),
      rotor_(p.rotor),
      max_tilt_tan_(std::tan(p.gains.max_tilt_deg * kDegToRad)),
      inertia_kg_m2_(p.inertia_kg_m2),
      assembly_inertia_kg_m2_(p.assembly_inertia_kg_m2),
      derivative_filter_gain_(1 - std::exp(-2 * M_PI * kRateDerivativeCutoffHz * dt_s)) {}

void AerialController::Reset() {
  velocity_integral_.setZero();
  rate_integral_.setZero();
  rate_derivative_.setZero();
  last_rate_error_.reset();
}

Vec3<double> AerialController::AttitudeLaw(const Vec4<double>& q_d, const Vec4<double>& q) const {
  Vec4<double> q_e = dynamics::QuaternionProduct<double>(dynamics::QuaternionConjugate<double>(q_d), q);
  if (q_e[0] < 0) q_e = -q_e;  // the short way round
  const Vec3<double> eps = q_e.tail<3>();
  const double s = eps.norm();
  const double phi = 2 * std::atan2(s, q_e[0]);
  const double scale = s > 1e-9 ? phi / std::sin(phi / 2) : 2.0;
  return -FromArray(gains_.attitude_p_1_s).cwiseProduct(scale * eps);
}

Vec3<double> AerialController::MomentumRate_B(const NavigationEstimate& est) const {
  Vec3<double> h = inertia_kg_m2_.cwiseProduct(est.w_B);
  h[1] += assembly_inertia_kg_m2_ * (est.tilt_rate_rad_s[0] + est.tilt_rate_rad_s[1]);
  for (int i = 0; i < 2; ++i) {
    const double th = est.tilt_rad[i];
    h += dynamics::SpinDirection(i) * rotor_.spin_inertia_kg_m2 * est.rotor_speed_rad_s[i] *
         Vec3<double>(std::sin(th), 0, std::cos(th));
  }
  return h.cwiseQuotient(inertia_kg_m2_);
}

AerialCommand AerialController::Update(const AerialReference& ref, const NavigationEstimate& est) {
  const Vec3<double> kp = FromArray(gains_.position_p_1_s);
  const Vec3<double> kv = FromArray(gains_.velocity_p_1_s);
  const Vec3<double> ki = FromArray(gains_.velocity_i_1_s2);
  const Vec3<double> g_W(0, 0, robot::kGravity);

  // Cascade: the position error adds to the velocity command, so the integral acts on
  // what the velocity loop misses (a velocity-error integral alone would remember the
  // starting point and fight the position loop).
  const Vec3<double> velocity_error = ref.v_W + kp.cwiseProduct(ref.p_W - est.p_W) - est.v_W;
  velocity_integral_ += velocity_error * dt_s_;
  // Anti-windup: the integral may ask for at most max_accel on each axis.
  for (int i = 0; i < 3; ++i) {
    if (ki[i] > 0) {
      const double limit = gains_.max_accel_mps2 / ki[i];
      velocity_integral_[i] = std::clamp(velocity_integral_[i], -limit, limit);
    }
  }
  Vec3<double> feedback = kv.cwiseProduct(velocity_error) + ki.cwiseProduct(velocity_integral_);
  const double horizontal = feedback.head<2>().norm();
  if (horizontal > gains_.max_accel_mps2) feedback.head<2>() *= gains_.max_accel_mps2 / horizontal;

  Vec3<double> f_W;
  Vec3<double> w_ff_B = Vec3<double>::Zero();
  if (ref.attitude) {
    const dynamics::Mat3<double> R_ff = dynamics::RotationFromQuaternion<double>(ref.attitude->q_WB);
    f_W = ref.attitude->thrust_n * R_ff.col(2) + mass_kg_ * feedback;
    w_ff_B = ref.attitude->w_B;
  } else {
    f_W = mass_kg_ * (ref.a_W + feedback + g_W);
  }
  // Never ask for thrust pointing down, and limit the tilt of the thrust vector.
  f_W[2] = std::max(f_W[2], 0.1 * mass_kg_ * robot::kGravity);
  const double max_tan = max_tilt_tan_;
  const double f_h = f_W.head<2>().norm();
  if (f_h > max_tan * f_W[2]) f_W.head<2>() *= max_tan * f_W[2] / f_h;

  const Vec3<double> z_d = f_W.normalized();
  const Vec3<double> x_c(std::cos(ref.yaw_rad), std::sin(ref.yaw_rad), 0);
  const Vec3<double> y_d = z_d.cross(x_c).normalized();
  const Vec3<double> x_d = y_d.cross(z_d);
  dynamics::Mat3<double> R_d;
  R_d << x_d, y_d, z_d;
  const dynamics::Mat3<double> R_WB = dynamics::RotationFromQuaternion<double>(est.q_WB);
  const double thrust = std::max(0.0, f_W.dot(R_WB.col(2)));
  return Allocate(QuaternionFromRotation(R_d), thrust, w_ff_B, est);
}

AerialCommand AerialController::UpdateAttitude(const Vec4<double>& q_d, double thrust_n,
                                               const Vec3<double>& w_ff_B, const NavigationEstimate& est) {
  return Allocate(q_d, thrust_n, w_ff_B, est);
}

AerialCommand AerialController::Allocate(const Vec4<double>& q_d, double thrust_n, const Vec3<double>& w_ff_B,
                                         const NavigationEstimate& est) {
  AerialCommand cmd;
  cmd.q_desired = q_d;
  Vec3<double> w_d = w_ff_B + AttitudeLaw(q_d, est.q_WB);
  const double w_norm = w_d.norm();
  if (w_norm > gains_.max_rate_rad_s) w_d *= gains_.max_rate_rad_s / w_norm;
  cmd.rate_desired_B = w_d;

  const Vec3<double> error = w_d - MomentumRate_B(est);
  const Vec3<double> limit = FromArray(gains_.rate_integral_limit_n_m);
  const Vec3<double> ki = FromArray(gains_.rate_i);
  rate_integral_ += error * dt_s_;
  for (int i = 0; i < 3; ++i) {
    if (ki[i] > 0) rate_integral_[i] = std::clamp(rate_integral_[i], -limit[i] / ki[i], limit[i] / ki[i]);
  }
  // Filtered derivative of the rate error.
  if (last_rate_error_) {
    rate_derivative_ += derivative_filter_gain_ * ((error - *last_rate_error_) / dt_s_ - rate_derivative_);
  }
  last_rate_error_ = error;
  dynamics::Wrench wrench;
  wrench.force_n = thrust_n;
  wrench.torque_n_m = FromArray(gains_.rate_p).cwiseProduct(error) + ki.cwiseProduct(rate_integral_) +
                      FromArray(gains_.rate_d).cwiseProduct(rate_derivative_);
  cmd.wrench_desired = wrench;

  const dynamics::MixerResult mix = dynamics::MixerAllocate(mixer_, wrench);
  cmd.saturated = mix.saturated;
  for (int i = 0; i < 2; ++i) {
    cmd.motor_cmd[i] = dynamics::CommandForThrust(rotor_, mix.actuators.thrust_n[i], est.battery_v);
    cmd.tilt_cmd_rad[i] = mix.actuators.tilt_rad[i];
  }
  return cmd;
}

}  // namespace capsule::control
