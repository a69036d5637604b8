#include "capsule/dynamics/mixer.h"

#include <algorithm>
#include <cmath>

namespace capsule::dynamics {

MixerGeometry MixerGeometryFromRobot(const robot::Robot& r) {
  return {r.geometry.rotor_spacing_m, r.geometry.rotor_height_m, r.geometry.com_offset_x_m,
          r.rotors.drag_torque_coeff_m, r.rotors.min_thrust_n, r.rotors.max_thrust_n,
          r.servos.tilt_limit_deg * M_PI / 180};
}

namespace {

// The virtual inputs a = (F1 sin th1, F1 cos th1, F2 sin th2, F2 cos th2).
Vec4<double> VirtualInputs(const ActuatorSetpoint& s) {
  return Vec4<double>(s.thrust_n[0] * std::sin(s.tilt_rad[0]), s.thrust_n[0] * std::cos(s.tilt_rad[0]),
                      s.thrust_n[1] * std::sin(s.tilt_rad[1]), s.thrust_n[1] * std::cos(s.tilt_rad[1]));
}

ActuatorSetpoint FromVirtualInputs(const Vec4<double>& a) {
  ActuatorSetpoint s;
  s.thrust_n = Vec2<double>(std::hypot(a[0], a[1]), std::hypot(a[2], a[3]));
  s.tilt_rad = Vec2<double>(std::atan2(a[0], a[1]), std::atan2(a[2], a[3]));
  return s;
}

}  // namespace

Wrench MixerForward(const MixerGeometry& g, const ActuatorSetpoint& s) {
  const Vec4<double> a = VirtualInputs(s);
  const double half_d = g.rotor_spacing_m / 2, cq = g.drag_torque_coeff_m;
  Wrench w;
  w.force_n = a[1] + a[3];
  w.torque_n_m[0] = -cq * a[0] + half_d * a[1] + cq * a[2] - half_d * a[3];
  w.torque_n_m[1] = g.rotor_height_m * (a[0] + a[2]) + g.com_offset_x_m * (a[1] + a[3]);
  w.torque_n_m[2] = -half_d * a[0] - cq * a[1] + half_d * a[2] + cq * a[3];
  return w;
}

namespace {

// The sums and differences of the virtual inputs that the inverse solves for:
// vertical sum F, vertical difference d = a2 - a4, horizontal sum S = a1 + a3 and
// horizontal difference e = a3 - a1.
struct Parts {
  double vertical_sum, vertical_diff, horizontal_sum, horizontal_diff;
};

Parts Solve(const MixerGeometry& g, const Wrench& w) {
  const double half_d = g.rotor_spacing_m / 2, cq = g.drag_torque_coeff_m;
  const double det = half_d * half_d + cq * cq;
  const double tx = w.torque_n_m[0], ty = w.torque_n_m[1], tz = w.torque_n_m[2];
  return {w.force_n, (half_d * tx - cq * tz) / det,
          (ty - g.com_offset_x_m * w.force_n) / g.rotor_height_m, (cq * tx + half_d * tz) / det};
}

Vec4<double> Compose(const Parts& p) {
  return Vec4<double>((p.horizontal_sum - p.horizontal_diff) / 2, (p.vertical_sum + p.vertical_diff) / 2,
                      (p.horizontal_sum + p.horizontal_diff) / 2, (p.vertical_sum - p.vertical_diff) / 2);
}

}  // namespace

ActuatorSetpoint MixerInverse(const MixerGeometry& g, const Wrench& w) {
  return FromVirtualInputs(Compose(Solve(g, w)));
}

MixerResult MixerAllocate(const MixerGeometry& g, const Wrench& w) {
  Parts p = Solve(g, w);
  bool saturated = false;
  // (1) collective thrust.
  const double f = std::clamp(p.vertical_sum, 2 * g.min_thrust_n, 2 * g.max_thrust_n);
  saturated |= f != p.vertical_sum;
  p.vertical_sum = f;
  // (2) roll: both vertical parts within [F_min, F_max].
  const double max_diff = 2 * std::min(f / 2 - g.min_thrust_n, g.max_thrust_n - f / 2);
  if (std::abs(p.vertical_diff) > max_diff) {
    p.vertical_diff = std::copysign(max_diff, p.vertical_diff);
    saturated = true;
  }
  // (3) pitch and yaw: one scale on the horizontal parts for tilt and thrust limits.
  Vec4<double> a = Compose(p);
  double scale = 1.0;
  for (int i : {0, 2}) {
    const double vertical = a[i + 1];
    const double bound = std::min(vertical * std::tan(g.tilt_limit_rad),
                                  std::sqrt(std::max(0.0, g.max_thrust_n * g.max_thrust_n - vertical * vertical)));
    if (std::abs(a[i]) > bound) scale = std::min(scale, bound / std::abs(a[i]));
  }
  if (scale < 1.0) {
    a[0] *= scale;
    a[2] *= scale;
    saturated = true;
  }
  MixerResult result;
  result.actuators = FromVirtualInputs(a);
  result.achieved = MixerForward(g, result.actuators);
  result.saturated = saturated;
  return result;
}

}  // namespace capsule::dynamics
