// Building blocks shared by the flight and wheel problems (internal to capsule::ocp):
// trapezoidal defects of a model, per-knot path constraints, the integrated power cost,
// the time cost and the input-rate regularisation. Each is a ConstraintSet or CostTerm
// with its own sparsity and Jacobian; derivatives are Ceres Jets over templated functors.
//
// Variables: states X = [x_0; ...; x_N] (knot-major, NX each), inputs U = [u_0; ...; u_N]
// (NU each), the duration T (one). h = T / N.
#pragma once

#include <ceres/jet.h>

#include <Eigen/Core>

#include <string>
#include <utility>
#include <vector>

#include "capsule/ocp/problem.h"

namespace capsule::ocp::internal {

template <int NX, int NU>
struct KnotVariables {
  VariableHandle x, u, duration;
  int intervals;  // N
  int XCol(const Layout& l, int k, int i) const { return l.Offset(x) + k * NX + i; }
  int UCol(const Layout& l, int k, int j) const { return l.Offset(u) + k * NU + j; }
  // Column of entry i of z_k = [x_k; u_k].
  int ZCol(const Layout& l, int k, int i) const { return i < NX ? XCol(l, k, i) : UCol(l, k, i - NX); }
  int TCol(const Layout& l) const { return l.Offset(duration); }
};

// f(x_k, u_k) and its Jacobian d f / d [x_k; u_k] with Jets.
template <class Model>
void EvaluateModel(const Model& model, const double* x, const double* u, int k,
                   Eigen::Matrix<double, Model::kStates, 1>* f,
                   Eigen::Matrix<double, Model::kStates, Model::kStates + Model::kInputs>* jacobian) {
  constexpr int NX = Model::kStates, NU = Model::kInputs;
  if (jacobian == nullptr) {
    const Eigen::Matrix<double, NX, 1> xs = Eigen::Map<const Eigen::Matrix<double, NX, 1>>(x);
    const Eigen::Matrix<double, NU, 1> us = Eigen::Map<const Eigen::Matrix<double, NU, 1>>(u);
    *f = model(xs, us, k);
    return;
  }
  using Jet = ceres::Jet<double, NX + NU>;
  Eigen::Matrix<Jet, NX, 1> xj;
  Eigen::Matrix<Jet, NU, 1> uj;
  for (int i = 0; i < NX; ++i) xj[i] = Jet(x[i], i);
  for (int j = 0; j < NU; ++j) uj[j] = Jet(u[j], NX + j);
  const Eigen::Matrix<Jet, NX, 1> fj = model(xj, uj, k);
  for (int i = 0; i < NX; ++i) {
    (*f)[i] = fj[i].a;
    jacobian->row(i) = fj[i].v.transpose();
  }
}

// x_{k+1} - x_k - h/2 (f_k + f_{k+1}) = 0 for k = 0..N-1.
template <class Model>
class TrapezoidDefects : public ConstraintSet {
 public:
  static constexpr int NX = Model::kStates, NU = Model::kInputs, NZ = NX + NU;
  TrapezoidDefects(Model model, KnotVariables<NX, NU> v, std::vector<std::string> state_names)
      : model_(std::move(model)), v_(v), names_(std::move(state_names)) {}

  std::string name() const override { return "dynamics defects"; }
  int size() const override { return v_.intervals * NX; }
  void Bounds(Eigen::Ref<Eigen::VectorXd> lo, Eigen::Ref<Eigen::VectorXd> hi) const override {
    lo.setZero();
    hi.setZero();
  }
  void Evaluate(const VariableView& z, Eigen::Ref<Eigen::VectorXd> g) const override {
    const auto X = z(v_.x), U = z(v_.u);
    const double h = z(v_.duration)[0] / v_.intervals;
    Eigen::Matrix<double, NX, 1> f0, f1;
    EvaluateModel(model_, X.data(), U.data(), 0, &f0, nullptr);
    for (int k = 0; k < v_.intervals; ++k) {
      EvaluateModel(model_, X.data() + (k + 1) * NX, U.data() + (k + 1) * NU, k + 1, &f1, nullptr);
      g.segment(k * NX, NX) = X.segment((k + 1) * NX, NX) - X.segment(k * NX, NX) - h / 2 * (f0 + f1);
      f0 = f1;
    }
  }
  std::vector<JacobianEntry> Structure(const Layout& l) const override {
    std::vector<JacobianEntry> e;
    e.reserve(static_cast<size_t>(size()) * (2 * NZ + 1));
    for (int k = 0; k < v_.intervals; ++k) {
      for (int i = 0; i < NX; ++i) {
        const int row = k * NX + i;
        for (int c = 0; c < NZ; ++c) e.push_back({row, v_.ZCol(l, k, c)});
        for (int c = 0; c < NZ; ++c) e.push_back({row, v_.ZCol(l, k + 1, c)});
        e.push_back({row, v_.TCol(l)});
      }
    }
    return e;
  }
  void Jacobian(const VariableView& z, double* values) const override {
    const auto X = z(v_.x), U = z(v_.u);
    const double T = z(v_.duration)[0];
    const double h = T / v_.intervals;
    Eigen::Matrix<double, NX, 1> f0, f1;
    Eigen::Matrix<double, NX, NZ> J0, J1;
    EvaluateModel(model_, X.data(), U.data(), 0, &f0, &J0);
    int n = 0;
    for (int k = 0; k < v_.intervals; ++k) {
      EvaluateModel(model_, X.data() + (k + 1) * NX, U.data() + (k + 1) * NU, k + 1, &f1, &J1);
      for (int i = 0; i < NX; ++i) {
        for (int c = 0; c < NZ; ++c) values[n++] = -h / 2 * J0(i, c) - (c == i ? 1.0 : 0.0);
        for (int c = 0; c < NZ; ++c) values[n++] = -h / 2 * J1(i, c) + (c == i ? 1.0 : 0.0);
        values[n++] = -(f0[i] + f1[i]) / (2 * v_.intervals);
      }
      f0 = f1;
      J0 = J1;
    }
  }
  RowInfo Describe(int row) const override {
    return {"defect " + names_.at(row % NX), row / NX};
  }

 private:
  Model model_;
  KnotVariables<NX, NU> v_;
  std::vector<std::string> names_;
};

// Per-knot path constraints lo_k <= c(x_k, u_k) <= hi_k, for the knots in [first, last].
// Fn: kRows; Depends() -> indices into [x; u]; template operator()(z (Jet/double array),
// knot, out); Bounds(knot, lo, hi); RowName(r).
template <class Fn, int NX, int NU>
class KnotConstraints : public ConstraintSet {
 public:
  static constexpr int NZ = NX + NU, R = Fn::kRows;
  KnotConstraints(std::string name, Fn fn, KnotVariables<NX, NU> v, int first, int last)
      : name_(std::move(name)), fn_(std::move(fn)), v_(v), first_(first), last_(last), depends_(fn_.Depends()) {}

  std::string name() const override { return name_; }
  int size() const override { return (last_ - first_ + 1) * R; }
  void Bounds(Eigen::Ref<Eigen::VectorXd> lo, Eigen::Ref<Eigen::VectorXd> hi) const override {
    for (int k = first_; k <= last_; ++k) {
      for (int r = 0; r < R; ++r) fn_.Bounds(k, r, &lo[(k - first_) * R + r], &hi[(k - first_) * R + r]);
    }
  }
  void Evaluate(const VariableView& z, Eigen::Ref<Eigen::VectorXd> g) const override {
    for (int k = first_; k <= last_; ++k) {
      double zk[NZ], out[R];
      Gather(z, k, zk);
      fn_(zk, k, out);
      for (int r = 0; r < R; ++r) g[(k - first_) * R + r] = out[r];
    }
  }
  std::vector<JacobianEntry> Structure(const Layout& l) const override {
    std::vector<JacobianEntry> e;
    for (int k = first_; k <= last_; ++k) {
      for (int r = 0; r < R; ++r) {
        for (int c : depends_) e.push_back({(k - first_) * R + r, v_.ZCol(l, k, c)});
      }
    }
    return e;
  }
  void Jacobian(const VariableView& z, double* values) const override {
    using Jet = ceres::Jet<double, NZ>;
    int n = 0;
    for (int k = first_; k <= last_; ++k) {
      double zk[NZ];
      Gather(z, k, zk);
      Jet zj[NZ], out[R];
      for (int i = 0; i < NZ; ++i) zj[i] = Jet(zk[i], i);
      fn_(zj, k, out);
      for (int r = 0; r < R; ++r) {
        for (int c : depends_) values[n++] = out[r].v[c];
      }
    }
  }
  RowInfo Describe(int row) const override { return {fn_.RowName(row % R), first_ + row / R}; }

 private:
  void Gather(const VariableView& z, int k, double* zk) const {
    const auto X = z(v_.x), U = z(v_.u);
    for (int i = 0; i < NX; ++i) zk[i] = X[k * NX + i];
    for (int j = 0; j < NU; ++j) zk[NX + j] = U[k * NU + j];
  }
  std::string name_;
  Fn fn_;
  KnotVariables<NX, NU> v_;
  int first_, last_;
  std::vector<int> depends_;
};

// integral of P(x, u) dt by the trapezoid rule: h sum_k w_k P_k, w = 1/2 at the ends.
// Fn: template operator()(z array, knot) -> scalar power (W).
template <class Fn, int NX, int NU>
class IntegratedPower : public CostTerm {
 public:
  static constexpr int NZ = NX + NU;
  IntegratedPower(Fn fn, KnotVariables<NX, NU> v) : fn_(std::move(fn)), v_(v) {}
  std::string name() const override { return "electrical energy"; }
  double Evaluate(const VariableView& z) const override {
    double sum = 0;
    for (int k = 0; k <= v_.intervals; ++k) {
      double zk[NZ];
      Gather(z, k, zk);
      sum += Weight(k) * fn_(zk, k);
    }
    return z(v_.duration)[0] / v_.intervals * sum;
  }
  void AddGradient(const VariableView& z, Eigen::Ref<Eigen::VectorXd> grad) const override {
    using Jet = ceres::Jet<double, NZ>;
    const Layout& l = z.layout();
    const double h = z(v_.duration)[0] / v_.intervals;
    double sum = 0;
    for (int k = 0; k <= v_.intervals; ++k) {
      double zk[NZ];
      Gather(z, k, zk);
      Jet zj[NZ];
      for (int i = 0; i < NZ; ++i) zj[i] = Jet(zk[i], i);
      const Jet p = fn_(zj, k);
      sum += Weight(k) * p.a;
      for (int c = 0; c < NZ; ++c) grad[v_.ZCol(l, k, c)] += h * Weight(k) * p.v[c];
    }
    grad[v_.TCol(l)] += sum / v_.intervals;
  }

 private:
  double Weight(int k) const { return k == 0 || k == v_.intervals ? 0.5 : 1.0; }
  void Gather(const VariableView& z, int k, double* zk) const {
    const auto X = z(v_.x), U = z(v_.u);
    for (int i = 0; i < NX; ++i) zk[i] = X[k * NX + i];
    for (int j = 0; j < NU; ++j) zk[NX + j] = U[k * NU + j];
  }
  Fn fn_;
  KnotVariables<NX, NU> v_;
};

// weight T (J/s x s).
class TimeCost : public CostTerm {
 public:
  TimeCost(VariableHandle duration, double weight) : duration_(duration), weight_(weight) {}
  std::string name() const override { return "time"; }
  double Evaluate(const VariableView& z) const override { return weight_ * z(duration_)[0]; }
  void AddGradient(const VariableView& z, Eigen::Ref<Eigen::VectorXd> grad) const override {
    grad[z.layout().Offset(duration_)] += weight_;
  }

 private:
  VariableHandle duration_;
  double weight_;
};

// sum_k sum_j w_j (u_{k+1,j} - u_{k,j})^2.
class InputRateCost : public CostTerm {
 public:
  InputRateCost(VariableHandle u, int inputs, Eigen::VectorXd weights)
      : u_(u), inputs_(inputs), weights_(std::move(weights)) {}
  std::string name() const override { return "input-rate regularisation"; }
  double Evaluate(const VariableView& z) const override {
    const auto U = z(u_);
    const int knots = static_cast<int>(U.size()) / inputs_;
    double sum = 0;
    for (int k = 0; k + 1 < knots; ++k) {
      for (int j = 0; j < inputs_; ++j) {
        const double d = U[(k + 1) * inputs_ + j] - U[k * inputs_ + j];
        sum += weights_[j] * d * d;
      }
    }
    return sum;
  }
  void AddGradient(const VariableView& z, Eigen::Ref<Eigen::VectorXd> grad) const override {
    const auto U = z(u_);
    const int o = z.layout().Offset(u_);
    const int knots = static_cast<int>(U.size()) / inputs_;
    for (int k = 0; k + 1 < knots; ++k) {
      for (int j = 0; j < inputs_; ++j) {
        const double d = U[(k + 1) * inputs_ + j] - U[k * inputs_ + j];
        grad[o + (k + 1) * inputs_ + j] += 2 * weights_[j] * d;
        grad[o + k * inputs_ + j] -= 2 * weights_[j] * d;
      }
    }
  }

 private:
  VariableHandle u_;
  int inputs_;
  Eigen::VectorXd weights_;
};

}  // namespace capsule::ocp::internal
