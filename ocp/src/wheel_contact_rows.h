// The ground's contact limits of a wheel segment (internal to capsule::ocp): at every
// knot, each wheel keeps a normal force of at least a margin, and the friction its
// rolling without slip needs stays within mu times that normal force.
//
// Forces from dynamics::GroundForces (wheel_ground_forces.h: frames, equations and what
// they neglect) at the knot's state x_k and input u_k, with the model's accelerations
// f(x_k, u_k) and the slope beta(p_k) under the knot's solved position (the defects'
// own, ground_profile.h), plus the ground's curvature in the path's vertical plane:
//   N_i = GroundForces(x_k, u_k, beta).N_i + M s_dot^2 kappa / 2,
//   kappa = d beta / ds = (d beta / du) cos(beta)   (1/m; > 0 in a hollow, < 0 on a crest)
// (the centripetal force of following the ground's bend at speed s_dot, shared equally).
// Rows per knot (N, each wheel i = 1, 2; wheel 1 the left one):
//   N_i >= N_min                                        "wheel i normal force"
//   mu N_i - sqrt(F_t,i^2 + L_i^2 + eps^2) >= 0          "wheel i friction"
// with F_t,i the traction along the heading and L_i the lateral force; eps =
// kFrictionSmoothingN keeps the root smooth at zero force (the limit is at most eps
// stricter). In this form the friction row is homogeneous of degree one in the forces
// (unlike mu^2 N^2 - |F|^2, which a negative N_i also satisfies). The trapezoidal
// transcription has no collocation points between knots, so the knots are where the
// model's accelerations are defined.
#pragma once

#include <array>
#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "capsule/dynamics/wheel_ground_forces.h"
#include "capsule/dynamics/wheel_model.h"
#include "ground_profile.h"

namespace capsule::ocp::internal {

constexpr double kFrictionSmoothingN = 0.01;

// Each wheel's normal force N_i and friction need |(F_t,i, L_i)| (N) at one knot.
template <class T>
struct WheelContactForces {
  dynamics::Vec2<T> normal_n;
  dynamics::Vec2<T> friction_n;  // sqrt(F_t,i^2 + L_i^2 + eps^2)
};

// The forces of the header at z = [x_k; u_k] over knot k's ground.
template <class T>
WheelContactForces<T> ContactForcesAt(const dynamics::WheelParams<double>& params, const WheelGround& ground,
                                      const T* z, int k) {
  using I = dynamics::WheelIndex;
  using std::sqrt;
  constexpr int NX = I::kStateSize, NU = I::kInputSize;
  const dynamics::WheelState<T> x = Eigen::Map<const Eigen::Matrix<T, NX, 1>>(z);
  const dynamics::WheelInput<T> u = Eigen::Map<const Eigen::Matrix<T, NU, 1>>(z + NX);
  dynamics::WheelEnvironment<T> env;
  env.slope_rad = ground.Slope<T>(x[I::kX], x[I::kY], k);
  const dynamics::WheelGroundForces<T> f = dynamics::GroundForces<T>(params.Cast<T>(), x, u, env);
  const T bend = T(params.total_mass_kg / 2) * x[I::kSpeed] * x[I::kSpeed] * ground.Curvature<T>(x[I::kX], x[I::kY], k);
  WheelContactForces<T> c;
  for (int i = 0; i < 2; ++i) {
    c.normal_n[i] = f.normal_n[i] + bend;
    c.friction_n[i] = sqrt(f.traction_n[i] * f.traction_n[i] + f.lateral_n[i] * f.lateral_n[i] +
                           T(kFrictionSmoothingN * kFrictionSmoothingN));
  }
  return c;
}

// The rows of the header, for KnotConstraints (collocation.h).
struct WheelContact {
  static constexpr int kRows = 4;
  // Nonlinear in the axle position (slope, curvature), pitch, speed, the rates and the
  // wheel commands; not in the heading or the servo angles.
  static constexpr int kHessianVars = 8;
  std::array<int, kHessianVars> HessianVariables() const {
    using I = dynamics::WheelIndex;
    return {I::kX, I::kY, I::kPitch, I::kSpeed, I::kYawRate, I::kPitchRate, I::kStateSize, I::kStateSize + 1};
  }
  std::vector<int> Depends() const {
    const auto v = HessianVariables();
    return std::vector<int>(v.begin(), v.end());
  }
  dynamics::WheelParams<double> params;
  std::shared_ptr<const WheelGround> ground;
  double min_normal_n = 0;        // N_min
  double friction_coefficient = 0;  // mu
  template <class T>
  void operator()(const T* z, int k, T* out) const {
    const WheelContactForces<T> c = ContactForcesAt(params, *ground, z, k);
    for (int i = 0; i < 2; ++i) {
      out[i] = c.normal_n[i];
      out[2 + i] = T(friction_coefficient) * c.normal_n[i] - c.friction_n[i];
    }
  }
  void Bounds(int, int r, double* lo, double* hi) const {
    *lo = r < 2 ? min_normal_n : 0.0;
    *hi = 1e20;  // Ipopt's infinity (nlp_upper_bound_inf 1e19)
  }
  std::string RowName(int r) const {
    static const char* names[] = {"wheel 1 normal force", "wheel 2 normal force", "wheel 1 friction",
                                  "wheel 2 friction"};
    return names[r];
  }
};

}  // namespace capsule::ocp::internal
