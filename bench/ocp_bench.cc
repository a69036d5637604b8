// ocp: solve time, iterations and problem size of a 10 s flight segment at 100 knots and
// a 50 m wheel segment, with Ipopt's limited-memory BFGS Hessian (the exact Hessian is
// not implemented yet, docs/ocp.md). Prints a table.
#include <chrono>
#include <cstdio>

#include "capsule/ocp/flight.h"
#include "capsule/ocp/solver.h"
#include "capsule/ocp/wheel.h"
#include "capsule/robot/robot_file.h"

namespace {

void Row(const char* name, const capsule::ocp::Problem& p, const capsule::ocp::SolveResult& r) {
  std::printf("%-28s %9d %11d %9d %10d %10.3f  %s\n", name, p.num_variables(), p.num_constraints(),
              p.num_jacobian_nonzeros(), r.iterations, r.solve_time_s, capsule::ocp::ToString(r.status));
}

}  // namespace

int main() {
  using namespace capsule;
  const robot::Robot robot = robot::LoadRobot("");
  const ocp::OcpSettings s = ocp::SettingsFromRobot(robot);
  std::printf("%-28s %9s %11s %9s %10s %10s  %s\n", "problem (L-BFGS)", "variables", "constraints", "jac_nnz",
              "iterations", "solve_s", "status");
  {
    ocp::FlightSpec spec;
    spec.waypoints = {Eigen::Vector3d(0, 0, 1.5), Eigen::Vector3d(10, 0, 1.5)};
    spec.start = dynamics::HoverState(dynamics::AerialParamsFromRobot(robot), spec.waypoints.front(), 0);
    spec.nominal_duration_s = 10;
    spec.knots = 101;
    const ocp::NoObstacles open_air;
    const ocp::FlightProblem fp(robot, spec, s, open_air);
    Row("flight 10 s, 100 intervals", fp.problem(), ocp::Solve(fp.problem(), s.solver));
  }
  {
    ocp::WheelSpec spec;
    spec.waypoints = {Eigen::Vector2d(0, 0), Eigen::Vector2d(50, 0)};
    spec.nominal_duration_s = 100;
    spec.knots = 201;
    const ocp::WheelProblem wp(robot, spec, s);
    Row("wheel 50 m, 200 intervals", wp.problem(), ocp::Solve(wp.problem(), s.solver));
  }
  return 0;
}
