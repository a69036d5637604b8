// Steady flight power of the whole robot, from the rotor and power models (rotor.h,
// power.h) at the robot file's mass and drag: the figures the planner prices flight with.
//
// Frame W (z up), SI units. In steady flight at velocity v_W the two rotors together
// carry the weight and the body's linear drag (aerial_model.h):
//   F_W = m g z_W + c_d v_W,  each rotor |F_W| / 2,
// with axial inflow v_c = v_W . F_W / |F_W| (the air's speed into the discs along the
// thrust axis, as AerialRotorPower takes it), so
//   P(v_W) = P_idle + 2 P_rotor(|F_W| / 2, v_c)                                     (1)
// hover P_h = P(0); level flight P_level(v) = P((v, 0, 0)); vertical P_vert(v_z) = P((0, 0, v_z)).
// Level acceleration a from hover tilts the thrust: |F| = m sqrt(g^2 + a^2), v_c = 0,
//   P_acc(a) = P_idle + 2 P_rotor(m sqrt(g^2 + a^2) / 2, 0).                          (2)
// Energy-optimal cruise speed: v* = argmin over 0 < v <= v_max of P_level(v) / v (J/m).
// In (1) the drag's power grows as c_d v^2 / (2 FM eta) and the hover part falls as
// 1/v, so P_level / v falls up to v = sqrt(2 FM eta m g v_h / c_d) (65 m/s for the
// default robot): below that the speed limit binds. Profile power and quadratic drag,
// which would bring the optimum down, are not in the model.
#pragma once

#include <Eigen/Core>

#include "capsule/dynamics/aerial_model.h"
#include "capsule/dynamics/power.h"
#include "capsule/robot/robot.h"

namespace capsule::dynamics {

class FlightPower {
 public:
  explicit FlightPower(const robot::Robot& robot);
  FlightPower(const AerialParams<double>& aerial, const PowerParams<double>& power);

  // (1): electrical power [W] of steady flight at velocity v_W [m/s] (W frame).
  double Steady(const Eigen::Vector3d& v_W) const;
  double Hover() const { return Steady(Eigen::Vector3d::Zero()); }
  double Level(double speed_mps) const { return Steady(Eigen::Vector3d(speed_mps, 0, 0)); }
  double Vertical(double climb_mps) const { return Steady(Eigen::Vector3d(0, 0, climb_mps)); }
  // (2): electrical power [W] while accelerating level at `accel_mps2` from hover.
  double Accelerating(double accel_mps2) const;
  // v* of the header within (0, max_speed_mps] [m/s].
  double CruiseSpeed(double max_speed_mps) const;
  double idle_w() const { return power_.IdlePower(); }

 private:
  AerialParams<double> aerial_;
  PowerParams<double> power_;
};

}  // namespace capsule::dynamics
