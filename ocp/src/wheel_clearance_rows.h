// A wheel segment's clearance rows (internal to capsule::ocp): the ground-plane distance
// (ground_obstacles.h, through the Obstacles interface the flight's rows use) at the
// knots' solved axle positions p_k = (x_k, y_k) and at kWheelClearanceSubsamples - 1
// points of each chord, (1 - a) p_k + a p_{k+1} with a = m / kWheelClearanceSubsamples
// (the setpoint stream interpolates positions linearly between knots):
//   d(p_k) >= c_k                          "clearance"          (the knots that are free)
//   d((1 - a) p_k + a p_{k+1}) >= c'_k      "clearance between knots"
// c = the footprint radius + maps.clearance_margin_m, the flight's (params.h), except at
// and next to the segment's ends, which the plan fixes (the start; the end, or the
// take-off stop on the plan's last piece): there c is at most the plan end's own
// distance less 2 cm, so a plan that ends closer stays solvable (the flight's take-off
// and landing rule).
// The flight's 7 points a chord: round a corner a chord between two sampled points
// leaves the arc by its sagitta, 1 cm for points 0.15 m apart round the detour wall's
// end at c (3 points a 0.6 m chord; the chords' midpoints alone left the canyon's
// setpoints 4 mm under c).
// Derivatives: d's gradient in (x, y), weighted 1 - a and a on the chord's two knots;
// the Hessian's 2 x 2 (x, y) block of Obstacles::DistanceHessian, weighted (1 - a)^2,
// a^2 and a (1 - a) between the two knots.
#pragma once

#include <Eigen/Core>

#include <algorithm>
#include <string>
#include <utility>
#include <vector>

#include "capsule/dynamics/wheel_model.h"
#include "capsule/ocp/obstacles.h"
#include "collocation.h"

namespace capsule::ocp::internal {

constexpr int kWheelClearanceSubsamples = 8;

class WheelClearance : public ConstraintSet {
 public:
  using I = dynamics::WheelIndex;
  static constexpr int NX = I::kStateSize, NU = I::kInputSize;
  using Vars = KnotVariables<NX, NU>;

  // Rows at knots first_knot..last_knot and at every chord's points; required_m: c per
  // knot row (index k - first_knot), then per interval k (its points share it).
  WheelClearance(const Obstacles& obstacles, Vars v, int first_knot, int last_knot, std::vector<double> required_m)
      : obstacles_(obstacles), v_(v), first_(first_knot), last_(last_knot), required_(std::move(required_m)) {}
  std::string name() const override { return "obstacle clearance"; }
  int size() const override { return knot_rows() + v_.intervals * (kWheelClearanceSubsamples - 1); }
  void Bounds(Eigen::Ref<Eigen::VectorXd> lo, Eigen::Ref<Eigen::VectorXd> hi) const override {
    for (int r = 0; r < size(); ++r) {
      const Sample s = At(r);
      lo[r] = required_[s.a == 0 ? s.k - first_ : knot_rows() + s.k];
      hi[r] = 1e20;
    }
  }
  void Evaluate(const VariableView& z, Eigen::Ref<Eigen::VectorXd> g) const override {
    const auto X = z(v_.x);
    Eigen::Vector3d grad;
    for (int r = 0; r < size(); ++r) g[r] = obstacles_.Distance(Point(X, At(r)), &grad);
  }
  std::vector<JacobianEntry> Structure(const Layout& l) const override {
    std::vector<JacobianEntry> e;
    for (int r = 0; r < size(); ++r) {
      const Sample s = At(r);
      for (int j = 0; j < (s.a == 0 ? 1 : 2); ++j) {
        for (int i = 0; i < 2; ++i) e.push_back({r, v_.XCol(l, s.k + j, I::kX + i)});
      }
    }
    return e;
  }
  void Jacobian(const VariableView& z, double* values) const override {
    const auto X = z(v_.x);
    Eigen::Vector3d grad;
    int n = 0;
    for (int r = 0; r < size(); ++r) {
      const Sample s = At(r);
      obstacles_.Distance(Point(X, s), &grad);
      for (int i = 0; i < 2; ++i) values[n++] = (1 - s.a) * grad[i];
      if (s.a == 0) continue;
      for (int i = 0; i < 2; ++i) values[n++] = s.a * grad[i];
    }
  }
  RowInfo Describe(int r) const override {
    const Sample s = At(r);
    return {s.a == 0 ? "clearance" : "clearance between knots", s.k};
  }
  // The (x, y) blocks: (1 - a)^2 H on knot k, a^2 H on knot k+1 and a (1 - a) H between
  // them (knot k+1's rows, knot k's columns: below the diagonal).
  std::vector<HessianEntry> HessianStructure(const Layout& l) const override {
    std::vector<HessianEntry> e;
    for (int r = 0; r < size(); ++r) {
      const Sample s = At(r);
      for (int j = 0; j < (s.a == 0 ? 1 : 2); ++j) {
        for (int a = 0; a < 2; ++a) {
          for (int b = 0; b <= a; ++b) e.push_back(Lower(v_.XCol(l, s.k + j, I::kX + a), v_.XCol(l, s.k + j, I::kX + b)));
        }
      }
      if (s.a == 0) continue;
      for (int a = 0; a < 2; ++a) {
        for (int b = 0; b < 2; ++b) e.push_back(Lower(v_.XCol(l, s.k + 1, I::kX + a), v_.XCol(l, s.k, I::kX + b)));
      }
    }
    return e;
  }
  void Hessian(const VariableView& z, const double* lambda, double* values) const override {
    const auto X = z(v_.x);
    int n = 0;
    for (int r = 0; r < size(); ++r) {
      const Sample s = At(r);
      const Eigen::Matrix2d H = lambda[r] * obstacles_.DistanceHessian(Point(X, s)).topLeftCorner<2, 2>();
      const double w[2] = {1 - s.a, s.a};
      for (int j = 0; j < (s.a == 0 ? 1 : 2); ++j) {
        for (int a = 0; a < 2; ++a) {
          for (int b = 0; b <= a; ++b) values[n++] += w[j] * w[j] * H(a, b);
        }
      }
      if (s.a == 0) continue;
      for (int a = 0; a < 2; ++a) {
        for (int b = 0; b < 2; ++b) values[n++] += w[0] * w[1] * H(a, b);
      }
    }
  }

 private:
  int knot_rows() const { return last_ - first_ + 1; }
  // Row r: the knots first (a = 0), then the points between knots, interval-major.
  struct Sample {
    int k;
    double a;
  };
  Sample At(int r) const {
    if (r < knot_rows()) return {first_ + r, 0.0};
    const int j = r - knot_rows();
    return {j / (kWheelClearanceSubsamples - 1),
            static_cast<double>(j % (kWheelClearanceSubsamples - 1) + 1) / kWheelClearanceSubsamples};
  }
  template <class Xs>
  Eigen::Vector3d Point(const Xs& X, const Sample& s) const {
    Eigen::Vector3d p = Eigen::Vector3d::Zero();
    p.head<2>() = X.template segment<2>(s.k * NX + I::kX);
    if (s.a > 0) p.head<2>() = (1 - s.a) * p.head<2>() + s.a * Eigen::Vector2d(X.template segment<2>((s.k + 1) * NX + I::kX));
    return p;
  }
  const Obstacles& obstacles_;
  Vars v_;
  int first_, last_;
  std::vector<double> required_;
};

}  // namespace capsule::ocp::internal
