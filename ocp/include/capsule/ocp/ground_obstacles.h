// What a wheel segment keeps clear of: the obstacles the rolling body meets, as a signed
// distance in the ground plane (x, y), read from the map's distance field.
//
// Columns. Column (i, j) of the field's grid blocks the body when one of its blocked
// voxels (the field's obstacle set: occupied, and unknown under the obstacle policy)
// reaches into the body's band over the ground under the plan's path there:
//   top    > z_g + band.step_m + r       (higher than a step the ground model lets the
//                                         robot roll up, maps/ground_model.h's T)
//   bottom < z_g + band.height_m         (under the body's top and its margin)
// with r the voxel size and z_g(x, y) the plan path's centre height at its nearest point
// less the wheel radius (the ground under the plan, as the wheel slopes take it). A
// column outside the field's box blocks under the obstacle policy (the field's own
// rule); voxels above or below the box are not looked at.
//
// Distance, on cells of s = r / ceil(r / kCellM) (each column split into square cells,
// 0.025 m on 0.1 m and 0.05 m maps). With D_c the planar distance from a cell's centre
// to the nearest blocked cell's centre (exact: the lower-envelope transform of
// maps/distance_field.h, in 2D), the distance to the blocked squares is at least
// D_c - s sqrt(2) / 2 (a square lies within s sqrt(2) / 2 of its centre): the field holds
// that bound at the cell centres, and inside a blocked column minus D_free - s / 2
// (D_free to the nearest free centre; a point lies at most |p - c| - s / 2 from the
// square round c), both capped at kMaxDistanceM. At the centres it never reads more than
// the true planar distance, and beside a face (sqrt(2) - 1) s / 2 less (5 mm at
// s = 0.025 m). Between centres: the separable cubic Catmull-Rom interpolation of
// maps/distance_field.h over the 4 x 4 centres around the point (C1, exact at the
// centres; near a corner it may read a few millimetres over, ocp_wheel_clearance_test).
// The query's z is ignored; the gradient's z is zero.
//
// The grid covers the plan path's box in the plane, widened by `reach_m` + kMaxDistanceM.
#pragma once

#include <Eigen/Core>

#include <vector>

#include "capsule/maps/distance_field.h"
#include "capsule/ocp/obstacles.h"
#include "capsule/ocp/params.h"

namespace capsule::ocp {

// The heights over the ground that count (m).
struct BodyBand {
  double wheel_radius_m = 0;  // geometry.wheel_radius_m: plan centre height over the ground
  double step_m = 0;          // maps.max_step_m
  double height_m = 0;        // geometry.size_m[2] + maps.clearance_margin_m
};

inline BodyBand BodyBandOf(const OcpParams& p) {
  return {p.wheel.wheel_radius_m, p.max_step_m, p.body_clear_height_m};
}

class GroundObstacles : public Obstacles {
 public:
  static constexpr double kMaxDistanceM = 1.0;
  static constexpr double kCellM = 0.025;  // the largest cell

  // plan_path_W: the plan's polyline of robot centres (x, y, z) in W.
  GroundObstacles(const maps::DistanceField& field, const std::vector<Eigen::Vector3d>& plan_path_W,
                  const BodyBand& band, double reach_m);

  // Independent of p_W's z, so Obstacles::DistanceHessian's z column and row are zero.
  double Distance(const Eigen::Vector3d& p_W, Eigen::Vector3d* gradient_W) const override;
  // Whether column (x, y) blocks the body (tests and measurements).
  bool Blocked(double x_m, double y_m) const;
  double cell_m() const { return cell_m_; }

 private:
  double r_;                // the map's resolution
  int sub_;                 // cells a column, along each axis
  double cell_m_ = 0;       // r_ / sub_
  Eigen::Vector2d origin_;  // lower corner of cell (0, 0)
  int nx_ = 0, ny_ = 0;
  std::vector<double> value_;   // at cell centres, x-major: value_[i * ny_ + j]
  std::vector<char> blocked_;
};

}  // namespace capsule::ocp
