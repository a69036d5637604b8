// Flight segments solved with Ipopt: a cruise past an obstacle, checked for every limit
// at every knot.
#include <gtest/gtest.h>

#include <cmath>

#include "capsule/ocp/flight.h"
#include "capsule/ocp/solver.h"
#include "test_problems.h"

namespace capsule::ocp {
namespace {

using dynamics::AerialIndex;

// The cruise past a sphere, solved and checked for every limit at every knot; its energy (J).
double CruisePastSphere(const OcpParams& p) {
  const OcpSettings s = testing::SettingsFromEnvironment();
  const FlightSpec spec = testing::HoverFlight(p, {Eigen::Vector3d(0, 0, 1.5), Eigen::Vector3d(5, 0, 1.5)}, 0, 5, 51);
  const testing::SphereObstacle sphere(Eigen::Vector3d(2.5, 0.45, 1.5), 0.3);
  const FlightProblem fp(p, spec, s, sphere);
  const SolveResult r = Solve(fp.problem(), s.solver);
  EXPECT_TRUE(Succeeded(r.status)) << r.Summary();
  if (!Succeeded(r.status)) return 0;
  EXPECT_FALSE(r.worst.has_value()) << r.Summary();
  const FlightKnots k = fp.Decode(r.z);
  for (size_t i = 0; i < k.x.size(); ++i) {
    const auto& x = k.x[i];
    Eigen::Vector3d grad;
    EXPECT_GE(sphere.Distance(x.segment<3>(AerialIndex::kPosition), &grad), p.clearance_m - 1e-5) << "knot " << i;
    EXPECT_LE(x.segment<3>(AerialIndex::kVelocity).norm(), s.max_air_speed_mps + 1e-5);
    for (int j = 0; j < 2; ++j) {
      EXPECT_LE(x[AerialIndex::kThrust + j], testing::DefaultRobot().rotors.max_thrust_n + 1e-6);
      EXPECT_GE(x[AerialIndex::kThrust + j], testing::DefaultRobot().rotors.min_thrust_n - 1e-6);
      EXPECT_LE(std::abs(x[AerialIndex::kTilt + j]), testing::DefaultRobot().servos.tilt_limit_deg * M_PI / 180 + 1e-6);
    }
    EXPECT_NEAR(x.segment<4>(AerialIndex::kQuaternion).norm(), 1.0, 0.01) << "knot " << i;
  }
  EXPECT_NEAR((k.x.back().segment<3>(0) - spec.waypoints.back()).norm(), 0.0, 1e-6);
  const double energy = FlightEnergy(p, k);
  // About 480 W of hover-like flight for a few seconds.
  EXPECT_GT(energy, 400 * k.duration_s);
  EXPECT_LT(energy, 700 * k.duration_s);
  std::printf("flight: %s, T = %.2f s, energy %.0f J\n", r.Summary().c_str(), k.duration_s, energy);
  return energy;
}

TEST(OcpFlight, CruisePastSphereKeepsEveryLimit) { CruisePastSphere(testing::DefaultParams()); }

// With the rotor drag (c_rd 0.2 N s/m, c_rm 0.01 N m s/m) in the flight model the same
// cruise solves within every limit and costs more energy: the drag takes work (measured
// 1524 J against 1522 J; about 0.4 N of drag force over the 5 m).
TEST(OcpFlight, CruiseWithRotorDragSolvesAndCostsMore) {
  OcpParams dragged = testing::DefaultParams();
  dragged.aerial.rotor_drag_n_s_m = 0.2;
  dragged.aerial.rotor_drag_moment_n_s = 0.01;
  const double with = CruisePastSphere(dragged);
  const double without = CruisePastSphere(testing::DefaultParams());
  EXPECT_GT(with, without);
}

}  // namespace
}  // namespace capsule::ocp
