// What the flight problem knows of obstacles: a signed clearance d(p) (m) with its
// gradient, smooth enough for an interior-point method. The map adapter reads the maps
// module's Catmull-Rom distance field (C1: value and gradient continuous).
#pragma once

#include <Eigen/Core>

#include "capsule/maps/distance_field.h"

namespace capsule::ocp {

class Obstacles {
 public:
  virtual ~Obstacles() = default;
  // Signed distance from p_W (m) to the nearest obstacle, and d d / d p.
  virtual double Distance(const Eigen::Vector3d& p_W, Eigen::Vector3d* gradient_W) const = 0;
  // d2 d / dp2 (1/m), for the exact Hessian. The default takes central differences of
  // the gradient (step kHessianStepM): the map's field is C1, so its second derivative
  // is piecewise and this averages it across cell faces.
  virtual Eigen::Matrix3d DistanceHessian(const Eigen::Vector3d& p_W) const {
    Eigen::Matrix3d H;
    Eigen::Vector3d gp, gm;
    for (int j = 0; j < 3; ++j) {
      Eigen::Vector3d step = Eigen::Vector3d::Zero();
      step[j] = kHessianStepM;
      Distance(p_W + step, &gp);
      Distance(p_W - step, &gm);
      H.col(j) = (gp - gm) / (2 * kHessianStepM);
    }
    return 0.5 * (H + H.transpose());
  }
  static constexpr double kHessianStepM = 1e-4;
  // True when there is nothing to keep clear of: the flight problem then has no
  // clearance rows at all.
  virtual bool empty() const { return false; }
};

class MapObstacles : public Obstacles {
 public:
  explicit MapObstacles(const maps::DistanceField& field) : field_(field) {}
  double Distance(const Eigen::Vector3d& p_W, Eigen::Vector3d* gradient_W) const override {
    return field_.SmoothDistance(p_W, gradient_W);
  }

 private:
  const maps::DistanceField& field_;
};

// No obstacle anywhere (open air).
class NoObstacles : public Obstacles {
 public:
  double Distance(const Eigen::Vector3d&, Eigen::Vector3d* gradient_W) const override {
    gradient_W->setZero();
    return 1e3;
  }
  Eigen::Matrix3d DistanceHessian(const Eigen::Vector3d&) const override { return Eigen::Matrix3d::Zero(); }
  bool empty() const override { return true; }
};

}  // namespace capsule::ocp
