// Adapters between the map/optimizer world and the closed-loop simulator:
//  - MapTerrain: a map's ground model as the simulator's height field z = h(x, y) in W
//    (metres): the highest walkable surface of the column at (x, y), with its gradient
//    (dh/dx, dh/dy); a column without ground reads as z = 0, flat.
//  - FollowerSetpoints: trajectory.json's setpoint stream (ocp::TrajectoryFile) as the
//    follower's control::TrajectorySetpoint list, field for field (W frame, SI units;
//    positions are the robot centre, the axle midpoint), with the mode names of
//    docs/ocp.md mapped onto control::TrajectoryMode.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "capsule/control/terrain.h"
#include "capsule/control/trajectory_follower.h"
#include "capsule/maps/ground_model.h"
#include "capsule/ocp/refine.h"

namespace capsule::mission {

class MapTerrain : public control::Terrain {
 public:
  // `ground` must outlive the terrain.
  explicit MapTerrain(const maps::GroundModel& ground) : ground_(ground) {}
  double Height(double x_m, double y_m) const override;
  dynamics::Vec2<double> Gradient(double x_m, double y_m) const override;

 private:
  std::optional<maps::SurfaceId> Top(double x_m, double y_m) const;
  const maps::GroundModel& ground_;
};

// "wheel", "transition", "takeoff", "air", "landing"; nullopt for any other name.
std::optional<control::TrajectoryMode> TrajectoryModeFromName(const std::string& name);

// Throws std::invalid_argument naming the setpoint index and the mode when a setpoint's
// mode is unknown (ocp::ReadTrajectoryFile already rejects those) or when
// tf.setpoint_segment does not match tf.setpoints in length.
std::vector<control::TrajectorySetpoint> FollowerSetpoints(const ocp::TrajectoryFile& tf);

}  // namespace capsule::mission
