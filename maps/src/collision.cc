#include "capsule/maps/collision.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

namespace capsule::maps {

RobotShape ShapeFromRules(const GroundRules& rules) {
  RobotShape s;
  const double round = std::max(rules.robot_length_m, rules.robot_height_m);
  s.half_length_m = std::max(0.0, rules.robot_width_m - round) / 2;
  s.radius_m = round / 2 + rules.clearance_margin_m;
  return s;
}

std::string CollisionResult::Summary() const {
  std::ostringstream s;
  s << (status == CollisionStatus::kFree ? "free" : "collision") << ", clearance >= " << clearance_m
    << " m at [" << worst_point_W.x() << ", " << worst_point_W.y() << ", " << worst_point_W.z() << "], "
    << poses_checked << " poses";
  return s.str();
}

CollisionChecker::CollisionChecker(const DistanceField& field, const RobotShape& shape)
    : field_(field), shape_(shape) {
  const double r = field.resolution_m();
  axis_samples_ = std::max(1, static_cast<int>(std::ceil(2 * shape.half_length_m / (0.5 * r))) + 1);
  axis_spacing_m_ = axis_samples_ > 1 ? 2 * shape.half_length_m / (axis_samples_ - 1) : 0.0;
}

double CollisionChecker::PointBound(const Eigen::Vector3d& p_W) const {
  const double r = field_.resolution_m();
  const auto& n = field_.size();
  const auto& lo = field_.min_index();
  if (!field_.InBox(p_W) && field_.policy() == UnknownPolicy::kObstacle) return -r;
  std::array<int, 3> i0{};
  for (int a = 0; a < 3; ++a) {
    const double u = p_W[a] / r - lo[a] - 0.5;
    i0[a] = std::clamp(static_cast<int>(std::floor(u)), 0, std::max(n[a] - 2, 0));
  }
  double best = -std::numeric_limits<double>::infinity();
  for (int c = 0; c < 8; ++c) {
    const int i = std::min(i0[0] + (c & 1), n[0] - 1);
    const int j = std::min(i0[1] + ((c >> 1) & 1), n[1] - 1);
    const int k = std::min(i0[2] + ((c >> 2) & 1), n[2] - 1);
    const double d = std::max(field_.AtVoxel(i, j, k), 0.0) - (p_W - field_.Centre(i, j, k)).norm();
    best = std::max(best, d);
  }
  return best - r * std::sqrt(3.0) / 2;
}

CollisionResult CollisionChecker::Check(const Eigen::Vector3d& p_WB, const Eigen::Quaterniond& R_WB,
                                        double extra_m) const {
  CollisionResult out;
  out.clearance_m = std::numeric_limits<double>::infinity();
  out.poses_checked = 1;
  const Eigen::Vector3d axis_W = R_WB * Eigen::Vector3d::UnitY();
  for (int s = 0; s < axis_samples_; ++s) {
    const double y = axis_samples_ > 1 ? -shape_.half_length_m + s * axis_spacing_m_ : 0.0;
    const Eigen::Vector3d p = p_WB + y * axis_W;
    const double c = PointBound(p) - axis_spacing_m_ / 2 - extra_m - shape_.radius_m;
    if (c < out.clearance_m) {
      out.clearance_m = c;
      out.worst_point_W = p;
    }
  }
  out.status = out.clearance_m >= 0 ? CollisionStatus::kFree : CollisionStatus::kCollision;
  return out;
}

CollisionResult CollisionChecker::CheckPose(const Eigen::Vector3d& p_WB, const Eigen::Quaterniond& R_WB) const {
  return Check(p_WB, R_WB.normalized(), 0.0);
}

CollisionResult CollisionChecker::CheckSegment(const Eigen::Vector3d& p0_WB, const Eigen::Quaterniond& R0_WB,
                                               const Eigen::Vector3d& p1_WB,
                                               const Eigen::Quaterniond& R1_WB) const {
  const Eigen::Quaterniond q0 = R0_WB.normalized(), q1 = R1_WB.normalized();
  // Largest motion of an axis point: translation plus the axis end's arc.
  const double motion = (p1_WB - p0_WB).norm() + q0.angularDistance(q1) * shape_.half_length_m;
  const double step = 0.5 * field_.resolution_m();
  const int n = std::max(1, static_cast<int>(std::ceil(motion / step)));
  const double extra = 0.5 * motion / n;  // half the gap between two checked poses
  CollisionResult worst;
  worst.clearance_m = std::numeric_limits<double>::infinity();
  for (int s = 0; s <= n; ++s) {
    const double t = static_cast<double>(s) / n;
    CollisionResult r = Check(p0_WB + t * (p1_WB - p0_WB), q0.slerp(t, q1), extra);
    if (r.clearance_m < worst.clearance_m) {
      r.poses_checked = worst.poses_checked;
      worst = r;
    }
    ++worst.poses_checked;
  }
  worst.status = worst.clearance_m >= 0 ? CollisionStatus::kFree : CollisionStatus::kCollision;
  return worst;
}

}  // namespace capsule::maps
