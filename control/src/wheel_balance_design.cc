#include "capsule/control/wheel_balance_design.h"

#include <unsupported/Eigen/MatrixFunctions>

#include <cmath>
#include <stdexcept>
#include <string>

namespace capsule::control {

double WheelBalanceSide(const dynamics::WheelParams<double>& p) {
  return std::cos(p.body_com_angle_rad) >= 0 ? 1.0 : -1.0;
}

WheelBalanceModel DiscreteWheelBalanceModel(const dynamics::WheelParams<double>& p, double dt_s) {
  const double r = p.wheel_radius_m, g = p.gravity_mps2;
  const double m_eff = p.total_mass_kg + 2 * p.wheel_inertia_kg_m2 / (r * r);
  // Linearised at the balance nearest the body's zero pitch: the COM straight above the
  // axle (delta' = 0) or, for a COM below it, straight below (delta' = pi), where the
  // coupling and gravity terms M_b l cos(delta') change sign.
  const double a = p.body_mass_kg * p.body_com_distance_m * WheelBalanceSide(p);
  const double i_p = p.body_pitch_inertia_kg_m2 + p.body_mass_kg * p.body_com_distance_m * p.body_com_distance_m;
  const double k2 = 2 * p.servo_gain_n_m_s;
  Eigen::Matrix2d mass;
  mass << m_eff, a, a, i_p;
  const Eigen::Matrix2d mass_inv = mass.inverse();
  const Eigen::Vector2d torque_dir(1 / r, -1);  // tau's share of the two equations
  // [v_dot, delta_ddot] = mass^-1 (torque_dir tau + [0, a g delta']), tau = k2 (u - v / r + delta_dot).
  const Eigen::Vector2d per_torque = mass_inv * torque_dir;
  const Eigen::Vector2d per_pitch = mass_inv * Eigen::Vector2d(0, a * g);
  Eigen::Matrix<double, 5, 5> c = Eigen::Matrix<double, 5, 5>::Zero();  // [A_c B_c; 0 0]
  c(0, 1) = 1;
  c(2, 3) = 1;
  for (int row = 0; row < 2; ++row) {
    const int i = row == 0 ? 1 : 3;
    c(i, 1) = -per_torque[row] * k2 / r;
    c(i, 2) = per_pitch[row];
    c(i, 3) = per_torque[row] * k2;
    c(i, 4) = per_torque[row] * k2;
  }
  const Eigen::Matrix<double, 5, 5> e = (c * dt_s).exp();
  WheelBalanceModel m;
  m.a = e.topLeftCorner<4, 4>();
  m.b = e.topRightCorner<4, 1>();
  return m;
}

std::array<std::complex<double>, 4> WheelBalancePoles(const robot::TerrestrialControl& t) {
  const double w = t.balance_natural_frequency_rad_s, zeta = t.balance_damping;
  const std::complex<double> root = std::sqrt(std::complex<double>(zeta * zeta - 1));
  return {w * (-zeta + root), w * (-zeta - root), -t.balance_decay_rates_1_s[0], -t.balance_decay_rates_1_s[1]};
}

Eigen::RowVector4d PlaceWheelBalancePoles(const WheelBalanceModel& model, const std::array<std::complex<double>, 4>& z) {
  // phi(x) = prod (x - z_i); its coefficients are real for conjugate pairs.
  std::array<std::complex<double>, 5> c{1.0, 0.0, 0.0, 0.0, 0.0};  // c[j]: coefficient of x^(4-j)
  for (int i = 0; i < 4; ++i) {
    for (int j = i + 1; j >= 1; --j) c[j] -= z[i] * c[j - 1];
  }
  Eigen::Matrix4d ctrb, phi = Eigen::Matrix4d::Zero(), power = Eigen::Matrix4d::Identity();
  for (int i = 0; i < 4; ++i) {
    ctrb.col(i) = power * model.b;
    power = power * model.a;
  }
  power.setIdentity();
  for (int j = 4; j >= 0; --j) {
    phi += c[j].real() * power;
    power = power * model.a;
  }
  const Eigen::FullPivLU<Eigen::Matrix4d> lu(ctrb);
  if (lu.rcond() < 1e-14) {
    throw std::invalid_argument("wheel balance design: the wheel model is not controllable (COM on the axle?)");
  }
  return Eigen::RowVector4d(0, 0, 0, 1) * lu.inverse() * phi;
}

WheelBalanceGains DesignWheelBalanceGains(const dynamics::WheelParams<double>& p, double dt_s,
                                          const std::array<std::complex<double>, 4>& s) {
  std::array<std::complex<double>, 4> z;
  for (int i = 0; i < 4; ++i) z[i] = std::exp(s[i] * dt_s);
  const Eigen::RowVector4d k = PlaceWheelBalancePoles(DiscreteWheelBalanceModel(p, dt_s), z);
  WheelBalanceGains g;
  g.pitch_p = -k[2];
  g.pitch_d = -k[3];
  g.velocity_gain_rad_per_mps = k[1] / k[2];
  g.velocity_i_rad_per_m = k[0] / k[2];
  return g;
}

std::vector<std::complex<double>> WheelBalanceClosedLoopEigenvalues(const WheelBalanceModel& model, double dt_s,
                                                                    const WheelBalanceGains& g, double pitch_i,
                                                                    int delay_steps) {
  // State [x (4), w, u(k-1), ..., u(k-d)]; e = delta' + K_v v + K_vi z,
  // u = K_p e + K_i w + K_d delta_dot, w(k+1) = w(k) + T e.
  const int n = 5 + delay_steps;
  Eigen::RowVector4d e_row(g.velocity_i_rad_per_m, g.velocity_gain_rad_per_mps, 1.0, 0.0);
  Eigen::RowVectorXd u_row = Eigen::RowVectorXd::Zero(n);
  u_row.head<4>() = g.pitch_p * e_row + Eigen::RowVector4d(0, 0, 0, g.pitch_d);
  u_row[4] = pitch_i;
  Eigen::MatrixXd cl = Eigen::MatrixXd::Zero(n, n);
  cl.topLeftCorner<4, 4>() = model.a;
  if (delay_steps == 0) {
    cl.topRows<4>() += model.b * u_row;
  } else {
    cl.block<4, 1>(0, n - 1) = model.b;  // the oldest command acts
    cl.row(5) = u_row;                   // the newest is stored
    for (int i = 6; i < n; ++i) cl(i, i - 1) = 1;
  }
  cl(4, 4) = 1;
  cl.block<1, 4>(4, 0) = dt_s * e_row;
  const Eigen::VectorXcd ev = cl.eigenvalues();
  return std::vector<std::complex<double>>(ev.data(), ev.data() + ev.size());
}

}  // namespace capsule::control
