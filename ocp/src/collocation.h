// Building blocks shared by the flight and wheel problems (internal to capsule::ocp):
// trapezoidal defects of a model, per-knot path constraints, the integrated power cost,
// the time cost and the input-rate regularisation. Each is a ConstraintSet or CostTerm
// with its own sparsity and Jacobian; derivatives are Ceres Jets over templated functors,
// second derivatives nested Jets (second_order.h) over each functor's nonlinear inputs,
// unless a model brings its own (Jacobian, WeightedHessian, PowerHessian: closed forms
// in flight.cc and wheel.cc, checked by ocp_jacobian_test).
//
// Variables: states X = [x_0; ...; x_N] (knot-major, NX each), inputs U = [u_0; ...; u_N]
// (NU each), the duration T (one). h = T / N.
#pragma once

#include <ceres/jet.h>

#include <Eigen/Core>

#include <algorithm>
#include <array>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "capsule/ocp/problem.h"
#include "second_order.h"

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

// Throws std::invalid_argument, naming the segment (`what`: "flight", "wheel"), unless
// it has at least two waypoints, three knots and a positive nominal duration.
inline void CheckSegmentSpec(const std::string& what, size_t waypoints, int knots, double nominal_duration_s) {
  if (waypoints < 2) throw std::invalid_argument(what + " segment: fewer than two waypoints");
  if (knots < 3) throw std::invalid_argument(what + " segment: fewer than three knots");
  if (!(nominal_duration_s > 0)) throw std::invalid_argument(what + " segment: nominal duration must be > 0");
}

// A variable set of `size` entries, its bounds and initial values to be filled.
inline VariableSet SizedVariables(const std::string& name, int size) {
  return {name, Eigen::VectorXd(size), Eigen::VectorXd(size), Eigen::VectorXd(size)};
}

// The free final time T: starts at the warm start's nominal T0, within [T0 / 4, 4 T0].
inline VariableSet DurationVariable(double nominal_duration_s) {
  const double T0 = nominal_duration_s;
  return {"duration", Eigen::VectorXd::Constant(1, 0.25 * T0), Eigen::VectorXd::Constant(1, 4 * T0),
          Eigen::VectorXd::Constant(1, T0)};
}

// The smooth rest-to-rest profile of the warm starts at knot k of N over T0: the share
// of the path covered, sigma = tau^2 (3 - 2 tau) with tau = k / N, and d sigma / dt.
struct RestToRest {
  double sigma, sigma_dot;
};
inline RestToRest RestToRestAt(int k, int N, double T0) {
  const double tau = static_cast<double>(k) / N;
  return {tau * tau * (3 - 2 * tau), 6 * tau * (1 - tau) / T0};
}

// The knots of z (FlightKnots, WheelKnots): t_k = T k / N, x_k, u_k.
template <int NX, int NU, class Knots>
void DecodeKnots(const Layout& layout, const KnotVariables<NX, NU>& v, const Eigen::VectorXd& z, Knots* out) {
  const VariableView view(layout, z.data());
  out->duration_s = view(v.duration)[0];
  const auto X = view(v.x), U = view(v.u);
  for (int k = 0; k <= v.intervals; ++k) {
    out->t_s.push_back(out->duration_s * k / v.intervals);
    out->x.push_back(X.template segment<NX>(k * NX));
    out->u.push_back(U.template segment<NU>(k * NU));
  }
}

// integral of power(x_k, u_k) (W) over the knots by the trapezoid rule (J).
template <class Knots, class Power>
double TrapezoidEnergy(const Knots& knots, Power power) {
  double e = 0;
  for (size_t k = 0; k + 1 < knots.x.size(); ++k) {
    e += 0.5 * (power(knots.x[k], knots.u[k]) + power(knots.x[k + 1], knots.u[k + 1])) * (knots.t_s[k + 1] - knots.t_s[k]);
  }
  return e;
}

// A model may compute f and df/d[x; u] itself, cheaper than a Jet pass:
// void Jacobian(const double* z, int knot, f*, J*) const.
template <class Model, class = void>
struct HasJacobian : std::false_type {};
template <class Model>
struct HasJacobian<Model, std::void_t<decltype(&Model::Jacobian)>> : std::true_type {};

// f(x_k, u_k) and its Jacobian d f / d [x_k; u_k] (the model's own, or with Jets).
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
  if constexpr (HasJacobian<Model>::value) {
    if (u == x + NX) {
      model.Jacobian(x, k, f, jacobian);
      return;
    }
    double z[NX + NU];
    std::copy(x, x + NX, z);
    std::copy(u, u + NU, z + NX);
    model.Jacobian(z, k, f, jacobian);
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

// The lower-triangle entry (a, b) as (row >= col).
inline HessianEntry Lower(int a, int b) { return a >= b ? HessianEntry{a, b} : HessianEntry{b, a}; }

// Appends the lower triangle over the columns cols[0..K) (the K x K block of one knot).
template <size_t K>
void AppendBlock(const std::array<int, K>& cols, std::vector<HessianEntry>* e) {
  for (size_t a = 0; a < K; ++a) {
    for (size_t b = 0; b <= a; ++b) e->push_back(Lower(cols[a], cols[b]));
  }
}

// Appends the block of knot k over the entries vars of z_k (AppendBlock of their columns).
template <int NX, int NU, size_t K>
void AppendKnotBlock(const KnotVariables<NX, NU>& v, const Layout& l, int k, const std::array<int, K>& vars,
                     std::vector<HessianEntry>* e) {
  std::array<int, K> cols;
  for (size_t s = 0; s < K; ++s) cols[s] = v.ZCol(l, k, vars[s]);
  AppendBlock(cols, e);
}

// The structure of a term of every knot's z_k and the duration T: at each knot the block
// over `vars` and T's row against all of z_k.
template <int NX, int NU, size_t K>
std::vector<HessianEntry> KnotAndDurationStructure(const KnotVariables<NX, NU>& v, const Layout& l,
                                                   const std::array<int, K>& vars) {
  std::vector<HessianEntry> e;
  for (int k = 0; k <= v.intervals; ++k) {
    AppendKnotBlock(v, l, k, vars, &e);
    for (int c = 0; c < NX + NU; ++c) e.push_back(Lower(v.TCol(l), v.ZCol(l, k, c)));
  }
  return e;
}

// sum_i w_i d2 y_i / dz_s dz_t of outputs y (R of them) into the block's lower triangle.
template <int K>
void AddBlock(const Jet2<K>* y, const double* w, int rows, double scale, double* values) {
  int n = 0;
  for (int a = 0; a < K; ++a) {
    for (int b = 0; b <= a; ++b) {
      double sum = 0;
      for (int i = 0; i < rows; ++i) sum += w[i] * y[i].v[a].v[b];
      values[n++] += scale * sum;
    }
  }
}

// A model may compute sum_i mu_i d2 f_i / dz_s dz_t itself, cheaper than one nested-Jet
// pass over all its nonlinear inputs: void WeightedHessian(const double* z, int knot,
// const double* mu, Eigen::Matrix<double, K, K>* H) const (both triangles).
template <class Model, class = void>
struct HasWeightedHessian : std::false_type {};
template <class Model>
struct HasWeightedHessian<Model, std::void_t<decltype(&Model::WeightedHessian)>> : std::true_type {};

// A model may add a term linear in the knots with constant coefficients,
// C (z_{k+1} - z_k), to its defects: Eigen::Matrix<double, NX, NX + NU> MomentumTerm()
// const. The flight model's servo reaction is such a term: its integral over an interval
// is exactly the change of the assemblies' angular momentum (flight.cc).
template <class Model, class = void>
struct HasMomentumTerm : std::false_type {};
template <class Model>
struct HasMomentumTerm<Model, std::void_t<decltype(&Model::MomentumTerm)>> : std::true_type {};

// x_{k+1} - x_k - h/2 (f_k + f_{k+1}) [+ C (z_{k+1} - z_k)] = 0 for k = 0..N-1.
//
// Hessian: f(z_k) enters the Lagrangian as -h/2 mu_k^T f(z_k), mu_k = lambda_{k-1} +
// lambda_k (the defects of the intervals on either side), so per knot the block over the
// model's nonlinear inputs is -h/2 sum_i mu_i d2 f_i and the row of T (h = T/N) is
// -1/(2N) mu^T df/dz_k; d2/dT2 = 0.
//
// Sparsity: each row declares the whole z_k and z_{k+1} (21 + 21 entries in flight),
// though only 87 of the 357 entries of df/dz + I are structurally nonzero there.
// Declaring only those (found by probing with Jets) made MUMPS 4.6 x (AMD ordering) and
// 1.4 x (AMF) more work on the bench's flight and wheel problems (with AMD: the
// whole solve 1.65 x and 1.27 x; partly sparse rows or columns 0.99-1.24 x): its
// ordering and pivoting do better on the full blocks, where each knot's zero-diagonal
// position entries share a front with the rows that pivot them (docs/ocp.md "Solver").
// A per-knot value (a model Jacobian, a power gradient) kept with the z_k = [x_k; u_k]
// it was computed at: Ipopt asks for the Hessian at the point of the last Jacobian or
// gradient, whose duration row needs the same per-knot derivative again.
template <int NZ, class Value>
class KnotCache {
 public:
  void Store(const double* zk, int k, int knots, const Value& value) {
    if (z_.empty()) {
      z_.resize(static_cast<size_t>(knots) * NZ);
      values_.resize(knots);
    }
    std::copy(zk, zk + NZ, z_.data() + static_cast<size_t>(k) * NZ);
    values_[k] = value;
  }
  // The value kept for knot k if it was computed at this very zk.
  bool Find(const double* zk, int k, Value* value) const {
    if (z_.empty() || !std::equal(zk, zk + NZ, z_.data() + static_cast<size_t>(k) * NZ)) return false;
    *value = values_[k];
    return true;
  }

 private:
  std::vector<double> z_;
  std::vector<Value> values_;
};

template <class Model>
class TrapezoidDefects : public ConstraintSet {
 public:
  static constexpr int NX = Model::kStates, NU = Model::kInputs, NZ = NX + NU;
  TrapezoidDefects(Model model, KnotVariables<NX, NU> v, std::vector<std::string> state_names)
      : model_(std::move(model)), v_(v), names_(std::move(state_names)) {
    momentum_.setZero();
    if constexpr (HasMomentumTerm<Model>::value) momentum_ = model_.MomentumTerm();
  }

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
      if constexpr (HasMomentumTerm<Model>::value) {
        Eigen::Matrix<double, NZ, 1> dz;
        dz << X.segment((k + 1) * NX, NX) - X.segment(k * NX, NX), U.segment((k + 1) * NU, NU) - U.segment(k * NU, NU);
        g.segment(k * NX, NX) += momentum_ * dz;
      }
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
    Remember(z, 0, J0);
    int n = 0;
    for (int k = 0; k < v_.intervals; ++k) {
      EvaluateModel(model_, X.data() + (k + 1) * NX, U.data() + (k + 1) * NU, k + 1, &f1, &J1);
      Remember(z, k + 1, J1);
      for (int i = 0; i < NX; ++i) {
        for (int c = 0; c < NZ; ++c) values[n++] = -h / 2 * J0(i, c) - (c == i ? 1.0 : 0.0) - momentum_(i, c);
        for (int c = 0; c < NZ; ++c) values[n++] = -h / 2 * J1(i, c) + (c == i ? 1.0 : 0.0) + momentum_(i, c);
        values[n++] = -(f0[i] + f1[i]) / (2 * v_.intervals);
      }
      f0 = f1;
      J0 = J1;
    }
  }
  RowInfo Describe(int row) const override {
    return {"defect " + names_.at(row % NX), row / NX};
  }
  std::vector<HessianEntry> HessianStructure(const Layout& l) const override {
    return KnotAndDurationStructure(v_, l, model_.HessianVariables());
  }
  void Hessian(const VariableView& z, const double* lambda, double* values) const override {
    constexpr int K = Model::kHessianVars;
    const auto X = z(v_.x), U = z(v_.u);
    const double h = z(v_.duration)[0] / v_.intervals;
    const auto vars = model_.HessianVariables();
    Eigen::Matrix<double, NX, 1> f;
    Eigen::Matrix<double, NX, NZ> J;
    Eigen::Matrix<Jet2<K>, NX, 1> x2;
    Eigen::Matrix<Jet2<K>, NU, 1> u2;
    Jet2<K> z2[NZ];
    double zk[NZ], mu[NX];
    int n = 0;
    for (int k = 0; k <= v_.intervals; ++k) {
      for (int i = 0; i < NX; ++i) {
        mu[i] = (k > 0 ? lambda[(k - 1) * NX + i] : 0.0) + (k < v_.intervals ? lambda[k * NX + i] : 0.0);
      }
      for (int i = 0; i < NX; ++i) zk[i] = X[k * NX + i];
      for (int j = 0; j < NU; ++j) zk[NX + j] = U[k * NU + j];
      if constexpr (HasWeightedHessian<Model>::value) {
        Eigen::Matrix<double, K, K> H;
        model_.WeightedHessian(zk, k, mu, &H);
        for (int a = 0; a < K; ++a) {
          for (int b = 0; b <= a; ++b) values[n++] += -h / 2 * H(a, b);
        }
      } else {
        SeedSecondOrder<K, NZ>(zk, vars, z2);
        for (int i = 0; i < NX; ++i) x2[i] = z2[i];
        for (int j = 0; j < NU; ++j) u2[j] = z2[NX + j];
        const Eigen::Matrix<Jet2<K>, NX, 1> f2 = model_(x2, u2, k);
        AddBlock<K>(f2.data(), mu, NX, -h / 2, values + n);
        n += K * (K + 1) / 2;
      }
      if (!Recall(zk, k, &J)) EvaluateModel(model_, zk, zk + NX, k, &f, &J);
      const Eigen::Map<const Eigen::Matrix<double, NX, 1>> m(mu);
      const Eigen::Matrix<double, 1, NZ> t_row = -(m.transpose() * J) / (2.0 * v_.intervals);
      for (int c = 0; c < NZ; ++c) values[n++] += t_row[c];
    }
  }

 private:
  // df/dz_k of the last Jacobian() call, kept for the duration's Hessian row.
  void Remember(const VariableView& z, int k, const Eigen::Matrix<double, NX, NZ>& J) const {
    const auto X = z(v_.x), U = z(v_.u);
    double zk[NZ];
    for (int i = 0; i < NX; ++i) zk[i] = X[k * NX + i];
    for (int j = 0; j < NU; ++j) zk[NX + j] = U[k * NU + j];
    jacobians_.Store(zk, k, v_.intervals + 1, J);
  }
  bool Recall(const double* zk, int k, Eigen::Matrix<double, NX, NZ>* J) const { return jacobians_.Find(zk, k, J); }
  Model model_;
  KnotVariables<NX, NU> v_;
  std::vector<std::string> names_;
  Eigen::Matrix<double, NX, NZ> momentum_;  // C, zero without a momentum term
  mutable KnotCache<NZ, Eigen::Matrix<double, NX, NZ>> jacobians_;
};

// Per-knot path constraints lo_k <= c(x_k, u_k) <= hi_k, for the knots in [first, last].
// Fn: kRows; Depends() -> indices into [x; u]; kHessianVars and HessianVariables() ->
// the inputs c is nonlinear in (none for a linear c); template operator()(z (Jet/double
// array), knot, out); Bounds(knot, lo, hi); RowName(r).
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
  std::vector<HessianEntry> HessianStructure(const Layout& l) const override {
    std::vector<HessianEntry> e;
    if constexpr (Fn::kHessianVars > 0) {
      const auto vars = fn_.HessianVariables();
      for (int k = first_; k <= last_; ++k) AppendKnotBlock(v_, l, k, vars, &e);
    }
    return e;
  }
  void Hessian(const VariableView& z, const double* lambda, double* values) const override {
    if constexpr (Fn::kHessianVars > 0) {
      constexpr int K = Fn::kHessianVars;
      const auto vars = fn_.HessianVariables();
      int n = 0;
      for (int k = first_; k <= last_; ++k) {
        double zk[NZ];
        Gather(z, k, zk);
        Jet2<K> z2[NZ], out[R];
        SeedSecondOrder<K, NZ>(zk, vars, z2);
        fn_(z2, k, out);
        AddBlock<K>(out, lambda + (k - first_) * R, R, 1.0, values + n);
        n += K * (K + 1) / 2;
      }
    }
  }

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

// A power function may compute d2 P / dz2 over its HessianVariables() itself:
// void PowerHessian(const double* z, int knot, Eigen::Matrix<double, K, K>* H) const.
template <class Fn, class = void>
struct HasPowerHessian : std::false_type {};
template <class Fn>
struct HasPowerHessian<Fn, std::void_t<decltype(&Fn::PowerHessian)>> : std::true_type {};

// integral of P(x, u) dt by the trapezoid rule: h sum_k w_k P_k, w = 1/2 at the ends.
// Fn: template operator()(z array, knot) -> scalar power (W); kHessianVars and
// HessianVariables(), the inputs P is nonlinear in. Hessian per knot: h w_k d2 P over
// those, and the row of T, (w_k / N) dP/dz_k.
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
  // P depends on its HessianVariables() only (the power of the rotors and of the servos
  // has no linear term), so the gradient seeds those alone; ocp_jacobian_test checks it.
  void AddGradient(const VariableView& z, Eigen::Ref<Eigen::VectorXd> grad) const override {
    constexpr int K = Fn::kHessianVars;
    using Jet = ceres::Jet<double, K>;
    const Layout& l = z.layout();
    const double h = z(v_.duration)[0] / v_.intervals;
    const auto vars = fn_.HessianVariables();
    double sum = 0;
    for (int k = 0; k <= v_.intervals; ++k) {
      double zk[NZ];
      Gather(z, k, zk);
      Jet zj[NZ];
      for (int i = 0; i < NZ; ++i) zj[i] = Jet(zk[i]);
      for (int s = 0; s < K; ++s) zj[vars[s]].v[s] = 1;
      const Jet p = fn_(zj, k);
      sum += Weight(k) * p.a;
      Eigen::Matrix<double, NZ, 1> dp = Eigen::Matrix<double, NZ, 1>::Zero();
      for (int s = 0; s < K; ++s) dp[vars[s]] = p.v[s];
      for (int c = 0; c < NZ; ++c) grad[v_.ZCol(l, k, c)] += h * Weight(k) * dp[c];
      Remember(zk, k, dp);
    }
    grad[v_.TCol(l)] += sum / v_.intervals;
  }
  std::vector<HessianEntry> HessianStructure(const Layout& l) const override {
    return KnotAndDurationStructure(v_, l, fn_.HessianVariables());
  }
  void Hessian(const VariableView& z, double factor, double* values) const override {
    constexpr int K = Fn::kHessianVars;
    const double h = z(v_.duration)[0] / v_.intervals;
    const auto vars = fn_.HessianVariables();
    int n = 0;
    for (int k = 0; k <= v_.intervals; ++k) {
      double zk[NZ];
      Gather(z, k, zk);
      if constexpr (HasPowerHessian<Fn>::value) {
        Eigen::Matrix<double, K, K> H;
        fn_.PowerHessian(zk, k, &H);
        for (int a = 0; a < K; ++a) {
          for (int b = 0; b <= a; ++b) values[n++] += factor * h * Weight(k) * H(a, b);
        }
      } else {
        Jet2<K> z2[NZ];
        SeedSecondOrder<K, NZ>(zk, vars, z2);
        const Jet2<K> p2 = fn_(z2, k);
        const double one = 1.0;
        AddBlock<K>(&p2, &one, 1, factor * h * Weight(k), values + n);
        n += K * (K + 1) / 2;
      }
      Eigen::Matrix<double, NZ, 1> dp;
      if (!Recall(zk, k, &dp)) {
        ceres::Jet<double, K> zj[NZ];
        for (int i = 0; i < NZ; ++i) zj[i] = ceres::Jet<double, K>(zk[i]);
        for (int s = 0; s < K; ++s) zj[vars[s]].v[s] = 1;
        const ceres::Jet<double, K> p = fn_(zj, k);
        dp.setZero();
        for (int s = 0; s < K; ++s) dp[vars[s]] = p.v[s];
      }
      for (int c = 0; c < NZ; ++c) values[n++] += factor * Weight(k) / v_.intervals * dp[c];
    }
  }

 private:
  // dP/dz_k of the last gradient, kept for the duration's Hessian row.
  void Remember(const double* zk, int k, const Eigen::Matrix<double, NZ, 1>& dp) const {
    gradients_.Store(zk, k, v_.intervals + 1, dp);
  }
  bool Recall(const double* zk, int k, Eigen::Matrix<double, NZ, 1>* dp) const { return gradients_.Find(zk, k, dp); }
  mutable KnotCache<NZ, Eigen::Matrix<double, NZ, 1>> gradients_;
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
  std::vector<HessianEntry> HessianStructure(const Layout&) const override { return {}; }
  void Hessian(const VariableView&, double, double*) const override {}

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
  // Constant: 2 w_j on the diagonal per adjacent interval, -2 w_j between neighbours.
  std::vector<HessianEntry> HessianStructure(const Layout& l) const override {
    std::vector<HessianEntry> e;
    const int o = l.Offset(u_), knots = l.Size(u_) / inputs_;
    for (int k = 0; k < knots; ++k) {
      for (int j = 0; j < inputs_; ++j) {
        e.push_back({o + k * inputs_ + j, o + k * inputs_ + j});
        if (k > 0) e.push_back({o + k * inputs_ + j, o + (k - 1) * inputs_ + j});
      }
    }
    return e;
  }
  void Hessian(const VariableView& z, double factor, double* values) const override {
    const int knots = z.layout().Size(u_) / inputs_;
    int n = 0;
    for (int k = 0; k < knots; ++k) {
      for (int j = 0; j < inputs_; ++j) {
        const double sides = (k > 0 ? 1.0 : 0.0) + (k + 1 < knots ? 1.0 : 0.0);
        values[n++] += factor * 2 * weights_[j] * sides;
        if (k > 0) values[n++] -= factor * 2 * weights_[j];
      }
    }
  }

 private:
  VariableHandle u_;
  int inputs_;
  Eigen::VectorXd weights_;
};

}  // namespace capsule::ocp::internal
