#include "capsule/dynamics/power.h"

namespace capsule::dynamics {

PowerParams<double> PowerParamsFromRobot(const robot::Robot& r) {
  return {r.power.avionics_w, r.power.servo_idle_w, r.power.servo_torque_constant_n_m_per_a,
          r.power.servo_resistance_ohm, r.power.servo_gear_efficiency};
}

}  // namespace capsule::dynamics
