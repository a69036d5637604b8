// The battery of the robot file (`battery:`), as the simulator draws it
// (control/simulator.h): the open-circuit voltage is linear in the charge q between
// empty_voltage_v (q = 0) and full_voltage_v (q = capacity_ah),
//   V_oc(q) = V_empty + (q / C) (V_full - V_empty),
// behind the internal resistance R. A draw of P [W] at the terminals takes the current
// I = P / V at the terminal voltage V = V_oc - I R, i.e. V = (V_oc + sqrt(V_oc^2 - 4 P R)) / 2,
// and dq/dt = -I. The usable part is the charge above battery.reserve_fraction x C; its
// energy at open circuit is the integral of V_oc dq over it.
#pragma once

#include "capsule/robot/robot.h"

namespace capsule::dynamics {

// V_oc at charge `charge_ah` (clamped to [0, C]) [V].
double OpenCircuitVoltage(const robot::Battery& b, double charge_ah);

// The terminal voltage while drawing `power_w` at charge `charge_ah` [V]; the
// voltage at the largest power the battery can give when `power_w` is above it.
double TerminalVoltage(const robot::Battery& b, double charge_ah, double power_w);

// The charge left after drawing `power_w` for `duration_s` from `charge_ah` [A h]
// (steps of at most 0.1 s, so V follows the charge). It may go below zero: then the
// battery could not have given that energy.
double ChargeAfter(const robot::Battery& b, double charge_ah, double power_w, double duration_s);

// The charge the reserve keeps [A h]: reserve_fraction x capacity_ah.
double ReserveChargeAh(const robot::Battery& b);

// The energy of the usable charge (full down to the reserve) at open circuit [J].
double UsableEnergyJ(const robot::Battery& b);

// The energy at open circuit between charges q1 < q2 [J].
double EnergyBetweenJ(const robot::Battery& b, double q1_ah, double q2_ah);

}  // namespace capsule::dynamics
