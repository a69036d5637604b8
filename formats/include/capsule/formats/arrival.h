// Whether a flight ended where its trajectory ends. Every part that flies setpoints and
// says it finished (the closed-loop simulation of capsule mission and capsule simulate,
// the mission watch of firmware_bridge) compares the robot's last p_WA with the end (the
// last setpoint's p_WA; capsule mission: the plan's goal), both in W, metres, before it
// reports success: a run whose
// clock reached the end while the robot stood blocked somewhere else did not fly the
// mission.
//
// The tolerance is the larger of
//   kArrivalVoxels voxels   the map's quantisation: the planner's endpoints are cell
//                           centres, the ground model's heights are cell faces;
//   kArrivalMinM            the tracking figures' scale: the largest tracking error of
//                           a passing flight is about 0.1 m (capsule mission on
//                           incline_cliff: RMSE 0.043 m air, 0.005 m wheel, largest
//                           0.106 m); 0.3 m is nearly three times that and less
//                           than the robot's length, so a robot that stopped beside
//                           the goal passes and one held up by an obstacle does not.
#pragma once

#include <string>

#include <Eigen/Core>

namespace capsule::formats {

constexpr double kArrivalMinM = 0.3;
constexpr double kArrivalVoxels = 3;

// max(kArrivalVoxels * resolution_m, kArrivalMinM); resolution_m <= 0 (no map): kArrivalMinM.
double ArrivalToleranceM(double resolution_m);

struct Arrival {
  bool reached = false;                        // distance_m <= tolerance_m
  double distance_m = 0;                       // |p_end - p_goal|, 3-D
  double tolerance_m = kArrivalMinM;
  Eigen::Vector3d p_end = Eigen::Vector3d::Zero();   // where the robot's p_WA stopped, W
  Eigen::Vector3d p_goal = Eigen::Vector3d::Zero();  // the end it was to reach, W
  // "stopped 1.64 m short of the end: at (1.86, 1.00, 0.14), the end (3.50, 1.00, 0.14), tolerance 0.30 m"
  std::string Text() const;
};

Arrival ArrivalOf(const Eigen::Vector3d& p_end, const Eigen::Vector3d& p_goal, double tolerance_m);

}  // namespace capsule::formats
