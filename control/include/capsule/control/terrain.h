// The ground the simulator rolls on and lands on: a height field z = h(x, y) in W.
// The simulator does not read maps (README, "Architecture"); commands that fly over a
// map hand it an adapter that samples the map's ground model.
#pragma once

#include <utility>
#include <vector>

#include "capsule/dynamics/math.h"

namespace capsule::control {

class Terrain {
 public:
  virtual ~Terrain() = default;
  virtual double Height(double x_m, double y_m) const = 0;
  // (dh/dx, dh/dy) at (x, y).
  virtual dynamics::Vec2<double> Gradient(double x_m, double y_m) const = 0;
};

// Height as a piecewise-linear function of x alone (ramps, platforms, cliffs), from
// points (x, z) sorted by x; constant beyond the ends. A vertical cliff is two points
// with the same x.
class ProfileTerrain : public Terrain {
 public:
  explicit ProfileTerrain(std::vector<std::pair<double, double>> points);
  double Height(double x_m, double y_m) const override;
  dynamics::Vec2<double> Gradient(double x_m, double y_m) const override;

 private:
  std::vector<std::pair<double, double>> points_;
};

inline ProfileTerrain FlatTerrain(double z_m = 0) { return ProfileTerrain({{0.0, z_m}}); }

}  // namespace capsule::control
