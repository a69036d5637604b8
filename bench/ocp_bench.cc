// ocp: solve time, iterations and problem size of a 10 s flight segment at 100 knots and
// a 50 m wheel segment, with the exact Hessian and with Ipopt's limited-memory BFGS.
// Solve time as CPU time of this process (Ipopt and sequential MUMPS run on one core;
// the wall time on the shared machine is printed beside it). Each exact-Hessian problem
// is solved --repeat times (default 5): the table gives the first (cold: the process's
// first allocations of MUMPS's and Ipopt's memory) and the median, and the median is the
// headline; L-BFGS is solved once (seconds, where the cold start does not show).
// Prints a table; `--summary FILE` appends one tab-separated row per headline figure
// (area, quantity, value, unit, target) for bench/run's combined table.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <utility>
#include <vector>

#include "capsule/ocp/flight.h"
#include "capsule/ocp/params.h"
#include "capsule/ocp/solver.h"
#include "capsule/ocp/wheel.h"
#include "capsule/robot/robot_file.h"

namespace {

using capsule::ocp::HessianMode;

struct Case {
  std::string key;  // --case
  std::string name;
  const capsule::ocp::Problem* problem;
  const char* target;
  bool exact_only;  // the comparison row: L-BFGS is shown on the refine-sized problem
};

struct Args {
  std::string summary, ipopt_options, only;
  bool exact_only = false;
  int repeats = 5;
};

// The command line; exits with 2 and the usage on a bad one.
Args ParseArgs(int argc, char** argv) {
  Args a;
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--summary") == 0 && i + 1 < argc) {
      a.summary = argv[++i];
    } else if (std::strcmp(argv[i], "--ipopt") == 0 && i + 1 < argc) {
      a.ipopt_options = argv[++i];
    } else if (std::strcmp(argv[i], "--case") == 0 && i + 1 < argc) {
      a.only = argv[++i];
      if (a.only != "flight" && a.only != "wheel" && a.only != "wheel200") {
        std::fprintf(stderr, "ocp_bench: --case must be flight, wheel or wheel200, not '%s'\n", a.only.c_str());
        std::exit(2);
      }
    } else if (std::strcmp(argv[i], "--exact-only") == 0) {
      a.exact_only = true;
    } else if (std::strcmp(argv[i], "--repeat") == 0 && i + 1 < argc) {
      a.repeats = std::atoi(argv[++i]);
      if (a.repeats < 1 || a.repeats > 100) {
        std::fprintf(stderr, "ocp_bench: --repeat must be in [1, 100]\n");
        std::exit(2);
      }
    } else {
      std::fprintf(stderr,
                   "usage: ocp_bench [--summary FILE] [--case flight|wheel|wheel200] [--exact-only] [--repeat N] [--ipopt \"name value; ...\"]\n");
      std::exit(2);
    }
  }
  return a;
}

// The benchmark's three problems: a 10 s flight at 100 knots; the 50 m wheel segment with
// as many knots as capsule refine gives it (4 a second of the nominal 100 s, at most
// OcpSettings::max_wheel_knots = 100: 1 s apart), and with 200 intervals, to show what
// the knot cap saves.
struct Problems {
  capsule::ocp::NoObstacles open_air;
  capsule::ocp::FlightProblem flight;
  capsule::ocp::WheelProblem wheel, wheel200;

  Problems(const capsule::ocp::OcpParams& p, const capsule::ocp::OcpSettings& s)
      : flight(p, BenchFlight(p), s, open_air), wheel(p, BenchWheel(s, 0), s), wheel200(p, BenchWheel(s, 201), s) {}

  static capsule::ocp::FlightSpec BenchFlight(const capsule::ocp::OcpParams& p) {
    capsule::ocp::FlightSpec spec;
    spec.waypoints = {Eigen::Vector3d(0, 0, 1.5), Eigen::Vector3d(10, 0, 1.5)};
    spec.start = capsule::dynamics::HoverState(p.aerial, spec.waypoints.front(), 0);
    spec.nominal_duration_s = 10;
    spec.knots = 101;
    return spec;
  }
  // `knots` 0: as capsule refine counts them.
  static capsule::ocp::WheelSpec BenchWheel(const capsule::ocp::OcpSettings& s, int knots) {
    capsule::ocp::WheelSpec spec;
    spec.waypoints = {Eigen::Vector2d(0, 0), Eigen::Vector2d(50, 0)};
    spec.nominal_duration_s = 100;
    spec.knots = knots > 0 ? knots : capsule::ocp::WheelKnotCount(s, spec.nominal_duration_s, 50);
    return spec;
  }
};

// Solves case c with the Hessian `mode` (exact: `repeats` times) and prints its row, and
// the summary row to `out` when there is one.
void RunCase(const Case& c, HessianMode mode, const capsule::ocp::OcpSettings& s, const Args& args, std::FILE* out) {
  using namespace capsule;
  ocp::SolverOptions options = s.solver;
  options.hessian = mode;
  options.ipopt_options = args.ipopt_options;
  // The same problem from the same start: the iterations are the same, the times
  // vary with the shared machine's load.
  const int n = mode == HessianMode::kExact ? args.repeats : 1;
  std::vector<ocp::SolveResult> runs;
  for (int rep = 0; rep < n; ++rep) runs.push_back(ocp::Solve(*c.problem, options));
  const double cpu_first_s = runs.front().cpu_time_s;
  std::sort(runs.begin(), runs.end(),
            [](const ocp::SolveResult& a, const ocp::SolveResult& b) { return a.cpu_time_s < b.cpu_time_s; });
  const ocp::SolveResult& r = runs[runs.size() / 2];
  std::printf("%-26s %-15s %9d %11d %8d %8d %6d %9.3f %10.3f %8.3f %9.1f  %s\n", c.name.c_str(), ocp::ToString(mode),
              c.problem->num_variables(), c.problem->num_constraints(), c.problem->num_jacobian_nonzeros(),
              mode == HessianMode::kExact ? c.problem->num_hessian_nonzeros() : 0, r.iterations, cpu_first_s,
              r.cpu_time_s, r.solve_time_s, r.cost, ocp::ToString(r.status));
  if (out != nullptr) {
    std::fprintf(out, "ocp\t%s, %s Hessian, CPU%s (%d iterations, %s)\t%.3f\ts\t%s\n", c.name.c_str(),
                 ocp::ToString(mode), n > 1 ? (", median of " + std::to_string(n)).c_str() : "", r.iterations,
                 ocp::ToString(r.status), r.cpu_time_s, c.target);
  }
}

}  // namespace

int main(int argc, char** argv) {
  using namespace capsule;
  const Args args = ParseArgs(argc, argv);
  const robot::Robot robot = robot::LoadRobot("");
  const ocp::OcpParams params = ocp::OcpParamsFromRobot(robot);
  const ocp::OcpSettings s = ocp::SettingsFromRobot(robot);
  const Problems problems(params, s);
  const std::string wheel_name = "wheel 50 m / " + std::to_string(problems.wheel.knots()) + " knots";
  const Case cases[] = {{"flight", "flight 10 s / 100 knots", &problems.flight.problem(), "< 0.1", false},
                        {"wheel", wheel_name, &problems.wheel.problem(), "< 0.05", false},
                        {"wheel200", "wheel 50 m / 200 knots", &problems.wheel200.problem(), "-", true}};
  std::FILE* out = args.summary.empty() ? nullptr : std::fopen(args.summary.c_str(), "a");
  if (!args.summary.empty() && out == nullptr) {
    std::fprintf(stderr, "ocp_bench: cannot append to %s\n", args.summary.c_str());
    return 1;
  }
  std::printf("%-26s %-15s %9s %11s %8s %8s %6s %9s %10s %8s %9s  %s\n", "problem", "hessian", "variables",
              "constraints", "jac_nnz", "hess_nnz", "iter", "cpu_first", "cpu_median", "wall_s", "cost_j", "status");
  for (const Case& c : cases) {
    if (!args.only.empty() && c.key != args.only) continue;
    for (HessianMode mode : {HessianMode::kExact, HessianMode::kLimitedMemory}) {
      if ((args.exact_only || c.exact_only) && mode != HessianMode::kExact) continue;
      RunCase(c, mode, s, args, out);
    }
  }
  if (out != nullptr) std::fclose(out);
  return 0;
}
