#include "capsule/control/params.h"

namespace capsule::control {

AerialControllerParams AerialControllerParamsFromRobot(const robot::Robot& r) {
  const auto& J = r.body.inertia_kg_m2;
  return {r.control.aerial,           r.body.mass_kg,
          dynamics::MixerGeometryFromRobot(r), dynamics::RotorParamsFromRobot(r),
          dynamics::Vec3<double>(J[0], J[1], J[2]), r.wheels.inertia_kg_m2};
}

EstimatorParams EstimatorParamsFromRobot(const robot::Robot& r) {
  return {r.control.estimator, r.sim.mocap_noise_m, r.sim.mocap_delay_s};
}

WheelControllerParams WheelControllerParamsFromRobot(const robot::Robot& r) {
  return {r.control.terrestrial, r.control.transition, r.geometry.wheel_radius_m, r.geometry.track_m,
          dynamics::WheelParamsFromRobot(r)};
}

OnboardParams OnboardParamsFromRobot(const robot::Robot& r) {
  return {r.sim.control_rate_hz, AerialControllerParamsFromRobot(r), WheelControllerParamsFromRobot(r), r.control.mode};
}

SimulatorParams SimulatorParamsFromRobot(const robot::Robot& r) {
  return {dynamics::AerialParamsFromRobot(r), dynamics::WheelParamsFromRobot(r), r.wheels.friction_coefficient,
          dynamics::PowerParamsFromRobot(r), r.battery, r.sim, EstimatorParamsFromRobot(r), OnboardParamsFromRobot(r)};
}

FollowerParams FollowerParamsFromRobot(const robot::Robot& r) {
  return {dynamics::AerialParamsFromRobot(r), dynamics::WheelParamsFromRobot(r), r.planning.takeoff_spinup_s};
}

}  // namespace capsule::control
