// Clearance rows on the positions the setpoint stream passes (internal to capsule::ocp),
// shared by the flight (Dim 3: the COM position p_WB on the map's distance field) and the
// wheel segments (Dim 2: the axle's (x, y) on the ground-plane distance,
// ground_obstacles.h, through the same Obstacles interface). At knots
// first_knot..last_knot and at kChordClearanceSubsamples - 1 points of each chord,
// (1 - a) p_k + a p_{k+1} with a = m / kChordClearanceSubsamples:
//   d(p_k) >= c_k                          "clearance"
//   d((1 - a) p_k + a p_{k+1}) >= c'_k      "clearance between knots"
// The points between knots are there because the setpoint stream interpolates positions
// linearly and the field is not convex: between flight knots 0.1 s apart a cruise cut a
// corner of the wall by 3.5 cm with knots alone; round a corner a chord between two
// sampled points leaves the arc by its sagitta, 1 cm for points 0.15 m apart round the
// detour wall's end (3 points a 0.6 m wheel chord; the chords' midpoints alone left the
// canyon's setpoints 4 mm under c). c is set by flight.cc (the flight's rule, params.h;
// between knots the smaller of the two knots') and wheel.cc (the same rule, at most the
// plan end's own distance less 2 cm at and next to the segment's ends).
// Derivatives: d's gradient in the Dim position coordinates, weighted 1 - a and a on the
// chord's two knots; the Hessian's Dim x Dim block of Obstacles::DistanceHessian,
// weighted (1 - a)^2, a^2 and a (1 - a) between the two knots.
#pragma once

#include <Eigen/Core>

#include <algorithm>
#include <string>
#include <utility>
#include <vector>

#include "capsule/ocp/obstacles.h"
#include "collocation.h"

namespace capsule::ocp::internal {

constexpr int kChordClearanceSubsamples = 8;

// kPos: the first of the Dim position coordinates in a knot's state of NX.
template <int Dim, int NX, int NU, int kPos>
class ChordClearance : public ConstraintSet {
 public:
  using Vars = KnotVariables<NX, NU>;

  // required_m: c per knot row (index k - first_knot), then per interval k (its points
  // share it).
  ChordClearance(const Obstacles& obstacles, Vars v, int first_knot, int last_knot, std::vector<double> required_m)
      : obstacles_(obstacles), v_(v), first_(first_knot), last_(last_knot), required_(std::move(required_m)) {}
  std::string name() const override { return "obstacle clearance"; }
  int size() const override { return knot_rows() + v_.intervals * (kChordClearanceSubsamples - 1); }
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
        for (int i = 0; i < Dim; ++i) e.push_back({r, v_.XCol(l, s.k + j, kPos + i)});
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
      for (int i = 0; i < Dim; ++i) values[n++] = (1 - s.a) * grad[i];
      if (s.a == 0) continue;
      for (int i = 0; i < Dim; ++i) values[n++] = s.a * grad[i];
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
        for (int a = 0; a < Dim; ++a) {
          for (int b = 0; b <= a; ++b) e.push_back(Lower(v_.XCol(l, s.k + j, kPos + a), v_.XCol(l, s.k + j, kPos + b)));
        }
      }
      if (s.a == 0) continue;
      for (int a = 0; a < Dim; ++a) {
        for (int b = 0; b < Dim; ++b) e.push_back(Lower(v_.XCol(l, s.k + 1, kPos + a), v_.XCol(l, s.k, kPos + b)));
      }
    }
    return e;
  }
  void Hessian(const VariableView& z, const double* lambda, double* values) const override {
    const auto X = z(v_.x);
    int n = 0;
    for (int r = 0; r < size(); ++r) {
      const Sample s = At(r);
      const Eigen::Matrix<double, Dim, Dim> H =
          lambda[r] * obstacles_.DistanceHessian(Point(X, s)).template topLeftCorner<Dim, Dim>();
      const double w[2] = {1 - s.a, s.a};
      for (int j = 0; j < (s.a == 0 ? 1 : 2); ++j) {
        for (int a = 0; a < Dim; ++a) {
          for (int b = 0; b <= a; ++b) values[n++] += w[j] * w[j] * H(a, b);
        }
      }
      if (s.a == 0) continue;
      for (int a = 0; a < Dim; ++a) {
        for (int b = 0; b < Dim; ++b) values[n++] += w[0] * w[1] * H(a, b);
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
    return {j / (kChordClearanceSubsamples - 1),
            static_cast<double>(j % (kChordClearanceSubsamples - 1) + 1) / kChordClearanceSubsamples};
  }
  template <class Xs>
  Eigen::Vector3d Point(const Xs& X, const Sample& s) const {
    using P = Eigen::Matrix<double, Dim, 1>;
    const P p0 = X.template segment<Dim>(s.k * NX + kPos);
    Eigen::Vector3d p = Eigen::Vector3d::Zero();
    p.template head<Dim>() = s.a == 0 ? p0 : P((1 - s.a) * p0 + s.a * P(X.template segment<Dim>((s.k + 1) * NX + kPos)));
    return p;
  }
  const Obstacles& obstacles_;
  Vars v_;
  int first_, last_;
  std::vector<double> required_;
};

}  // namespace capsule::ocp::internal
