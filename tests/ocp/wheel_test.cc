// Wheel segments solved with Ipopt: a dog-leg on the flat and a climb up a 10 degree
// incline, every limit checked at every knot.
#include <gtest/gtest.h>

#include <cmath>

#include "capsule/dynamics/wheel_ground_forces.h"
#include "capsule/ocp/solver.h"
#include "capsule/ocp/wheel.h"
#include "capsule/ocp/wheel_contact.h"
#include "test_problems.h"

namespace capsule::ocp {
namespace {

using dynamics::WheelIndex;

// A roll along `waypoints` over the ground `slope`, its warm start nominal_duration_s
// long over `knots` knots.
WheelSpec Roll(std::vector<Eigen::Vector2d> waypoints, double nominal_duration_s, int knots, SlopeFunction slope) {
  WheelSpec spec;
  spec.waypoints = std::move(waypoints);
  spec.nominal_duration_s = nominal_duration_s;
  spec.knots = knots;
  spec.slope = std::move(slope);
  return spec;
}

TEST(OcpWheel, InclineClimbKeepsEveryLimit) {
  const OcpParams& p = testing::DefaultParams();
  const OcpSettings s = testing::SettingsFromEnvironment();
  const dynamics::WheelParams<double>& params = p.wheel;
  const double incline = 10 * M_PI / 180;
  const WheelSpec spec =
      Roll({Eigen::Vector2d(1, 2), Eigen::Vector2d(3, 2), Eigen::Vector2d(6, 2.5)}, 11, 45,
           [incline](double x, double, double yaw) { return x > 3 ? std::atan(std::tan(incline) * std::cos(yaw)) : 0.0; });
  const WheelProblem wp(p, spec, s);
  const SolveResult r = Solve(wp.problem(), s.solver);
  ASSERT_TRUE(Succeeded(r.status)) << r.Summary();
  EXPECT_FALSE(r.worst.has_value()) << r.Summary();
  const WheelKnots k = wp.Decode(r.z);
  for (size_t i = 0; i < k.x.size(); ++i) {
    const auto& x = k.x[i];
    EXPECT_LE(std::abs(x[WheelIndex::kSpeed]), s.max_wheel_speed_mps + 1e-6);
    EXPECT_LE(std::abs(x[WheelIndex::kPitch] - RestPitch(params, k.slope_rad[i])), p.max_pitch_rad + 1e-6);
    const dynamics::Vec2<double> tau = dynamics::ServoTorque(params, x, k.u[i]);
    EXPECT_LE(tau.cwiseAbs().maxCoeff(), params.servo_torque_limit_n_m + 1e-6);
  }
  // The contact limits at every knot; the smallest slacks printed.
  const WheelContactSlack slack = ContactSlack(p, s, k);
  EXPECT_GE(slack.normal_n, -1e-6);
  EXPECT_GE(slack.friction_n, -1e-6);
  std::printf("contact slack: normal %.2f N (knot %d, wheel %d), friction %.2f N (knot %d, wheel %d)\n", slack.normal_n,
              slack.normal_knot, slack.normal_wheel, slack.friction_n, slack.friction_knot, slack.friction_wheel);
  EXPECT_NEAR(k.x.back()[WheelIndex::kX], 6, 1e-6);
  EXPECT_NEAR(k.x.back()[WheelIndex::kY], 2.5, 1e-6);
  const double energy = WheelEnergy(p, k);
  // Idle 4.9 W over the duration plus the climb m g h / efficiency: a few tens of joules.
  EXPECT_GT(energy, 4.9 * k.duration_s);
  EXPECT_LT(energy, 4.9 * k.duration_s + 60);
  std::printf("wheel: %s, T = %.2f s, energy %.1f J\n", r.Summary().c_str(), k.duration_s, energy);
}

// A hard start on a 10 degree slope: 0.10 m uphill from rest to rest in at most 0.8 s
// (nominal 0.2 s; T <= 4 T0). Without the contact rows the optimum's torque step at the
// start needs a ground that pulls; with them the same segment solves with every wheel's
// normal force above the margin and its friction within mu N.
TEST(OcpWheel, AHardStartOnASlopeKeepsTheWheelsOnTheGround) {
  const OcpParams& p = testing::DefaultParams();
  const double incline = 10 * M_PI / 180;
  const WheelSpec spec =
      Roll({Eigen::Vector2d(0, 0), Eigen::Vector2d(0.1, 0)}, 0.2, 11,
           [incline](double, double, double yaw) { return std::atan(std::tan(incline) * std::cos(yaw)); });
  OcpSettings s = testing::SettingsFromEnvironment();
  s.wheel_contact_limits = false;
  const WheelSolution without = SolveWheel(p, spec, s);
  ASSERT_TRUE(Succeeded(without.solved.status)) << without.solved.Summary();
  const WheelContactSlack free = ContactSlack(p, s, without.knots);
  const double min_normal_n = MinWheelNormalForce(p, s);
  EXPECT_LT(free.normal_n + min_normal_n, 0) << "the unlimited motion keeps its wheels loaded";
  s.wheel_contact_limits = true;
  const WheelSolution with = SolveWheel(p, spec, s);
  ASSERT_TRUE(Succeeded(with.solved.status)) << with.solved.Summary();
  EXPECT_FALSE(with.solved.worst.has_value()) << with.solved.Summary();
  const WheelContactSlack kept = ContactSlack(p, s, with.knots);
  EXPECT_GE(kept.normal_n, -1e-6);
  EXPECT_GE(kept.friction_n, -1e-6);
  std::printf("hard start: without the contact rows N >= %.2f N (knot %d), T %.2f s, %.1f J; with them N >= %.2f N "
              "(margin %.2f N), friction slack %.2f N, T %.2f s, %.1f J\n",
              free.normal_n + min_normal_n, free.normal_knot, without.knots.duration_s, WheelEnergy(p, without.knots),
              kept.normal_n + min_normal_n, min_normal_n, kept.friction_n, with.knots.duration_s,
              WheelEnergy(p, with.knots));
}

// The contact rows' forces in a hollow: on the ground z = 0.1 x^2 (slope atan(0.2 x),
// curvature 0.2 / (1 + 0.04 x^2)^1.5 per metre along the surface) each wheel's normal force
// at the warm start's knots is GroundForces' plus the bend's M s_dot^2 kappa / 2. The
// profile's 1 m window and cubic B-spline keep a linear gradient exactly, so away from
// the path's ends the curvature is the ground's own.
TEST(OcpWheel, ContactForcesFollowTheGroundsBend) {
  const OcpParams& p = testing::DefaultParams();
  const WheelSpec spec = Roll({Eigen::Vector2d(0, 0), Eigen::Vector2d(4, 0)}, 8, 17,
                              [](double x, double, double yaw) { return std::atan(0.2 * x * std::cos(yaw)); });
  const WheelProblem wp(p, spec, SettingsFromRobot(testing::DefaultRobot()));
  Eigen::VectorXd z(wp.problem().num_variables());
  wp.problem().InitialGuess(z.data());
  const WheelKnots k = wp.Decode(z);
  int checked = 0;
  for (size_t i = 0; i < k.x.size(); ++i) {
    const auto& x = k.x[i];
    const double at = x[WheelIndex::kX];
    if (at < 1 || at > 3) continue;
    dynamics::WheelEnvironment<double> env;
    env.slope_rad = std::atan(0.2 * at);
    const dynamics::WheelGroundForces<double> f = dynamics::GroundForces(p.wheel, dynamics::WheelState<double>(x),
                                                                         dynamics::WheelInput<double>(k.u[i]), env);
    const double kappa = 0.2 / std::pow(1 + 0.04 * at * at, 1.5);
    const double bend = p.wheel.total_mass_kg * x[WheelIndex::kSpeed] * x[WheelIndex::kSpeed] * kappa / 2;
    EXPECT_GT(bend, 0.01);
    for (int w = 0; w < 2; ++w) {
      EXPECT_NEAR(k.normal_n[i][w], f.normal_n[w] + bend, 1e-9) << "knot " << i << " wheel " << w + 1;
      // The friction need with the rows' 0.01 N smoothing, sqrt(F_t^2 + L^2 + eps^2).
      const double need = std::sqrt(std::pow(f.traction_n[w], 2) + std::pow(f.lateral_n[w], 2) + 1e-4);
      EXPECT_NEAR(k.friction_n[i][w], need, 1e-9);
    }
    ++checked;
  }
  EXPECT_GE(checked, 5);
}

}  // namespace
}  // namespace capsule::ocp

