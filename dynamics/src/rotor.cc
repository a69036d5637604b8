#include "capsule/dynamics/rotor.h"

#include <algorithm>
#include <cmath>

namespace capsule::dynamics {

RotorParams<double> RotorParamsFromRobot(const robot::Robot& r) {
  const double radius = r.rotors.diameter_m / 2;
  return {r.rotors.max_thrust_n,       r.rotors.min_thrust_n,
          r.rotors.thrust_curve_quadratic, r.rotors.thrust_voltage_exponent,
          r.battery.nominal_voltage_v,  r.rotors.time_constant_s,
          r.rotors.drag_torque_coeff_m, M_PI * radius * radius,
          r.power.air_density_kg_m3,    r.power.figure_of_merit,
          r.power.motor_esc_efficiency, r.rotors.spin_inertia_kg_m2,
          r.rotors.max_thrust_n / (r.rotors.max_speed_rad_s * r.rotors.max_speed_rad_s)};
}

double CommandForThrust(const RotorParams<double>& p, double thrust_n, double voltage_v) {
  const double f = std::clamp(thrust_n / (p.max_thrust_n * VoltageScale(p, voltage_v)), 0.0, 1.0);
  const double k = p.quadratic;
  if (k < 1e-9) return f;
  // k u^2 + (1 - k) u - f = 0, the root in [0, 1].
  return std::clamp((-(1 - k) + std::sqrt((1 - k) * (1 - k) + 4 * k * f)) / (2 * k), 0.0, 1.0);
}

}  // namespace capsule::dynamics
