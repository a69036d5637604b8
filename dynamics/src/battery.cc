#include "capsule/dynamics/battery.h"

#include <algorithm>
#include <cmath>

namespace capsule::dynamics {

namespace {
constexpr double kSecondsPerHour = 3600;
constexpr double kMaxStepS = 0.1;
}  // namespace

double OpenCircuitVoltage(const robot::Battery& b, double charge_ah) {
  const double soc = std::clamp(charge_ah / b.capacity_ah, 0.0, 1.0);
  return b.empty_voltage_v + soc * (b.full_voltage_v - b.empty_voltage_v);
}

double TerminalVoltage(const robot::Battery& b, double charge_ah, double power_w) {
  const double v_oc = OpenCircuitVoltage(b, charge_ah);
  const double disc = std::max(0.0, v_oc * v_oc - 4 * power_w * b.internal_resistance_ohm);
  return 0.5 * (v_oc + std::sqrt(disc));
}

double ChargeAfter(const robot::Battery& b, double charge_ah, double power_w, double duration_s) {
  if (!(duration_s > 0)) return charge_ah;
  const int steps = static_cast<int>(std::ceil(duration_s / kMaxStepS));
  const double dt = duration_s / steps;
  double q = charge_ah;
  for (int k = 0; k < steps; ++k) q -= power_w / TerminalVoltage(b, q, power_w) * dt / kSecondsPerHour;
  return q;
}

double ReserveChargeAh(const robot::Battery& b) { return b.reserve_fraction * b.capacity_ah; }

double EnergyBetweenJ(const robot::Battery& b, double q1_ah, double q2_ah) {
  // V_oc is linear in q: the integral is the mean of the ends times the charge.
  return (q2_ah - q1_ah) * kSecondsPerHour * 0.5 * (OpenCircuitVoltage(b, q1_ah) + OpenCircuitVoltage(b, q2_ah));
}

double UsableEnergyJ(const robot::Battery& b) { return EnergyBetweenJ(b, ReserveChargeAh(b), b.capacity_ah); }

}  // namespace capsule::dynamics
