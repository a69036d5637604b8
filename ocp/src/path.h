// A polyline parameterised by arc length (internal to capsule::ocp): the plan's
// waypoints as the warm start's path and the wheel corridor's centre line.
#pragma once

#include <Eigen/Core>

#include <algorithm>
#include <vector>


namespace capsule::ocp {

class PolylinePath {
 public:
  explicit PolylinePath(std::vector<Eigen::Vector3d> points) : points_(std::move(points)) {
    s_.push_back(0);
    for (size_t i = 1; i < points_.size(); ++i) s_.push_back(s_.back() + (points_[i] - points_[i - 1]).norm());
  }
  double length() const { return s_.back(); }
  // Index of the piece holding arc length s.
  size_t Piece(double s) const {
    if (points_.size() < 2) return 0;
    const auto it = std::upper_bound(s_.begin(), s_.end(), s);
    const size_t i = it == s_.begin() ? 0 : static_cast<size_t>(it - s_.begin()) - 1;
    return std::min(i, points_.size() - 2);
  }
  Eigen::Vector3d At(double s) const {
    if (points_.size() < 2 || length() <= 0) return points_.front();
    const size_t i = Piece(s);
    const double len = s_[i + 1] - s_[i];
    const double a = len > 0 ? std::clamp((s - s_[i]) / len, 0.0, 1.0) : 0.0;
    return points_[i] + a * (points_[i + 1] - points_[i]);
  }
  // Unit tangent at s (zero for a degenerate path).
  Eigen::Vector3d Direction(double s) const {
    if (points_.size() < 2) return Eigen::Vector3d::Zero();
    const size_t i = Piece(s);
    const Eigen::Vector3d d = points_[i + 1] - points_[i];
    return d.norm() > 1e-12 ? Eigen::Vector3d(d.normalized()) : Eigen::Vector3d::Zero();
  }
  const std::vector<Eigen::Vector3d>& points() const { return points_; }

 private:
  std::vector<Eigen::Vector3d> points_;
  std::vector<double> s_;
};

}  // namespace capsule::ocp
