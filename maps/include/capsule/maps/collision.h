// Collision queries for the robot's shape in the air: at one pose, and swept along a
// straight segment between two poses.
//
// The robot is a capsule (a segment swept by a ball) along its axle y_B:
//   half_length = max(0, width - max(length, height)) / 2,
//   radius      = max(length, height) / 2 + clearance margin,
// which holds the body box of robot.geometry.size_m (0.28 x 0.48 x 0.28 m: a 0.10 m
// half segment, 0.14 m + margin radius) for any rotation about the axle.
//
// The test is conservative (it may call a pose in collision that misses by less than
// about one voxel, never the reverse). With D the field's exact centre distances
// (distance_field.h), for an axis sample p, the 8 voxel centres c around it, voxel
// size r and sample spacing s, the distance from the axis to any blocked voxel cube is
// at least
//   L(p) = max_c (max(D(c), 0) - |p - c|) - r sqrt(3) / 2 - s / 2
// (D is 1-Lipschitz; a cube lies within r sqrt(3)/2 of its centre; the axis lies within
// s/2 of a sample). The pose is free when min_p L(p) >= radius.
//
// Thread-safe: const queries on a const DistanceField.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <string>

#include "capsule/maps/distance_field.h"
#include "capsule/maps/ground_rules.h"

namespace capsule::maps {

struct RobotShape {
  double half_length_m = 0.10;  // half of the capsule's axis segment, along y_B
  double radius_m = 0.19;       // ball radius, margin included
};

RobotShape ShapeFromRules(const GroundRules& rules);

enum class CollisionStatus { kFree, kCollision };

struct CollisionResult {
  CollisionStatus status = CollisionStatus::kFree;
  // Lower bound on the distance from the capsule's surface to the nearest blocked
  // voxel (negative in collision) [m].
  double clearance_m = 0;
  Eigen::Vector3d worst_point_W = Eigen::Vector3d::Zero();  // axis sample with the least clearance
  int poses_checked = 0;
  std::string Summary() const;
};

class CollisionChecker {
 public:
  CollisionChecker(const DistanceField& field, const RobotShape& shape);

  const RobotShape& shape() const { return shape_; }

  // Pose of the body frame B in W: position p_WB of its origin, rotation R_WB.
  CollisionResult CheckPose(const Eigen::Vector3d& p_WB, const Eigen::Quaterniond& R_WB) const;
  // Poses interpolated linearly (position) and by slerp (rotation) from pose 0 to pose
  // 1, spaced so that no point of the axis moves more than r / 2 between two checks.
  CollisionResult CheckSegment(const Eigen::Vector3d& p0_WB, const Eigen::Quaterniond& R0_WB,
                               const Eigen::Vector3d& p1_WB, const Eigen::Quaterniond& R1_WB) const;

 private:
  // The lower bound L(p) + s/2 of a single point (without the sampling term).
  double PointBound(const Eigen::Vector3d& p_W) const;
  CollisionResult Check(const Eigen::Vector3d& p_WB, const Eigen::Quaterniond& R_WB, double extra_m) const;

  const DistanceField& field_;
  RobotShape shape_;
  int axis_samples_;
  double axis_spacing_m_;
};

}  // namespace capsule::maps
