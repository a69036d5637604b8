// The aerial residual's written-out Jacobian against central finite differences and
// against Ceres' automatic differentiation of the same residual, and the fit with each
// of them on the same simulated logs: the same estimates and sigmas.
#include "capsule/sysid/aerial_residual.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "capsule/robot/robot_file.h"
#include "capsule/sysid/aerial_fit.h"
#include "fit_check.h"
#include "simulated_log.h"

namespace capsule::sysid {
namespace {

constexpr int kCols = kAerialJacobianColumns;

// A sample and model of plausible magnitudes, every term non-zero (the rotor drag, a
// payload, all three body rates, the rotors' and assemblies' momentum torque).
void RandomCase(std::mt19937& rng, AerialSample* s, AerialResidualModel* model, double* z, double* bias) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  double* fields[] = {s->f,  s->wdot, s->w,    s->v_B, s->a1,   s->a2,   s->m1,     s->m2,     s->s1,
                      s->s2, s->t_a1, s->t_a2, s->rd_e, s->rd_g, s->rd_h, s->t_rd_e, s->ww, s->hr};
  for (double* v : fields) {
    for (int c = 0; c < 3; ++c) v[c] = 2.0 * u(rng);
  }
  s->payload_kg = 0.3 * (1.0 + u(rng));
  const double prior[kAerialUnknownCount] = {15.0, 0.6, 0.015, 0.014, 0.011, 0.016, -0.06, 0.002, 0.1, 0.2, 0.01, 1.8};
  for (int j = 0; j < kAerialUnknownCount; ++j) {
    model->prior[j] = prior[j];
    model->scale[j] = std::max(std::abs(prior[j]), 0.01);
    z[j] = 0.2 * u(rng);
  }
  model->sigma_f = 0.3;
  model->sigma_w = 2.0;
  for (int c = 0; c < 3; ++c) bias[c] = 0.1 * u(rng);
}

TEST(AerialResidual, JacobianMatchesCentralDifferences) {
  std::mt19937 rng(3);
  for (int trial = 0; trial < 50; ++trial) {
    AerialSample s{};
    AerialResidualModel model;
    double x[kCols];  // z, then the bias
    RandomCase(rng, &s, &model, x, x + kAerialUnknownCount);
    double r[6], jac[6 * kCols];
    EvaluateAerialResidual(s, model, x, x + kAerialUnknownCount, r, jac);
    for (int c = 0; c < kCols; ++c) {
      const double h = 1e-6;
      double xp[kCols], xm[kCols];
      std::copy(x, x + kCols, xp);
      std::copy(x, x + kCols, xm);
      xp[c] += h;
      xm[c] -= h;
      double rp[6], rm[6];
      EvaluateAerialResidual(s, model, xp, xp + kAerialUnknownCount, rp, nullptr);
      EvaluateAerialResidual(s, model, xm, xm + kAerialUnknownCount, rm, nullptr);
      for (int row = 0; row < 6; ++row) {
        const double fd = (rp[row] - rm[row]) / (2 * h);
        EXPECT_NEAR(jac[row * kCols + c], fd, 1e-6 * std::max(1.0, std::abs(fd)))
            << "trial " << trial << " row " << row << " column " << c;
      }
    }
  }
}

TEST(AerialResidual, JacobianMatchesAutomaticDifferentiation) {
  std::mt19937 rng(5);
  for (int trial = 0; trial < 50; ++trial) {
    AerialSample s{};
    AerialResidualModel model;
    double z[kAerialUnknownCount], bias[3];
    RandomCase(rng, &s, &model, z, bias);
    double r[6], jac[6 * kCols], r_ad[6], jac_ad[6 * kCols];
    EvaluateAerialResidual(s, model, z, bias, r, jac);
    EvaluateAerialResidualAutoDiff(s, model, z, bias, r_ad, jac_ad);
    for (int row = 0; row < 6; ++row) {
      EXPECT_NEAR(r[row], r_ad[row], 1e-12 * std::max(1.0, std::abs(r_ad[row])));
      for (int c = 0; c < kCols; ++c) {
        const double ad = jac_ad[row * kCols + c];
        EXPECT_NEAR(jac[row * kCols + c], ad, 1e-12 * std::max(1.0, std::abs(ad)))
            << "trial " << trial << " row " << row << " column " << c;
      }
    }
  }
}

// The torque side's weights: for w_dot continuous and linear within each step (a random
// one, w integrated exactly), the gyro's derivative sum_j j w_k+j / (dt sum_j j^2) is
// exactly sum_j c_j w_dot_k+j; and for N = 1 the trapezoid of the steps (1/4, 1/2, 1/4).
TEST(AerialResidual, AveragingWeightsAverageLikeTheDerivative) {
  const std::vector<double> one = AveragingWeights(1);
  ASSERT_EQ(one.size(), 3u);
  EXPECT_NEAR(one[0], 0.25, 1e-15);
  EXPECT_NEAR(one[1], 0.5, 1e-15);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-3.0, 3.0);
  for (int n = 1; n <= 4; ++n) {
    const std::vector<double> c = AveragingWeights(n);
    ASSERT_EQ(c.size(), static_cast<std::size_t>(2 * n + 1));
    double sum_c = 0.0;
    for (double v : c) sum_c += v;
    EXPECT_NEAR(sum_c, 1.0, 1e-14);
    const double dt = 0.0025;
    double sum_j2 = 0.0;
    for (int j = -n; j <= n; ++j) sum_j2 += j * j;
    for (int trial = 0; trial < 20; ++trial) {
      std::vector<double> wdot(static_cast<std::size_t>(2 * n + 1)), w(wdot.size());
      for (double& v : wdot) v = u(rng);
      w[0] = u(rng);
      for (std::size_t m = 1; m < w.size(); ++m) w[m] = w[m - 1] + dt * 0.5 * (wdot[m - 1] + wdot[m]);
      double derivative = 0.0, average = 0.0;
      for (int j = -n; j <= n; ++j) {
        const std::size_t i = static_cast<std::size_t>(j + n);
        derivative += j * w[i] / (dt * sum_j2);
        average += c[i] * wdot[i];
      }
      EXPECT_NEAR(average, derivative, 1e-9 * std::max(1.0, std::abs(derivative))) << "N " << n;
    }
  }
}

// The fit with the written-out Jacobian and with automatic differentiation on the same
// log: the same delays, and every estimate and sigma to 1e-9 relative.
void ExpectSameFitBothWays(const LogSeries& log, AerialFitOptions options) {
  const robot::Robot prior = testing::RigidBody(robot::LoadRobot(""));
  options.analytic_derivatives = true;
  const AerialFitResult analytic = FitAerial(log, prior, options);
  options.analytic_derivatives = false;
  const AerialFitResult automatic = FitAerial(log, prior, options);
  ASSERT_EQ(analytic.status, automatic.status) << analytic.summary;
  EXPECT_EQ(analytic.gyro_delay_s, automatic.gyro_delay_s);
  EXPECT_EQ(analytic.accel_delay_s, automatic.accel_delay_s);
  ASSERT_EQ(analytic.parameters.size(), automatic.parameters.size());
  for (std::size_t i = 0; i < analytic.parameters.size(); ++i) {
    const FitParameter& a = analytic.parameters[i];
    const FitParameter& b = automatic.parameters[i];
    std::cout << a.key << " analytic " << a.estimate << " +- " << a.sigma << ", automatic " << b.estimate << " +- "
              << b.sigma << "\n";
    EXPECT_EQ(a.identifiable, b.identifiable) << a.key;
    EXPECT_NEAR(a.estimate, b.estimate, 1e-9 * std::abs(b.estimate)) << a.key;
    EXPECT_NEAR(a.sigma, b.sigma, 1e-9 * std::abs(b.sigma)) << a.key;
  }
}

TEST(AerialResidual, FitIsTheSameWithAutomaticDifferentiation) {
  testing::SimOptions o;
  o.duration_s = 20.0;
  ExpectSameFitBothWays(testing::Simulate(testing::Truth(), o), {});
}

TEST(AerialResidual, RotorDragFitIsTheSameWithAutomaticDifferentiation) {
  const robot::Robot truth = testing::WithRotorDrag(testing::Truth());
  testing::SimOptions o;
  o.duration_s = 20.0;
  o.navigation_with_imu = true;
  AerialFitOptions options;
  options.fit_rotor_drag = true;
  ExpectSameFitBothWays(testing::Simulate(truth, o), options);
}

}  // namespace
}  // namespace capsule::sysid
