// Every constraint set's Jacobian block and every cost term's gradient of the ocp
// problems against central finite differences, at a perturbed warm start (one test that
// walks all of them); then every part's Hessian (sum lambda d2 g, d2 cost) and the merged
// Hessian of the Lagrangian against central differences of the analytic gradients.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <random>
#include <string>
#include <vector>

#include "capsule/ocp/flight.h"
#include "capsule/ocp/wheel.h"
#include "test_problems.h"

namespace capsule::ocp {
namespace {

// Relative-absolute tolerance of the comparison: |analytic - fd| <= kTol (1 + |fd|).
constexpr double kTol = 2e-5;
constexpr double kStep = 1e-6;

void CheckProblem(const Problem& p, const Eigen::VectorXd& z0, const std::string& label) {
  const int n = p.num_variables();
  const Layout& layout = p.layout();
  int checked_sets = 0;
  for (size_t c = 0; c < p.constraint_sets().size(); ++c) {
    const ConstraintSet& set = *p.constraint_sets()[c];
    const std::vector<JacobianEntry> entries = set.Structure(layout);
    std::vector<double> values(entries.size());
    set.Jacobian(VariableView(layout, z0.data()), values.data());
    Eigen::MatrixXd analytic = Eigen::MatrixXd::Zero(set.size(), n);
    for (size_t e = 0; e < entries.size(); ++e) analytic(entries[e].row, entries[e].col) += values[e];
    Eigen::MatrixXd fd(set.size(), n);
    Eigen::VectorXd gp(set.size()), gm(set.size());
    for (int j = 0; j < n; ++j) {
      Eigen::VectorXd zp = z0, zm = z0;
      zp[j] += kStep;
      zm[j] -= kStep;
      set.Evaluate(VariableView(layout, zp.data()), gp);
      set.Evaluate(VariableView(layout, zm.data()), gm);
      fd.col(j) = (gp - gm) / (2 * kStep);
    }
    const Eigen::ArrayXXd err = (analytic - fd).array().abs() / (1 + fd.array().abs());
    Eigen::Index r, col;
    const double worst = err.maxCoeff(&r, &col);
    EXPECT_LT(worst, kTol) << label << ": constraint set '" << set.name() << "' row " << r << " ("
                           << set.Describe(static_cast<int>(r)).what << ") column " << col << ": analytic "
                           << analytic(r, col) << " vs fd " << fd(r, col);
    // Declared sparsity covers every nonzero of the finite differences.
    for (int i = 0; i < set.size(); ++i) {
      for (int j = 0; j < n; ++j) {
        if (std::abs(fd(i, j)) > 1e-6) {
          bool declared = false;
          for (const auto& e : entries) declared |= e.row == i && e.col == j;
          ASSERT_TRUE(declared) << label << ": '" << set.name() << "' row " << i << " depends on column " << j
                                << " outside its declared sparsity";
        }
      }
    }
    ++checked_sets;
  }
  for (const auto& cost : p.cost_terms()) {
    Eigen::VectorXd grad = Eigen::VectorXd::Zero(n);
    cost->AddGradient(VariableView(layout, z0.data()), grad);
    double worst = 0;
    int worst_j = 0;
    double fd_worst = 0;
    for (int j = 0; j < n; ++j) {
      Eigen::VectorXd zp = z0, zm = z0;
      zp[j] += kStep;
      zm[j] -= kStep;
      const double fd = (cost->Evaluate(VariableView(layout, zp.data())) - cost->Evaluate(VariableView(layout, zm.data()))) / (2 * kStep);
      const double e = std::abs(grad[j] - fd) / (1 + std::abs(fd));
      if (e > worst) worst = e, worst_j = j, fd_worst = fd;
    }
    // Energy sums hundreds of watts over the knots: allow for the finite difference's round-off.
    EXPECT_LT(worst, 1e-4) << label << ": cost '" << cost->name() << "' column " << worst_j << ": analytic "
                           << grad[worst_j] << " vs fd " << fd_worst;
  }
  EXPECT_GE(checked_sets, 1);
}

// Dense symmetric matrix of a lower-triangle entry list.
Eigen::MatrixXd DenseSymmetric(const std::vector<HessianEntry>& entries, const std::vector<double>& values, int n) {
  Eigen::MatrixXd H = Eigen::MatrixXd::Zero(n, n);
  for (size_t e = 0; e < entries.size(); ++e) {
    EXPECT_GE(entries[e].row, entries[e].col) << "entry " << e << " above the diagonal";
    H(entries[e].row, entries[e].col) += values[e];
    if (entries[e].row != entries[e].col) H(entries[e].col, entries[e].row) += values[e];
  }
  return H;
}

// Compares an analytic Hessian with central differences of an analytic gradient and
// checks that every nonzero of the differences lies in the declared pattern.
void CompareHessian(const Eigen::MatrixXd& analytic, const std::vector<HessianEntry>& entries,
                    const std::function<Eigen::VectorXd(const Eigen::VectorXd&)>& gradient, const Eigen::VectorXd& z0,
                    const std::string& what) {
  constexpr double kHessStep = 1e-6, kHessTol = 1e-4;
  const int n = static_cast<int>(z0.size());
  Eigen::MatrixXd fd(n, n);
  for (int j = 0; j < n; ++j) {
    Eigen::VectorXd zp = z0, zm = z0;
    zp[j] += kHessStep;
    zm[j] -= kHessStep;
    fd.col(j) = (gradient(zp) - gradient(zm)) / (2 * kHessStep);
  }
  const Eigen::ArrayXXd err = (analytic - fd).array().abs() / (1 + fd.array().abs());
  Eigen::Index r, c;
  const double worst = err.maxCoeff(&r, &c);
  EXPECT_LT(worst, kHessTol) << what << ": Hessian (" << r << ", " << c << "): analytic " << analytic(r, c)
                             << " vs fd " << fd(r, c);
  Eigen::MatrixXi declared = Eigen::MatrixXi::Zero(n, n);
  for (const auto& e : entries) declared(e.row, e.col) = declared(e.col, e.row) = 1;
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j <= i; ++j) {
      if (std::abs(fd(i, j)) > 1e-6 * (1 + fd.cwiseAbs().maxCoeff())) {
        ASSERT_TRUE(declared(i, j)) << what << ": Hessian nonzero (" << i << ", " << j << ") = " << fd(i, j)
                                    << " outside the declared pattern";
      }
    }
  }
}

void CheckHessians(const Problem& p, const Eigen::VectorXd& z0, const std::string& label) {
  const int n = p.num_variables();
  const Layout& layout = p.layout();
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> d(-1, 1);
  Eigen::VectorXd lambda(p.num_constraints());
  for (int i = 0; i < lambda.size(); ++i) lambda[i] = d(rng);
  for (size_t c = 0; c < p.constraint_sets().size(); ++c) {
    const ConstraintSet& set = *p.constraint_sets()[c];
    const double* lam = lambda.data() + p.ConstraintOffset(static_cast<int>(c));
    const std::vector<JacobianEntry> jac = set.Structure(layout);
    auto gradient = [&](const Eigen::VectorXd& z) {
      std::vector<double> values(jac.size());
      set.Jacobian(VariableView(layout, z.data()), values.data());
      Eigen::VectorXd g = Eigen::VectorXd::Zero(n);
      for (size_t e = 0; e < jac.size(); ++e) g[jac[e].col] += lam[jac[e].row] * values[e];
      return g;
    };
    const std::vector<HessianEntry> entries = set.HessianStructure(layout);
    std::vector<double> values(entries.size(), 0.0);
    set.Hessian(VariableView(layout, z0.data()), lam, values.data());
    CompareHessian(DenseSymmetric(entries, values, n), entries, gradient, z0,
                   label + ": constraint set '" + set.name() + "'");
  }
  for (const auto& cost : p.cost_terms()) {
    auto gradient = [&](const Eigen::VectorXd& z) {
      Eigen::VectorXd g = Eigen::VectorXd::Zero(n);
      cost->AddGradient(VariableView(layout, z.data()), g);
      return Eigen::VectorXd(0.7 * g);
    };
    const std::vector<HessianEntry> entries = cost->HessianStructure(layout);
    std::vector<double> values(entries.size(), 0.0);
    cost->Hessian(VariableView(layout, z0.data()), 0.7, values.data());
    CompareHessian(DenseSymmetric(entries, values, n), entries, gradient, z0, label + ": cost '" + cost->name() + "'");
  }
  // The merged Hessian of the Lagrangian, sigma_f = 0.7.
  std::vector<HessianEntry> merged;
  for (int e = 0; e < p.num_hessian_nonzeros(); ++e) merged.push_back({p.hessian_rows()[e], p.hessian_cols()[e]});
  std::vector<double> values(merged.size());
  p.HessianValues(z0.data(), 0.7, lambda.data(), values.data());
  auto lagrangian_gradient = [&](const Eigen::VectorXd& z) {
    Eigen::VectorXd g(n);
    p.CostGradient(z.data(), g.data());
    g *= 0.7;
    std::vector<double> jv(p.num_jacobian_nonzeros());
    p.JacobianValues(z.data(), jv.data());
    for (size_t e = 0; e < jv.size(); ++e) g[p.jacobian_cols()[e]] += lambda[p.jacobian_rows()[e]] * jv[e];
    return g;
  };
  CompareHessian(DenseSymmetric(merged, values, n), merged, lagrangian_gradient, z0, label + ": Lagrangian");
}

void CheckFlightProblem(const OcpParams& p, const std::string& label) {
  OcpSettings s = SettingsFromRobot(testing::DefaultRobot());
  s.time_weight_j_per_s = 3;  // include the time cost
  const FlightSpec spec = testing::HoverFlight(p, {Eigen::Vector3d(0, 0, 1), Eigen::Vector3d(1.5, 0.3, 1.4)}, 0.3, 2.0, 6);
  const testing::SphereObstacle sphere(Eigen::Vector3d(0.8, 1.0, 1.2), 0.4);
  const FlightProblem fp(p, spec, s, sphere);
  Eigen::VectorXd z(fp.problem().num_variables());
  fp.problem().InitialGuess(z.data());
  // Move away from the warm start's symmetric, zero-rate point so every term is exercised.
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> d(-1, 1);
  for (int i = 0; i < z.size() - 1; ++i) z[i] += 0.05 * d(rng);
  CheckProblem(fp.problem(), z, label);
  CheckHessians(fp.problem(), z, label);
}

TEST(OcpJacobians, FlightProblemEveryConstraintAndCost) { CheckFlightProblem(testing::DefaultParams(), "flight"); }

// With the rotor drag (dynamics/aerial_model.h) the velocity rows are nonlinear and the
// velocity joins the defects' Hessian variables.
TEST(OcpJacobians, FlightProblemWithRotorDrag) {
  OcpParams p = testing::DefaultParams();
  p.aerial.rotor_drag_n_s_m = 0.2;
  p.aerial.rotor_drag_moment_n_s = 0.01;
  CheckFlightProblem(p, "flight with rotor drag");
}

TEST(OcpJacobians, WheelProblemEveryConstraintAndCost) {
  OcpSettings s = SettingsFromRobot(testing::DefaultRobot());
  s.time_weight_j_per_s = 3;
  WheelSpec spec;
  spec.waypoints = {Eigen::Vector2d(0, 0), Eigen::Vector2d(1, 0), Eigen::Vector2d(2, 0.5)};
  spec.nominal_duration_s = 5;
  spec.knots = 6;
  // A ground whose gradient (0.05 x, 0.03) varies along the path: the slope under each
  // knot moves with the knot's position and heading.
  spec.slope = [](double x, double, double yaw) { return std::atan(0.05 * x * std::cos(yaw) + 0.03 * std::sin(yaw)); };
  // An obstacle beside the path's bend, in the ground plane (a disc: the sphere's
  // section at z = 0): the clearance rows at the knots and the chords' midpoints.
  const testing::SphereObstacle post(Eigen::Vector3d(1.1, 0.7, 0), 0.2);
  spec.obstacles = &post;
  const WheelProblem wp(testing::DefaultParams(), spec, s);
  Eigen::VectorXd z(wp.problem().num_variables());
  wp.problem().InitialGuess(z.data());
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> d(-1, 1);
  for (int i = 0; i < z.size() - 1; ++i) z[i] += 0.05 * d(rng);
  // Keep the speeds away from zero, where rolling resistance's tanh(v / 0.01) is steep.
  for (int k = 0; k < 6; ++k) z[k * 9 + dynamics::WheelIndex::kSpeed] = 0.3 + 0.1 * d(rng);
  // The contact rows are among the sets checked (their slope and curvature vary along
  // this ground).
  bool contact = false, clearance = false;
  for (const auto& set : wp.problem().constraint_sets()) {
    contact |= set->name() == "wheel contact";
    clearance |= set->name() == "obstacle clearance";
  }
  EXPECT_TRUE(contact);
  EXPECT_TRUE(clearance);
  CheckProblem(wp.problem(), z, "wheel");
  CheckHessians(wp.problem(), z, "wheel");
}

}  // namespace
}  // namespace capsule::ocp
