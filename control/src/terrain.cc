#include "capsule/control/terrain.h"

#include <algorithm>
#include <stdexcept>

namespace capsule::control {

ProfileTerrain::ProfileTerrain(std::vector<std::pair<double, double>> points) : points_(std::move(points)) {
  if (points_.empty()) throw std::invalid_argument("ProfileTerrain: no points");
  if (!std::is_sorted(points_.begin(), points_.end(),
                      [](const auto& a, const auto& b) { return a.first < b.first; })) {
    throw std::invalid_argument("ProfileTerrain: points not sorted by x");
  }
}

double ProfileTerrain::Height(double x, double) const {
  if (x <= points_.front().first) return points_.front().second;
  if (x >= points_.back().first) return points_.back().second;
  // The last point at or before x: at a cliff (two points at one x) the far side wins.
  auto it = std::upper_bound(points_.begin(), points_.end(), x,
                             [](double v, const auto& p) { return v < p.first; });
  const auto& b = *it;
  const auto& a = *(it - 1);
  if (b.first == a.first) return b.second;
  return a.second + (b.second - a.second) * (x - a.first) / (b.first - a.first);
}

dynamics::Vec2<double> ProfileTerrain::Gradient(double x, double) const {
  if (x <= points_.front().first || x >= points_.back().first) return {0, 0};
  auto it = std::upper_bound(points_.begin(), points_.end(), x,
                             [](double v, const auto& p) { return v < p.first; });
  const auto& b = *it;
  const auto& a = *(it - 1);
  if (b.first == a.first) return {0, 0};
  return {(b.second - a.second) / (b.first - a.first), 0};
}

}  // namespace capsule::control
