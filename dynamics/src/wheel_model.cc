#include "capsule/dynamics/wheel_model.h"

#include <cmath>

namespace capsule::dynamics {

WheelParams<double> WheelParamsFromRobot(const robot::Robot& r) {
  const double M = r.body.mass_kg;
  const double m_w = r.wheels.mass_kg;
  const double M_b = M - 2 * m_w;
  // The whole robot's COM relative to the axle, in B: (c_x, h) with h = -H.
  const double c_x = r.geometry.com_offset_x_m;
  const double h = -r.geometry.rotor_height_m;
  // The wheels' COM is on the axle, so the body's COM lies M / M_b as far out.
  const double scale = M / M_b;
  const double l = scale * std::hypot(c_x, h);
  const double delta_0 = std::atan2(c_x, h);
  // J_yy about the whole COM = I_b + M_b |body COM - COM|^2 + 2 (I_w + m_w |axle - COM|^2).
  const double offset2 = c_x * c_x + h * h;
  const double body_shift = (scale - 1) * std::sqrt(offset2);
  const double I_b = r.body.inertia_kg_m2[1] - 2 * r.wheels.inertia_kg_m2 - 2 * m_w * offset2 -
                     M_b * body_shift * body_shift;
  const double rw = r.geometry.wheel_radius_m;
  const double spin_ratio = r.geometry.track_m / (2 * rw);
  return {M,
          M_b,
          l,
          delta_0,
          I_b,
          r.body.inertia_kg_m2[2] + 2 * r.wheels.inertia_kg_m2 * spin_ratio * spin_ratio,
          r.wheels.inertia_kg_m2,
          rw,
          r.geometry.track_m,
          r.wheels.rolling_resistance,
          r.wheels.yaw_damping_n_m_s,
          r.servos.velocity_gain_n_m_s,
          r.servos.torque_limit_n_m,
          r.servos.speed_limit_rad_s,
          robot::kGravity};
}

}  // namespace capsule::dynamics
