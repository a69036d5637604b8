#include "capsule/dynamics/aerial_model.h"

#include <cmath>

namespace capsule::dynamics {

AerialParams<double> AerialParamsFromRobot(const robot::Robot& r) {
  const auto& J = r.body.inertia_kg_m2;
  return {r.body.mass_kg,
          Vec3<double>(J[0], J[1], J[2]),
          r.geometry.rotor_spacing_m,
          r.geometry.rotor_height_m,
          r.geometry.com_offset_x_m,
          r.body.linear_drag_n_s_m,
          r.servos.time_constant_s,
          r.servos.rate_limit_deg_s * M_PI / 180,
          robot::kGravity,
          RotorParamsFromRobot(r)};
}

AerialState<double> HoverState(const AerialParams<double>& p, const Vec3<double>& p_WB, double yaw_rad) {
  using I = AerialIndex;
  AerialState<double> x = AerialState<double>::Zero();
  x.segment<3>(I::kPosition) = p_WB;
  x.segment<4>(I::kQuaternion) = QuaternionFromYawPitchRoll(yaw_rad, 0, 0);
  x.segment<2>(I::kThrust).setConstant(p.mass_kg * p.gravity_mps2 / 2);
  return x;
}

}  // namespace capsule::dynamics
