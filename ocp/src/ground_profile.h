// The ground under a wheel segment as a smooth function of the distance along the plan's
// path (internal to capsule::ocp), so that the wheel problem takes each knot's slope at
// the knot's own solved position, with its derivatives.
//
// Profile: the ground's gradient g = (dz/dx, dz/dy) in W sampled along the plan's
// polyline at planar arc length u_i = i kSpacingM, each sample the mean of kSubSamples
// points over a window of kWindowM centred on it, as the control points of a uniform
// cubic B-spline:
//   g(u) = B0(t) c_{j-1} + B1(t) c_j + B2(t) c_{j+1} + B3(t) c_{j+2},  u = u_j + t kSpacingM,
// C2 in u. Three samples past each end repeat the end's value, and u is clamped inside
// them, so the profile is flat (all derivatives zero) beyond the path.
// Why a 1 m window: the balance follower takes its slope from the setpoints' heights
// over 1 m (control/trajectory_follower.cc), and the slope's curvature in the position
// is what makes the problem hard: the fast pendulum's pitch acceleration moves with the
// slope, so a knot's position feeds it directly. With the plane fits' own 0.6 m ramp at
// the incline's foot (0.1 m samples), the default mission's climb took 150-250
// iterations or failed in restoration; with the 1 m window, 151.
// The slope along the path (uphill positive): beta = atan(g(u) . d), d the unit direction
// of the path's piece, as the ground's plane fits give it along a heading (refine.cc,
// GroundSlope). Along the piece and not along the knot's heading: with the heading in
// it, the solver turned across the incline's foot (within the corridor) to soften the
// slope and stopped there.
//
// Knot k's distance along the path is linear in its axle position p = (x, y),
//   u_k(p) = u_k,0 + d_k . (p - a_k),
// with a_k the warm start's point, u_k,0 its arc length and d_k the direction of its
// piece: the same piece the corridor keeps the knot within 0.1 m of (wheel.cc).
#pragma once

#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <type_traits>
#include <vector>

#include "capsule/ocp/wheel.h"
#include "path.h"

namespace capsule::ocp::internal {

// The double value of a double or a (nested) Ceres Jet.
template <class T>
double ValueOf(const T& t) {
  if constexpr (std::is_arithmetic_v<T>) {
    return t;
  } else {
    return ValueOf(t.a);
  }
}

class GroundProfile {
 public:
  static constexpr double kSpacingM = 0.25;
  static constexpr double kWindowM = 1.0;
  static constexpr int kSubSamples = 21;
  static constexpr int kPad = 3;

  // Flat ground.
  GroundProfile() = default;
  // Samples `slope` (flat when empty) along `path`.
  GroundProfile(const PolylinePath& path, const SlopeFunction& slope) {
    if (!slope) return;
    const double L = path.length();
    const int inner = static_cast<int>(std::ceil(L / kSpacingM)) + 1;
    for (int i = -kPad; i < inner + kPad; ++i) {
      const double u = std::clamp(i * kSpacingM, 0.0, L);
      Eigen::Vector2d sum = Eigen::Vector2d::Zero();
      for (int m = 0; m < kSubSamples; ++m) {
        const double a = std::clamp(u + kWindowM * ((m + 0.5) / kSubSamples - 0.5), 0.0, L);
        const Eigen::Vector3d p = path.At(a);
        sum += Eigen::Vector2d(std::tan(slope(p[0], p[1], 0.0)), std::tan(slope(p[0], p[1], M_PI / 2)));
      }
      control_.push_back(sum / kSubSamples);
    }
    u_first_ = -kPad * kSpacingM;
  }

  bool flat() const { return control_.empty(); }

  // The gradient g(u) (dz/dx, dz/dy).
  template <class T>
  void Gradient(const T& u, T* gx, T* gy) const {
    if (flat()) {
      *gx = *gy = T(0);
      return;
    }
    // Segment j with control points j-1 .. j+2 inside the padded samples.
    const double lo = u_first_ + kSpacingM, hi = u_first_ + (static_cast<int>(control_.size()) - 3) * kSpacingM;
    const double uv = ValueOf(u);
    T uc = u;
    if (uv < lo) uc = T(lo);
    if (uv >= hi) uc = T(hi - 1e-12);
    const T rel = (uc - T(u_first_)) / T(kSpacingM);
    const int j = std::clamp(static_cast<int>(std::floor(ValueOf(rel))), 1, static_cast<int>(control_.size()) - 3);
    const T t = rel - T(j);
    const T t2 = t * t, t3 = t2 * t, s = T(1) - t;
    const T b[4] = {s * s * s / T(6), (T(3) * t3 - T(6) * t2 + T(4)) / T(6),
                    (T(-3) * t3 + T(3) * t2 + T(3) * t + T(1)) / T(6), t3 / T(6)};
    *gx = *gy = T(0);
    for (int i = 0; i < 4; ++i) {
      *gx += b[i] * T(control_[j - 1 + i][0]);
      *gy += b[i] * T(control_[j - 1 + i][1]);
    }
  }

  // dg/du (1/m), the B-spline's derivative; zero past the ends.
  template <class T>
  void GradientRate(const T& u, T* gx, T* gy) const {
    *gx = *gy = T(0);
    if (flat()) return;
    const double lo = u_first_ + kSpacingM, hi = u_first_ + (static_cast<int>(control_.size()) - 3) * kSpacingM;
    const double uv = ValueOf(u);
    if (uv < lo || uv >= hi) return;
    const T rel = (u - T(u_first_)) / T(kSpacingM);
    const int j = std::clamp(static_cast<int>(std::floor(ValueOf(rel))), 1, static_cast<int>(control_.size()) - 3);
    const T t = rel - T(j);
    const T t2 = t * t, s = T(1) - t;
    const T b[4] = {-s * s / T(2), T(1.5) * t2 - T(2) * t, T(-1.5) * t2 + t + T(0.5), t2 / T(2)};
    for (int i = 0; i < 4; ++i) {
      *gx += b[i] * T(control_[j - 1 + i][0] / kSpacingM);
      *gy += b[i] * T(control_[j - 1 + i][1] / kSpacingM);
    }
  }

  // d beta / du along h (rad/m): (g'(u) . h) / (1 + (g(u) . h)^2).
  template <class T>
  T SlopeRate(const T& u, const Eigen::Vector2d& h) const {
    if (flat()) return T(0);
    T gx, gy, rx, ry;
    Gradient(u, &gx, &gy);
    GradientRate(u, &rx, &ry);
    const T grade = gx * T(h[0]) + gy * T(h[1]);
    return (rx * T(h[0]) + ry * T(h[1])) / (T(1) + grade * grade);
  }

  // beta(u) along the unit direction h in W, rad.
  template <class T>
  T Slope(const T& u, const Eigen::Vector2d& h) const {
    using std::atan;
    if (flat()) return T(0);
    T gx, gy;
    Gradient(u, &gx, &gy);
    return atan(gx * T(h[0]) + gy * T(h[1]));
  }

 private:
  std::vector<Eigen::Vector2d> control_;
  double u_first_ = 0;
};

// Knot k's distance along the path, linear in its axle position (the header).
struct KnotArc {
  Eigen::Vector2d point, direction;
  double arc_m;
  template <class T>
  T At(const T& x, const T& y) const {
    return T(arc_m) + T(direction[0]) * (x - T(point[0])) + T(direction[1]) * (y - T(point[1]));
  }
};

// The ground under every knot of a wheel problem: the profile and the knots' arcs.
struct WheelGround {
  GroundProfile profile;
  std::vector<KnotArc> arcs;
  // The slope under knot k at axle (x, y), along its piece of the path.
  template <class T>
  T Slope(const T& x, const T& y, int k) const {
    if (profile.flat()) return T(0);
    return profile.Slope(arcs[k].At(x, y), arcs[k].direction);
  }
  // The ground's curvature in the vertical plane of the path under knot k, d beta / ds
  // per metre along the surface (1/m; positive where the slope steepens ahead: a hollow,
  // negative over a crest): (d beta / du) cos(beta), u the planar distance.
  template <class T>
  T Curvature(const T& x, const T& y, int k) const {
    using std::cos;
    if (profile.flat()) return T(0);
    const T u = arcs[k].At(x, y);
    return profile.SlopeRate(u, arcs[k].direction) * cos(profile.Slope(u, arcs[k].direction));
  }
};

}  // namespace capsule::ocp::internal
