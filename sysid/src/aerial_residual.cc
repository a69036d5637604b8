#include "capsule/sysid/aerial_residual.h"

#include <ceres/ceres.h>

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <memory>
#include <vector>

#include "aerial_cost.h"

namespace capsule::sysid {
namespace {

constexpr int kCols = kAerialJacobianColumns;

template <class T>
void Cross(const T* a, const T* b, T* out) {
  out[0] = a[1] * b[2] - a[2] * b[1];
  out[1] = a[2] * b[0] - a[0] * b[2];
  out[2] = a[0] * b[1] - a[1] * b[0];
}

// The residual of aerial_residual.h; z[j] == nullptr holds p_j at its prior.
template <class T>
void Residual(const AerialSample& s, const AerialResidualModel& model, const T* const* z, const T* bias, T* r) {
  auto value = [&](int j) {
    return z[j] == nullptr ? T(model.prior[j]) : T(model.prior[j]) + T(model.scale[j]) * z[j][0];
  };
  const T f_max = value(kMaxThrust);
  const T k = value(kQuadratic);
  const T w1 = f_max * (T(1) - k), w2 = f_max * k;
  const T d[3] = {-value(kComX), T(0), value(kHeight)};
  T force_B[3], lever_force[3], rotor_torque[3], drag_torque[3];
  for (int a = 0; a < 3; ++a) {
    force_B[a] = w1 * s.a1[a] + w2 * s.a2[a];
    lever_force[a] = w1 * s.t_a1[a] + w2 * s.t_a2[a];
    rotor_torque[a] = w1 * s.m1[a] + w2 * s.m2[a];
    drag_torque[a] = w1 * s.s1[a] + w2 * s.s2[a];
  }
  T d_x_force[3];
  Cross(d, lever_force, d_x_force);
  const T c_q = value(kDragTorque);
  T torque_B[3];
  for (int a = 0; a < 3; ++a) torque_B[a] = rotor_torque[a] + d_x_force[a] - c_q * drag_torque[a];
  const T drag = value(kDrag);
  const T rotor_drag = value(kRotorDrag), rotor_moment = value(kRotorDragMoment);
  for (int a = 0; a < 3; ++a) force_B[a] -= drag * T(s.v_B[a]) + rotor_drag * T(s.rd_e[a]);
  const T e[3] = {T(s.t_rd_e[0]), T(s.t_rd_e[1]), T(s.t_rd_e[2])};
  T lever[3];
  Cross(d, e, lever);
  for (int a = 0; a < 3; ++a) torque_B[a] -= rotor_drag * (T(s.rd_g[a]) + lever[a]) + rotor_moment * T(s.rd_h[a]);
  const T m = value(kMass) + T(s.payload_kg);
  for (int a = 0; a < 3; ++a) r[a] = (T(s.f[a]) - bias[a] - force_B[a] / m) / T(model.sigma_f);
  const T J[3] = {value(kJx), value(kJy), value(kJz)};
  const T gyro_torque[3] = {(J[2] - J[1]) * T(s.ww[0]), (J[0] - J[2]) * T(s.ww[1]), (J[1] - J[0]) * T(s.ww[2])};
  for (int a = 0; a < 3; ++a) {
    r[3 + a] = (T(s.wdot[a]) - (torque_B[a] - gyro_torque[a] - T(s.hr[a])) / J[a]) / T(model.sigma_w);
  }
}

// dr/dp of the residual above (p the parameters, not z), row-major 6 x kCols, the bias
// columns included; the caller scales the p columns to z.
void ParameterJacobian(const AerialSample& s, const std::array<double, kAerialUnknownCount>& p,
                       const AerialResidualModel& model, double* jac) {
  const double F = p[kMaxThrust], k = p[kQuadratic];
  const double w1 = F * (1 - k), w2 = F * k;
  double f0[3], df0_dF[3], df0_dk[3], dtau_dF[3], dtau_dk[3], drag_torque[3], ddt_dF[3], ddt_dk[3];
  double t_f0[3], dt_f0_dF[3], dt_f0_dk[3];  // the torque side's F_0
  double rotor_torque[3];
  for (int a = 0; a < 3; ++a) {
    f0[a] = w1 * s.a1[a] + w2 * s.a2[a];
    df0_dF[a] = (1 - k) * s.a1[a] + k * s.a2[a];
    df0_dk[a] = F * (s.a2[a] - s.a1[a]);
    t_f0[a] = w1 * s.t_a1[a] + w2 * s.t_a2[a];
    dt_f0_dF[a] = (1 - k) * s.t_a1[a] + k * s.t_a2[a];
    dt_f0_dk[a] = F * (s.t_a2[a] - s.t_a1[a]);
    rotor_torque[a] = w1 * s.m1[a] + w2 * s.m2[a];
    dtau_dF[a] = (1 - k) * s.m1[a] + k * s.m2[a];
    dtau_dk[a] = F * (s.m2[a] - s.m1[a]);
    drag_torque[a] = w1 * s.s1[a] + w2 * s.s2[a];
    ddt_dF[a] = (1 - k) * s.s1[a] + k * s.s2[a];
    ddt_dk[a] = F * (s.s2[a] - s.s1[a]);
  }
  const double d[3] = {-p[kComX], 0.0, p[kHeight]};
  const double c_q = p[kDragTorque], c_rd = p[kRotorDrag], c_rm = p[kRotorDragMoment];
  // The force the lever d acts on (the torque side's F_0 - c_rd e), and F_B.
  double lever_force[3], force[3];
  for (int a = 0; a < 3; ++a) {
    lever_force[a] = t_f0[a] - c_rd * s.t_rd_e[a];
    force[a] = f0[a] - c_rd * s.rd_e[a] - p[kDrag] * s.v_B[a];
  }
  double d_x_dF[3], d_x_dk[3], d_x_e[3];
  Cross(d, dt_f0_dF, d_x_dF);
  Cross(d, dt_f0_dk, d_x_dk);
  Cross(d, s.t_rd_e, d_x_e);
  double torque[3];
  double d_x_force[3];
  Cross(d, t_f0, d_x_force);
  for (int a = 0; a < 3; ++a) {
    torque[a] = rotor_torque[a] + d_x_force[a] - c_q * drag_torque[a] - c_rd * (s.rd_g[a] + d_x_e[a]) -
                c_rm * s.rd_h[a];
  }
  const double m = p[kMass] + s.payload_kg;
  for (int i = 0; i < 6 * kCols; ++i) jac[i] = 0.0;
  // r_f = (f - b - F_B / m) / sigma_f.
  const double cf = 1.0 / (m * model.sigma_f);
  for (int a = 0; a < 3; ++a) {
    double* row = jac + a * kCols;
    row[kMaxThrust] = -df0_dF[a] * cf;
    row[kQuadratic] = -df0_dk[a] * cf;
    row[kDrag] = s.v_B[a] * cf;
    row[kRotorDrag] = s.rd_e[a] * cf;
    row[kMass] = force[a] * cf / m;
    row[kAerialUnknownCount + a] = -1.0 / model.sigma_f;
  }
  // dtau/dp of the wrench parameters: dd/dH = z_B, dd/dc_x = -x_B.
  const double dtau_dH[3] = {-lever_force[1], lever_force[0], 0.0};
  const double dtau_dcx[3] = {0.0, lever_force[2], -lever_force[1]};
  const double J[3] = {p[kJx], p[kJy], p[kJz]};
  const double* ww = s.ww;
  const double gyro_torque[3] = {(J[2] - J[1]) * ww[0], (J[0] - J[2]) * ww[1], (J[1] - J[0]) * ww[2]};
  // d(w x J w)/dJ_b, column b.
  const double dG[3][3] = {{0.0, -ww[0], ww[0]}, {ww[1], 0.0, -ww[1]}, {-ww[2], ww[2], 0.0}};
  for (int a = 0; a < 3; ++a) {
    double* row = jac + (3 + a) * kCols;
    const double c = -1.0 / (J[a] * model.sigma_w);
    row[kMaxThrust] = c * (dtau_dF[a] + d_x_dF[a] - c_q * ddt_dF[a]);
    row[kQuadratic] = c * (dtau_dk[a] + d_x_dk[a] - c_q * ddt_dk[a]);
    row[kDragTorque] = c * -drag_torque[a];
    row[kHeight] = c * dtau_dH[a];
    row[kComX] = c * dtau_dcx[a];
    row[kRotorDrag] = c * -(s.rd_g[a] + d_x_e[a]);
    row[kRotorDragMoment] = c * -s.rd_h[a];
    for (int b = 0; b < 3; ++b) {
      double v = dG[a][b] / J[a];
      if (a == b) v += (torque[a] - gyro_torque[a] - s.hr[a]) / (J[a] * J[a]);
      row[kJx + b] = v / model.sigma_w;
    }
  }
}

template <int kUnknowns>
struct AutoDiffResidual;

// The functor of ceres::AutoDiffCostFunction: one scalar block per unknown of the solve
// (the rotor drag's two only with kUnknowns == kAerialUnknownCount), then the bias.
template <>
struct AutoDiffResidual<kAerialUnknownCount - 2> {
  const AerialSample* s;
  const AerialResidualModel* model;
  template <class T>
  bool operator()(const T* fmax, const T* kq, const T* cq, const T* jx, const T* jy, const T* jz, const T* h,
                  const T* cx, const T* cd, const T* mass, const T* bias, T* r) const {
    const T* z[kAerialUnknownCount] = {fmax, kq, cq, jx, jy, jz, h, cx, cd, nullptr, nullptr, mass};
    Residual(*s, *model, z, bias, r);
    return true;
  }
};

template <>
struct AutoDiffResidual<kAerialUnknownCount> {
  const AerialSample* s;
  const AerialResidualModel* model;
  template <class T>
  bool operator()(const T* fmax, const T* kq, const T* cq, const T* jx, const T* jy, const T* jz, const T* h,
                  const T* cx, const T* cd, const T* crd, const T* crm, const T* mass, const T* bias, T* r) const {
    const T* z[kAerialUnknownCount] = {fmax, kq, cq, jx, jy, jz, h, cx, cd, crd, crm, mass};
    Residual(*s, *model, z, bias, r);
    return true;
  }
};

// The written-out Jacobian as a Ceres cost function, with the same blocks as the
// automatic one.
class AerialCost final : public ceres::CostFunction {
 public:
  AerialCost(const AerialSample* s, const AerialResidualModel* model, bool rotor_drag)
      : s_(s), model_(model), rotor_drag_(rotor_drag) {
    set_num_residuals(6);
    std::vector<std::int32_t>* sizes = mutable_parameter_block_sizes();
    sizes->assign(rotor_drag ? kAerialUnknownCount : kAerialUnknownCount - 2, 1);
    sizes->push_back(3);
  }

  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override {
    double z[kAerialUnknownCount] = {};
    int block = 0;
    for (int j = 0; j < kAerialUnknownCount; ++j) {
      if (InBlocks(j)) z[j] = parameters[block++][0];
    }
    const double* bias = parameters[block];
    if (jacobians == nullptr) {
      EvaluateAerialResidual(*s_, *model_, z, bias, residuals, nullptr);
      return true;
    }
    double jac[6 * kCols];
    EvaluateAerialResidual(*s_, *model_, z, bias, residuals, jac);
    block = 0;
    for (int j = 0; j < kAerialUnknownCount; ++j) {
      if (!InBlocks(j)) continue;
      if (jacobians[block] != nullptr) {
        for (int row = 0; row < 6; ++row) jacobians[block][row] = jac[row * kCols + j];
      }
      ++block;
    }
    if (jacobians[block] != nullptr) {
      for (int row = 0; row < 6; ++row) {
        for (int c = 0; c < 3; ++c) jacobians[block][row * 3 + c] = jac[row * kCols + kAerialUnknownCount + c];
      }
    }
    return true;
  }

 private:
  bool InBlocks(int j) const { return rotor_drag_ || (j != kRotorDrag && j != kRotorDragMoment); }

  const AerialSample* s_;
  const AerialResidualModel* model_;
  bool rotor_drag_;
};

}  // namespace

std::vector<double> AveragingWeights(int half_width) {
  const int n = half_width;
  // The derivative is sum_m K_m (w_m - w_m-1) / dt over the steps m = -N+1..N (from
  // sample m - 1 to m), K_m = sum_{j >= m} j / sum_j j^2 for m >= 1, K_m = K_1-m below:
  // the kernel's weights of each step's mean of w_dot. The trapezoid of each step's mean
  // puts half of K_m on each end.
  double sum_j2 = 0.0;
  for (int j = -n; j <= n; ++j) sum_j2 += j * j;
  auto step_weight = [&](int m) {
    const int a = m >= 1 ? m : 1 - m;
    double k = 0.0;
    for (int j = a; j <= n; ++j) k += j;
    return k / sum_j2;
  };
  std::vector<double> w(static_cast<std::size_t>(2 * n + 1), 0.0);
  for (int m = -n + 1; m <= n; ++m) {
    w[static_cast<std::size_t>(m - 1 + n)] += 0.5 * step_weight(m);
    w[static_cast<std::size_t>(m + n)] += 0.5 * step_weight(m);
  }
  return w;
}

void EvaluateAerialResidual(const AerialSample& s, const AerialResidualModel& model, const double* z,
                            const double* bias, double* r, double* jacobian) {
  const double* zp[kAerialUnknownCount];
  for (int j = 0; j < kAerialUnknownCount; ++j) zp[j] = z + j;
  Residual(s, model, zp, bias, r);
  if (jacobian == nullptr) return;
  std::array<double, kAerialUnknownCount> p{};
  for (int j = 0; j < kAerialUnknownCount; ++j) p[j] = model.prior[j] + model.scale[j] * z[j];
  ParameterJacobian(s, p, model, jacobian);
  for (int row = 0; row < 6; ++row) {
    for (int j = 0; j < kAerialUnknownCount; ++j) jacobian[row * kCols + j] *= model.scale[j];
  }
}

void EvaluateAerialResidualAutoDiff(const AerialSample& s, const AerialResidualModel& model, const double* z,
                                    const double* bias, double* r, double* jacobian) {
  std::unique_ptr<ceres::CostFunction> cost(NewAerialCost(&s, &model, true, false));
  std::vector<const double*> blocks;
  for (int j = 0; j < kAerialUnknownCount; ++j) blocks.push_back(z + j);
  blocks.push_back(bias);
  if (jacobian == nullptr) {
    cost->Evaluate(blocks.data(), r, nullptr);
    return;
  }
  double columns[kAerialUnknownCount][6];
  double bias_block[6 * 3];
  double* jacobians[kAerialUnknownCount + 1];
  for (int j = 0; j < kAerialUnknownCount; ++j) jacobians[j] = columns[j];
  jacobians[kAerialUnknownCount] = bias_block;
  cost->Evaluate(blocks.data(), r, jacobians);
  for (int row = 0; row < 6; ++row) {
    for (int j = 0; j < kAerialUnknownCount; ++j) jacobian[row * kCols + j] = columns[j][row];
    for (int c = 0; c < 3; ++c) jacobian[row * kCols + kAerialUnknownCount + c] = bias_block[row * 3 + c];
  }
}

ceres::CostFunction* NewAerialCost(const AerialSample* s, const AerialResidualModel* model, bool rotor_drag,
                                   bool analytic) {
  if (analytic) return new AerialCost(s, model, rotor_drag);
  if (rotor_drag) {
    return new ceres::AutoDiffCostFunction<AutoDiffResidual<kAerialUnknownCount>, 6, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1,
                                           1, 1, 3>(new AutoDiffResidual<kAerialUnknownCount>{s, model});
  }
  return new ceres::AutoDiffCostFunction<AutoDiffResidual<kAerialUnknownCount - 2>, 6, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1,
                                         3>(new AutoDiffResidual<kAerialUnknownCount - 2>{s, model});
}

}  // namespace capsule::sysid
