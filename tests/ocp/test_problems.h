// Small problems shared by the ocp tests.
#pragma once

#include <Eigen/Core>

#include "capsule/ocp/obstacles.h"
#include "capsule/robot/robot_file.h"
#include "support/default_robot.h"

namespace capsule::ocp::testing {

using test_support::DefaultRobot;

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
