#include "capsule/dynamics/aerial_model.h"

#include <cmath>

#include "capsule/dynamics/integrator.h"

namespace capsule::dynamics {

AerialParams<double> AerialParamsFromRobot(const robot::Robot& r) {
  const auto& J = r.body.inertia_kg_m2;
  return {r.body.mass_kg,
          Vec3<double>(J[0], J[1], J[2]),
          r.wheels.inertia_kg_m2,
          r.geometry.rotor_spacing_m,
          r.geometry.rotor_height_m,
          r.geometry.com_offset_x_m,
          r.body.linear_drag_n_s_m,
          r.servos.time_constant_s,
          r.servos.rate_limit_deg_s * M_PI / 180,
          robot::kGravity,
          RotorParamsFromRobot(r),
          r.rotors.rotor_drag_n_s_m,
          r.rotors.rotor_drag_moment_n_s};
}

AerialState<double> HoverState(const AerialParams<double>& p, const Vec3<double>& p_WB, double yaw_rad) {
  using I = AerialIndex;
  AerialState<double> x = AerialState<double>::Zero();
  x.segment<3>(I::kPosition) = p_WB;
  x.segment<4>(I::kQuaternion) = QuaternionFromYawPitchRoll(yaw_rad, 0, 0);
  x.segment<2>(I::kThrust).setConstant(p.mass_kg * p.gravity_mps2 / 2);
  return x;
}

AerialState<double> TiltRateImpulse(const AerialParams<double>& p, const AerialState<double>& x,
                                    const Vec2<double>& rate_before, const Vec2<double>& tilt_cmd_rad) {
  using I = AerialIndex;
  double jump = 0;
  for (int i = 0; i < 2; ++i) jump += ServoTiltRate(p, x[I::kTilt + i], tilt_cmd_rad[i]) - rate_before[i];
  AerialState<double> out = x;
  out[I::kRate + 1] -= p.assembly_inertia_kg_m2 * jump / p.inertia_kg_m2[1];
  return out;
}

AerialState<double> AerialStep(const AerialParams<double>& p, const AerialState<double>& x,
                               const AerialInput<double>& u, double voltage_v, double dt_s,
                               Vec2<double>* tilt_rate_rad_s) {
  using I = AerialIndex;
  const Vec2<double> command = u.segment<2>(I::kTiltCommand);
  AerialState<double> y = TiltRateImpulse(p, x, *tilt_rate_rad_s, command);
  y = Rk4Step(y, dt_s, [&](const AerialState<double>& s) { return AerialDerivative(p, s, u, voltage_v); });
  y.segment<4>(I::kQuaternion).normalize();
  for (int i = 0; i < 2; ++i) (*tilt_rate_rad_s)[i] = ServoTiltRate(p, y[I::kTilt + i], command[i]);
  return y;
}

Vec2<double> AerialServoTorque(const AerialParams<double>& p, const AerialState<double>& x,
                               const AerialInput<double>& u, double voltage_v) {
  using I = AerialIndex;
  const AerialState<double> dx = AerialDerivative(p, x, u, voltage_v);
  Vec2<double> rate, accel;
  ServoTiltMotion(p, Vec2<double>(x.segment<2>(I::kTilt)), Vec2<double>(u.segment<2>(I::kTiltCommand)), &rate,
                  &accel);
  Vec2<double> torque;
  for (int i = 0; i < 2; ++i) {
    const double th = x[I::kTilt + i];
    const double spin = SpinDirection(i) * p.rotor.spin_inertia_kg_m2 * RotorSpeed(p.rotor, x[I::kThrust + i]);
    torque[i] = p.assembly_inertia_kg_m2 * (dx[I::kRate + 1] + accel[i]) +
                spin * (x[I::kRate + 2] * std::sin(th) - x[I::kRate] * std::cos(th));
  }
  return torque;
}

}  // namespace capsule::dynamics
