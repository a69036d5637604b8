// A wheel-model state built from the entries a test cares about (tests only).
#pragma once

#include "capsule/dynamics/wheel_model.h"

namespace capsule::test_support {

// At the origin, heading along x_W, with this pitch [rad], speed [m/s], yaw rate and
// pitch rate [rad/s]; the other entries zero.
inline dynamics::WheelState<double> WheelAt(double pitch_rad, double speed_mps, double yaw_rate_rad_s,
                                            double pitch_rate_rad_s) {
  using I = dynamics::WheelIndex;
  dynamics::WheelState<double> x = dynamics::WheelState<double>::Zero();
  x[I::kPitch] = pitch_rad;
  x[I::kSpeed] = speed_mps;
  x[I::kYawRate] = yaw_rate_rad_s;
  x[I::kPitchRate] = pitch_rate_rad_s;
  return x;
}

}  // namespace capsule::test_support
