// Solving a Problem (problem.h) with Ipopt 3.11 (interior point, MUMPS for the linear
// systems). Ipopt's types stay in src/ipopt_adapter.cc; this header only names the
// options capsule sets and the outcome as a value.
//
// Hessian: exact (the Problem's own second derivatives, nested Jets) or Ipopt's
// limited-memory BFGS approximation; docs/ocp.md, "Solver" gives the measurements that
// chose the default.
#pragma once

#include <Eigen/Core>

#include <optional>
#include <string>

#include "capsule/ocp/problem.h"

namespace capsule::ocp {

enum class HessianMode {
  kExact,          // hessian_approximation exact: Problem::HessianValues
  kLimitedMemory,  // hessian_approximation limited-memory (L-BFGS, lbfgs_memory pairs)
};
const char* ToString(HessianMode m);

struct SolverOptions {
  HessianMode hessian = HessianMode::kExact;
  bool adaptive_mu = false;              // Ipopt mu_strategy adaptive (else monotone)
  double mu_init = 0.1;                  // Ipopt mu_init (1e-3: fewer wheel iterations, docs/ocp.md "Solver")
  // Ipopt neg_curv_test_tol: accept a step of positive curvature despite a wrong inertia
  // instead of regularising the Hessian (0 = Ipopt's default, off); docs/ocp.md, "Solver".
  double negative_curvature_tolerance = 1e-8;
  double tolerance = 1e-3;               // Ipopt tol (scaled NLP error; docs/ocp.md, "Solver")
  double constraint_tolerance = 1e-6;    // Ipopt constr_viol_tol (absolute, unscaled)
  // Ipopt compl_inf_tol (absolute; Ipopt's default 1e-4): the slack-multiplier products
  // at the returned point bound how far its cost can be from the optimum's; 1e-2 stops
  // 2-3 iterations sooner with the cost within 0.1 J of 2738 J (docs/ocp.md, "Solver").
  // Limits are unaffected: interior-point iterates keep every bound, and constr_viol_tol
  // holds the constraint rows.
  double complementarity_tolerance = 1e-2;
  double acceptable_tolerance = 1e-2;    // Ipopt acceptable_tol
  int acceptable_iterations = 5;         // Ipopt acceptable_iter
  int max_iterations = 1000;             // Ipopt max_iter
  double max_cpu_time_s = 60;            // Ipopt max_cpu_time
  int lbfgs_memory = 20;                 // limited_memory_max_history
  // Linear algebra (docs/ocp.md, "Solver"): MUMPS' fill-reducing ordering, 0 = AMD
  // (Ipopt's default 7 lets MUMPS choose; it took AMF, 23 % more work here), and no
  // iterative refinement of a solve whose residual is already small (Ipopt's default 1).
  int mumps_pivot_order = 0;             // Ipopt mumps_pivot_order
  int min_refinement_steps = 0;          // Ipopt min_refinement_steps
  // MUMPS' own scaling (ICNTL(8); Ipopt's default 77 = MUMPS chooses) and permuting
  // scaling (ICNTL(6); default 7): 0 = none, 8 % fewer instructions, same iterations.
  int mumps_scaling = 0;                 // Ipopt mumps_scaling
  int mumps_permuting_scaling = 0;       // Ipopt mumps_permuting_scaling
  int print_level = 0;                   // Ipopt print_level (0 quiet .. 12)
  // More Ipopt options as in an ipopt.opt file ("name value" per line or ';'-separated),
  // read after the ones above (so they override them); for experiments (bench/ocp_bench).
  std::string ipopt_options;
};

enum class SolveStatus {
  kSolved,               // converged to tolerance
  kSolvedAcceptable,     // converged to the acceptable tolerance
  kInfeasible,           // Ipopt detected local infeasibility
  kIterationLimit,       // max_iter or max_cpu_time reached
  kRestorationFailed,
  kFailed,               // any other Ipopt error
};
const char* ToString(SolveStatus s);
inline bool Succeeded(SolveStatus s) { return s == SolveStatus::kSolved || s == SolveStatus::kSolvedAcceptable; }

// The most violated constraint row (or variable bound) at the returned point.
struct Violation {
  std::string constraint;   // the constraint set's name, or "bound <variable set>"
  RowInfo row;
  double amount = 0;        // how far outside its bounds, in the row's unit
};

struct SolveResult {
  SolveStatus status = SolveStatus::kFailed;
  std::string ipopt_status;  // Ipopt's own return code, for people
  int iterations = 0;
  double cost = 0;
  double solve_time_s = 0;  // wall clock
  double cpu_time_s = 0;    // this process's CPU time during the solve (one core: Ipopt, MUMPS seq)
  Eigen::VectorXd z;         // the last iterate
  std::optional<Violation> worst;  // the largest violation above constraint_tolerance
  std::string Summary() const;
};

SolveResult Solve(const Problem& problem, const SolverOptions& options);

// The largest bound or constraint violation of z (none above `tolerance`: empty).
std::optional<Violation> WorstViolation(const Problem& problem, const Eigen::VectorXd& z, double tolerance);

}  // namespace capsule::ocp
