// Small problems shared by the ocp tests.
#pragma once

#include <Eigen/Core>

#include <cstdlib>
#include <string>
#include <utility>
#include <vector>

#include "capsule/maps/distance_field.h"
#include "capsule/maps/ground_model.h"
#include "capsule/maps/ground_rules.h"
#include "capsule/maps/map_file.h"
#include "capsule/ocp/flight.h"
#include "capsule/ocp/obstacles.h"
#include "capsule/ocp/params.h"
#include "capsule/ocp/settings.h"
#include "capsule/robot/robot_file.h"
#include "support/default_robot.h"

namespace capsule::ocp::testing {

using test_support::DefaultRobot;

// The default robot file's parameters, converted once.
inline const OcpParams& DefaultParams() {
  static const OcpParams params = OcpParamsFromRobot(DefaultRobot());
  return params;
}

// The default robot file's settings, with the solver's knobs from the environment for
// experiments by hand: OCP_TOL (tolerance), OCP_HIST (L-BFGS memory), OCP_PRINT (Ipopt's
// print level), OCP_ITER (iteration limit).
inline OcpSettings SettingsFromEnvironment() {
  OcpSettings s = SettingsFromRobot(DefaultRobot());
  if (const char* e = std::getenv("OCP_TOL")) s.solver.tolerance = std::atof(e);
  if (const char* e = std::getenv("OCP_HIST")) s.solver.lbfgs_memory = std::atoi(e);
  if (const char* e = std::getenv("OCP_PRINT")) s.solver.print_level = std::atoi(e);
  if (const char* e = std::getenv("OCP_ITER")) s.solver.max_iterations = std::atoi(e);
  return s;
}

// A flight along `waypoints` from hover at the first (heading yaw_rad), its warm start
// nominal_duration_s long over `knots` knots.
inline FlightSpec HoverFlight(const OcpParams& p, std::vector<Eigen::Vector3d> waypoints, double yaw_rad,
                              double nominal_duration_s, int knots) {
  FlightSpec spec;
  spec.waypoints = std::move(waypoints);
  spec.start = dynamics::HoverState(p.aerial, spec.waypoints.front(), yaw_rad);
  spec.nominal_duration_s = nominal_duration_s;
  spec.knots = knots;
  return spec;
}

// A shipped scenario map, maps/scenarios/<name>.bt, with its distance field and ground
// model for the robot.
struct ScenarioMap {
  maps::LoadedMap map;
  maps::DistanceField field;
  maps::GroundModel ground;
  ScenarioMap(const std::string& name, const robot::Robot& robot)
      : map(maps::LoadMap(std::string(CAPSULE_SOURCE_DIR) + "/maps/scenarios/" + name + ".bt")),
        field(map.grid, maps::FromRobot(robot).unknown_fly),
        ground(map.grid, maps::FromRobot(robot)) {}
};

// A sphere of radius R at c: d(p) = |p - c| - R.
class SphereObstacle : public Obstacles {
 public:
  SphereObstacle(const Eigen::Vector3d& c, double radius) : c_(c), radius_(radius) {}
  double Distance(const Eigen::Vector3d& p, Eigen::Vector3d* gradient) const override {
    const Eigen::Vector3d d = p - c_;
    *gradient = d.normalized();
    return d.norm() - radius_;
  }
  Eigen::Matrix3d DistanceHessian(const Eigen::Vector3d& p) const override {
    const Eigen::Vector3d d = p - c_;
    const Eigen::Vector3d n = d.normalized();
    return (Eigen::Matrix3d::Identity() - n * n.transpose()) / d.norm();
  }

 private:
  Eigen::Vector3d c_;
  double radius_;
};

}  // namespace capsule::ocp::testing
