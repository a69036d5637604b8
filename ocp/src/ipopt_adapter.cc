// The adapter between capsule::ocp::Problem and Ipopt's TNLP interface.
#include <IpIpoptApplication.hpp>
#include <IpTNLP.hpp>

#include <algorithm>
#include <chrono>
#include <ctime>
#include <cmath>
#include <sstream>

#include "capsule/formats/enum_names.h"
#include "capsule/ocp/solver.h"

namespace capsule::ocp {
namespace {

class ProblemTnlp : public Ipopt::TNLP {
 public:
  ProblemTnlp(const Problem& p, bool exact_hessian)
      : p_(p), exact_hessian_(exact_hessian), z_(Eigen::VectorXd::Zero(p.num_variables())) {}

  bool get_nlp_info(Ipopt::Index& n, Ipopt::Index& m, Ipopt::Index& nnz_jac_g, Ipopt::Index& nnz_h_lag,
                    IndexStyleEnum& index_style) override {
    n = p_.num_variables();
    m = p_.num_constraints();
    nnz_jac_g = p_.num_jacobian_nonzeros();
    nnz_h_lag = exact_hessian_ ? p_.num_hessian_nonzeros() : 0;
    index_style = C_STYLE;
    return true;
  }
  bool get_bounds_info(Ipopt::Index, Ipopt::Number* x_l, Ipopt::Number* x_u, Ipopt::Index, Ipopt::Number* g_l,
                       Ipopt::Number* g_u) override {
    p_.VariableBounds(x_l, x_u);
    p_.ConstraintBounds(g_l, g_u);
    return true;
  }
  bool get_starting_point(Ipopt::Index, bool, Ipopt::Number* x, bool, Ipopt::Number*, Ipopt::Number*, Ipopt::Index,
                          bool, Ipopt::Number*) override {
    p_.InitialGuess(x);
    return true;
  }
  bool eval_f(Ipopt::Index, const Ipopt::Number* x, bool, Ipopt::Number& f) override {
    f = p_.Cost(x);
    return std::isfinite(f);
  }
  bool eval_grad_f(Ipopt::Index, const Ipopt::Number* x, bool, Ipopt::Number* g) override {
    p_.CostGradient(x, g);
    return true;
  }
  bool eval_g(Ipopt::Index, const Ipopt::Number* x, bool, Ipopt::Index, Ipopt::Number* g) override {
    p_.Constraints(x, g);
    return true;
  }
  bool eval_jac_g(Ipopt::Index, const Ipopt::Number* x, bool, Ipopt::Index, Ipopt::Index nele, Ipopt::Index* i_row,
                  Ipopt::Index* j_col, Ipopt::Number* values) override {
    if (values == nullptr) {
      for (Ipopt::Index k = 0; k < nele; ++k) {
        i_row[k] = p_.jacobian_rows()[k];
        j_col[k] = p_.jacobian_cols()[k];
      }
    } else {
      p_.JacobianValues(x, values);
    }
    return true;
  }
  bool eval_h(Ipopt::Index, const Ipopt::Number* x, bool, Ipopt::Number obj_factor, Ipopt::Index,
              const Ipopt::Number* lambda, bool, Ipopt::Index nele, Ipopt::Index* i_row, Ipopt::Index* j_col,
              Ipopt::Number* values) override {
    if (!exact_hessian_) return false;
    if (values == nullptr) {
      for (Ipopt::Index k = 0; k < nele; ++k) {
        i_row[k] = p_.hessian_rows()[k];
        j_col[k] = p_.hessian_cols()[k];
      }
    } else {
      p_.HessianValues(x, obj_factor, lambda, values);
    }
    return true;
  }
  void finalize_solution(Ipopt::SolverReturn, Ipopt::Index n, const Ipopt::Number* x, const Ipopt::Number*,
                         const Ipopt::Number*, Ipopt::Index, const Ipopt::Number*, const Ipopt::Number*,
                         Ipopt::Number obj, const Ipopt::IpoptData*, Ipopt::IpoptCalculatedQuantities*) override {
    z_ = Eigen::Map<const Eigen::VectorXd>(x, n);
    cost_ = obj;
  }
  bool intermediate_callback(Ipopt::AlgorithmMode, Ipopt::Index iter, Ipopt::Number, Ipopt::Number, Ipopt::Number,
                             Ipopt::Number, Ipopt::Number, Ipopt::Number, Ipopt::Number, Ipopt::Number, Ipopt::Index,
                             const Ipopt::IpoptData*, Ipopt::IpoptCalculatedQuantities*) override {
    iterations_ = iter;
    return true;
  }

  const Eigen::VectorXd& z() const { return z_; }
  double cost() const { return cost_; }
  int iterations() const { return iterations_; }

 private:
  const Problem& p_;
  bool exact_hessian_;
  Eigen::VectorXd z_;
  double cost_ = 0;
  int iterations_ = 0;
};

SolveStatus FromIpopt(Ipopt::ApplicationReturnStatus s) {
  switch (s) {
    case Ipopt::Solve_Succeeded: return SolveStatus::kSolved;
    case Ipopt::Solved_To_Acceptable_Level: return SolveStatus::kSolvedAcceptable;
    case Ipopt::Infeasible_Problem_Detected: return SolveStatus::kInfeasible;
    case Ipopt::Maximum_Iterations_Exceeded:
    case Ipopt::Maximum_CpuTime_Exceeded: return SolveStatus::kIterationLimit;
    case Ipopt::Restoration_Failed: return SolveStatus::kRestorationFailed;
    default: return SolveStatus::kFailed;
  }
}

const char* IpoptName(Ipopt::ApplicationReturnStatus s) {
  switch (s) {
    case Ipopt::Solve_Succeeded: return "Solve_Succeeded";
    case Ipopt::Solved_To_Acceptable_Level: return "Solved_To_Acceptable_Level";
    case Ipopt::Infeasible_Problem_Detected: return "Infeasible_Problem_Detected";
    case Ipopt::Search_Direction_Becomes_Too_Small: return "Search_Direction_Becomes_Too_Small";
    case Ipopt::Diverging_Iterates: return "Diverging_Iterates";
    case Ipopt::Maximum_Iterations_Exceeded: return "Maximum_Iterations_Exceeded";
    case Ipopt::Maximum_CpuTime_Exceeded: return "Maximum_CpuTime_Exceeded";
    case Ipopt::Restoration_Failed: return "Restoration_Failed";
    case Ipopt::Error_In_Step_Computation: return "Error_In_Step_Computation";
    case Ipopt::Not_Enough_Degrees_Of_Freedom: return "Not_Enough_Degrees_Of_Freedom";
    case Ipopt::Invalid_Number_Detected: return "Invalid_Number_Detected";
    default: return "Ipopt_Error";
  }
}

}  // namespace

// The names are Ipopt's values of hessian_approximation.
constexpr formats::EnumNames<HessianMode, 2> kHessianModeNames{
    {{HessianMode::kExact, "exact"}, {HessianMode::kLimitedMemory, "limited-memory"}}};

const char* ToString(HessianMode m) { return formats::NameOf(kHessianModeNames, m, "limited-memory"); }

constexpr formats::EnumNames<SolveStatus, 6> kSolveStatusNames{{
    {SolveStatus::kSolved, "solved"}, {SolveStatus::kSolvedAcceptable, "solved_acceptable"},
    {SolveStatus::kInfeasible, "infeasible"}, {SolveStatus::kIterationLimit, "iteration_limit"},
    {SolveStatus::kRestorationFailed, "restoration_failed"}, {SolveStatus::kFailed, "failed"}}};

const char* ToString(SolveStatus s) { return formats::NameOf(kSolveStatusNames, s, "failed"); }

std::string SolveResult::Summary() const {
  std::ostringstream s;
  s << ToString(status) << " (Ipopt " << ipopt_status << ") after " << iterations << " iterations, " << solve_time_s
    << " s, cost " << cost;
  if (worst) {
    s << "; worst violation: " << worst->constraint << " '" << worst->row.what << "'";
    if (worst->row.knot) s << " at knot " << *worst->row.knot;
    s << " by " << worst->amount;
  }
  return s.str();
}

std::optional<Violation> WorstViolation(const Problem& p, const Eigen::VectorXd& z, double tolerance) {
  std::optional<Violation> worst;
  auto consider = [&](double amount, const std::string& name, RowInfo info) {
    if (amount > tolerance && (!worst || amount > worst->amount)) worst = Violation{name, std::move(info), amount};
  };
  const int n = p.num_variables();
  Eigen::VectorXd lo(n), hi(n);
  p.VariableBounds(lo.data(), hi.data());
  for (size_t s = 0; s < p.variable_sets().size(); ++s) {
    const VariableHandle h{static_cast<int>(s)};
    const int o = p.layout().Offset(h);
    for (int i = 0; i < p.layout().Size(h); ++i) {
      const double v = z[o + i];
      consider(std::max(lo[o + i] - v, v - hi[o + i]), "bound " + p.variable_sets()[s].name,
               RowInfo{"entry " + std::to_string(i), std::nullopt});
    }
  }
  const int m = p.num_constraints();
  Eigen::VectorXd g(m), gl(m), gu(m);
  p.Constraints(z.data(), g.data());
  p.ConstraintBounds(gl.data(), gu.data());
  for (size_t c = 0; c < p.constraint_sets().size(); ++c) {
    const auto& set = *p.constraint_sets()[c];
    const int o = p.ConstraintOffset(static_cast<int>(c));
    for (int r = 0; r < set.size(); ++r) {
      const double amount = std::max(gl[o + r] - g[o + r], g[o + r] - gu[o + r]);
      if (amount > tolerance && (!worst || amount > worst->amount)) worst = Violation{set.name(), set.Describe(r), amount};
    }
  }
  return worst;
}

SolveResult Solve(const Problem& problem, const SolverOptions& options) {
  Ipopt::SmartPtr<Ipopt::IpoptApplication> app = IpoptApplicationFactory();
  app->RethrowNonIpoptException(false);
  auto opt = app->Options();
  opt->SetNumericValue("tol", options.tolerance);
  opt->SetNumericValue("constr_viol_tol", options.constraint_tolerance);
  opt->SetNumericValue("compl_inf_tol", options.complementarity_tolerance);
  opt->SetNumericValue("acceptable_tol", options.acceptable_tolerance);
  opt->SetNumericValue("acceptable_constr_viol_tol", 10 * options.constraint_tolerance);
  opt->SetIntegerValue("acceptable_iter", options.acceptable_iterations);
  opt->SetIntegerValue("max_iter", options.max_iterations);
  opt->SetNumericValue("max_cpu_time", options.max_cpu_time_s);
  opt->SetIntegerValue("print_level", options.print_level);
  const bool exact = options.hessian == HessianMode::kExact;
  opt->SetStringValue("hessian_approximation", ToString(options.hessian));
  if (!exact) opt->SetIntegerValue("limited_memory_max_history", options.lbfgs_memory);
  opt->SetStringValue("mu_strategy", options.adaptive_mu ? "adaptive" : "monotone");
  opt->SetNumericValue("mu_init", options.mu_init);
  opt->SetStringValue("linear_solver", "mumps");
  opt->SetIntegerValue("mumps_pivot_order", options.mumps_pivot_order);
  opt->SetIntegerValue("min_refinement_steps", options.min_refinement_steps);
  opt->SetIntegerValue("mumps_scaling", options.mumps_scaling);
  opt->SetIntegerValue("mumps_permuting_scaling", options.mumps_permuting_scaling);
  if (options.negative_curvature_tolerance > 0) {
    opt->SetNumericValue("neg_curv_test_tol", options.negative_curvature_tolerance);
  }
  opt->SetStringValue("sb", "yes");  // no banner
  if (!options.ipopt_options.empty()) {
    std::string text = options.ipopt_options;
    std::replace(text.begin(), text.end(), ';', '\n');
    std::istringstream in(text);
    if (!opt->ReadFromStream(*app->Jnlst(), in)) {
      SolveResult bad;
      bad.ipopt_status = "Invalid_Option";
      bad.z.resize(problem.num_variables());
      problem.InitialGuess(bad.z.data());
      return bad;
    }
  }

  SolveResult result;
  const auto start = std::chrono::steady_clock::now();
  const std::clock_t cpu_start = std::clock();
  Ipopt::ApplicationReturnStatus status = app->Initialize();
  Ipopt::SmartPtr<ProblemTnlp> tnlp = new ProblemTnlp(problem, exact);
  if (status == Ipopt::Solve_Succeeded) status = app->OptimizeTNLP(Ipopt::SmartPtr<Ipopt::TNLP>(GetRawPtr(tnlp)));
  result.solve_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  result.cpu_time_s = static_cast<double>(std::clock() - cpu_start) / CLOCKS_PER_SEC;
  result.status = FromIpopt(status);
  result.ipopt_status = IpoptName(status);
  result.iterations = tnlp->iterations();
  result.cost = tnlp->cost();
  result.z = tnlp->z();
  if (result.z.size() != problem.num_variables() || !result.z.allFinite()) {
    result.z.resize(problem.num_variables());
    problem.InitialGuess(result.z.data());
    if (Succeeded(result.status)) result.status = SolveStatus::kFailed;
  }
  result.worst = WorstViolation(problem, result.z, 10 * options.constraint_tolerance);
  return result;
}

}  // namespace capsule::ocp
