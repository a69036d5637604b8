// Rotor models: thrust curve, its inverse, and electrical power by momentum theory.
//
// Thrust curve (PX4's THR_MDL_FAC form), command u in [0, 1], battery voltage V:
//   F_ss(u, V) = F_max (V / V_nom)^e ((1 - k) u + k u^2)
// The rotor follows F_ss with a first-order lag (time constant tau_m), in aerial_model.h.
// The propeller turns at Omega = sqrt(F / k_F), k_F = F_max / Omega_max^2 (its angular
// momentum I_p Omega enters aerial_model.h's gyroscopic terms).
//
// Power of one rotor with thrust F and axial inflow speed v_c (the air's speed into the
// disc along the thrust axis; positive when climbing), disc area A, air density rho:
//   v_h = sqrt(F / (2 rho A))                       induced speed at hover
//   P_ideal = F (v_c / 2 + sqrt((v_c / 2)^2 + v_h^2)) momentum theory, axial flight
//   P_elec = P_ideal / (FM * eta)                    figure of merit, motor + ESC
// Descent faster than v_h (vortex ring state) is outside momentum theory; v_c is
// limited to >= -v_h there, which keeps P_ideal >= 0.62 F v_h.
#pragma once

#include <cmath>

#include "capsule/robot/robot.h"

namespace capsule::dynamics {

template <class T>
struct RotorParams {
  T max_thrust_n;
  T min_thrust_n;
  T quadratic;          // k
  T voltage_exponent;   // e
  T nominal_voltage_v;  // V_nom
  T time_constant_s;    // tau_m
  T drag_torque_coeff_m;
  T disc_area_m2;
  T air_density_kg_m3;
  T figure_of_merit;
  T motor_esc_efficiency;
  T spin_inertia_kg_m2;        // I_p: propeller and motor bell about the spin axis
  T thrust_per_speed2_n_s2;    // k_F in F = k_F Omega^2 (F_max at the propeller's top speed)

  template <class U>
  RotorParams<U> Cast() const {
    return {U(max_thrust_n), U(min_thrust_n), U(quadratic), U(voltage_exponent),
            U(nominal_voltage_v), U(time_constant_s), U(drag_torque_coeff_m),
            U(disc_area_m2), U(air_density_kg_m3), U(figure_of_merit), U(motor_esc_efficiency),
            U(spin_inertia_kg_m2), U(thrust_per_speed2_n_s2)};
  }
};

RotorParams<double> RotorParamsFromRobot(const robot::Robot& robot);

// (V / V_nom)^e, the thrust's voltage factor (e = 0 and e = 2 without pow(), which
// dominates a simulation step otherwise).
template <class T>
T VoltageScale(const RotorParams<T>& p, const T& voltage_v) {
  using std::pow;
  if (p.voltage_exponent == T(0)) return T(1);
  const T ratio = voltage_v / p.nominal_voltage_v;
  if (p.voltage_exponent == T(2)) return ratio * ratio;
  return pow(ratio, p.voltage_exponent);
}

// Steady thrust for command u at battery voltage v (N).
template <class T>
T SteadyThrust(const RotorParams<T>& p, const T& u, const T& voltage_v) {
  return p.max_thrust_n * VoltageScale(p, voltage_v) * ((T(1) - p.quadratic) * u + p.quadratic * u * u);
}

// Propeller speed Omega = sqrt(F / k_F) (rad/s) at thrust F >= 0.
template <class T>
T RotorSpeed(const RotorParams<T>& p, const T& thrust_n) {
  using std::sqrt;
  if (!(thrust_n > T(0))) return T(0);
  return sqrt(thrust_n / p.thrust_per_speed2_n_s2);
}

// The command u in [0, 1] whose steady thrust is `thrust_n` (clamped to the curve's range).
double CommandForThrust(const RotorParams<double>& p, double thrust_n, double voltage_v);

// Electrical power of one rotor (W) at thrust F >= 0 and axial inflow speed v_c.
template <class T>
T RotorElectricalPower(const RotorParams<T>& p, const T& thrust_n, const T& inflow_mps) {
  using std::sqrt;
  if (!(thrust_n > T(0))) return T(0);
  const T v_h = sqrt(thrust_n / (T(2) * p.air_density_kg_m3 * p.disc_area_m2));
  const T v_c = inflow_mps > -v_h ? inflow_mps : -v_h;
  const T half = v_c / T(2);
  const T ideal = thrust_n * (half + sqrt(half * half + v_h * v_h));
  return ideal / (p.figure_of_merit * p.motor_esc_efficiency);
}

}  // namespace capsule::dynamics
