#include "capsule/dynamics/mixer.h"

#include <gtest/gtest.h>

#include <random>

#include "capsule/robot/robot_file.h"

namespace capsule::dynamics {
namespace {

MixerGeometry Geometry() { return MixerGeometryFromRobot(robot::LoadRobot("")); }

TEST(Mixer, InverseRoundTripOnRandomFeasibleInputs) {
  const MixerGeometry g = Geometry();
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> thrust(g.min_thrust_n, g.max_thrust_n);
  std::uniform_real_distribution<double> tilt(-g.tilt_limit_rad, g.tilt_limit_rad);
  for (int trial = 0; trial < 10000; ++trial) {
    ActuatorSetpoint a;
    a.thrust_n = Vec2<double>(thrust(rng), thrust(rng));
    a.tilt_rad = Vec2<double>(tilt(rng), tilt(rng));
    const Wrench w = MixerForward(g, a);
    const Wrench back = MixerForward(g, MixerInverse(g, w));
    ASSERT_NEAR(back.force_n, w.force_n, 1e-9);
    ASSERT_LT((back.torque_n_m - w.torque_n_m).cwiseAbs().maxCoeff(), 1e-9);
    // The inverse also recovers the actuators themselves (the map is one-to-one here).
    const ActuatorSetpoint inv = MixerInverse(g, w);
    ASSERT_LT((inv.thrust_n - a.thrust_n).cwiseAbs().maxCoeff(), 1e-9);
    ASSERT_LT((inv.tilt_rad - a.tilt_rad).cwiseAbs().maxCoeff(), 1e-9);
    // Allocation within limits leaves a feasible request untouched. Its feasible set
    // asks each rotor's vertical part F_i cos(theta_i) to reach F_min (mixer.h).
    if (std::min(a.thrust_n[0] * std::cos(a.tilt_rad[0]), a.thrust_n[1] * std::cos(a.tilt_rad[1])) <
        g.min_thrust_n) {
      continue;
    }
    const MixerResult alloc = MixerAllocate(g, w);
    ASSERT_FALSE(alloc.saturated);
    ASSERT_LT((alloc.actuators.thrust_n - a.thrust_n).cwiseAbs().maxCoeff(), 1e-9);
  }
}

TEST(Mixer, PapersMatrixIsTheSpecialCase) {
  MixerGeometry g = Geometry();
  g.com_offset_x_m = 0;
  g.drag_torque_coeff_m = 0;
  ActuatorSetpoint a;
  a.thrust_n = Vec2<double>(9.0, 7.0);
  a.tilt_rad = Vec2<double>(0.2, -0.1);
  const Wrench w = MixerForward(g, a);
  const double D = g.rotor_spacing_m, H = g.rotor_height_m;
  const double s1 = 9.0 * std::sin(0.2), c1 = 9.0 * std::cos(0.2);
  const double s2 = 7.0 * std::sin(-0.1), c2 = 7.0 * std::cos(-0.1);
  EXPECT_NEAR(w.force_n, c1 + c2, 1e-12);
  EXPECT_NEAR(w.torque_n_m[0], D / 2 * (c1 - c2), 1e-12);
  EXPECT_NEAR(w.torque_n_m[1], H * (s1 + s2), 1e-12);
  EXPECT_NEAR(w.torque_n_m[2], D / 2 * (s2 - s1), 1e-12);
}

TEST(Mixer, SaturationKeepsThrustAndRollFirst) {
  const MixerGeometry g = Geometry();
  // A huge pitch request at hover thrust: thrust and roll kept, pitch reduced.
  Wrench w;
  w.force_n = 17.6;
  w.torque_n_m = Vec3<double>(0.3, 5.0, 0.0);
  const MixerResult r = MixerAllocate(g, w);
  EXPECT_TRUE(r.saturated);
  EXPECT_NEAR(r.achieved.force_n, w.force_n, 1e-9);
  EXPECT_LE(r.actuators.tilt_rad.cwiseAbs().maxCoeff(), g.tilt_limit_rad + 1e-12);
  EXPECT_LE(r.actuators.thrust_n.maxCoeff(), g.max_thrust_n + 1e-9);
  EXPECT_GT(r.achieved.torque_n_m[1], 0.0);  // same direction, smaller
  EXPECT_LT(r.achieved.torque_n_m[1], w.torque_n_m[1]);
  // Too much thrust: clipped to both rotors at full thrust.
  w.force_n = 100;
  w.torque_n_m.setZero();
  const MixerResult full = MixerAllocate(g, w);
  EXPECT_TRUE(full.saturated);
  EXPECT_NEAR(full.achieved.force_n, 2 * g.max_thrust_n, 1e-9);
  // A large roll torque at low thrust keeps both rotors above their minimum.
  w.force_n = 4;
  w.torque_n_m = Vec3<double>(3.0, 0, 0);
  const MixerResult roll = MixerAllocate(g, w);
  EXPECT_TRUE(roll.saturated);
  EXPECT_GE(roll.actuators.thrust_n.minCoeff(), g.min_thrust_n - 1e-9);
  EXPECT_NEAR(roll.achieved.force_n, 4, 1e-9);
}

}  // namespace
}  // namespace capsule::dynamics
