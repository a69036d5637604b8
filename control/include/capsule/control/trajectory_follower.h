// Flying an optimised trajectory (trajectory.json, docs/ocp.md) with the onboard
// controllers: turns the setpoint stream into the simulator's References.
//
// Trajectory clock tau: runs with the simulation time, except at the two mode switches
// the onboard mode manager times itself:
//   take-off: at the first "transition" setpoint the reference asks for air. The
//     trajectory holds planning.takeoff_align_s (idle) + planning.takeoff_spinup_s
//     (hover power) before the take-off's motion: the reference holds the take-off
//     (hold_takeoff) until the spin-up's share begins, so an onboard that aligned sooner
//     waits aligned on the ground; tau holds at the take-off's first setpoint until the
//     onboard reaches `air` (transition, spin-up, lift-off), then runs on from there;
//   landing: at the first "landing" setpoint the reference asks for wheels (the onboard
//     descends at control.mode.landing_descent_mps); tau holds at the landing's last
//     setpoint until the onboard is back in `wheel`.
// Air references: p = the setpoint centre's COM, v, a (finite difference of v between
// setpoints), yaw and the attitude feed-forward (q_WB, collective thrust, w_WB_B).
// Wheel references, with e the position error of the axle in the setpoint's heading
// frame (along e_s, lateral e_l) and e_psi the heading error:
//   forward_speed = v(tau) + clamp(k_s e_s, +-0.15 m/s),
//   yaw_rate      = w_ff + k_psi e_psi + k_l e_l sign(v)
// (k_s = 0.8 1/s, k_psi = 2 1/s, k_l = 2 rad/(m s)), the speed command within +-0.8 m/s
// (under the servos' 7 rad/s x 0.14 m), and the planned motion fed forward into the
// balance cascade (wheel_controller.h), read at tau' = tau + 0.15 s:
//   pitch       = BalancePitch(beta(tau'), a(tau'), v(tau')) - BalancePitch(0, 0, 0),
//   wheel speed = v(tau') / r,
// a the finite difference of v between setpoints, beta the slope along the heading: the
// least-squares line through the setpoints' heights over 1 m of travel (the trajectory
// alone, so an uploaded vehicle flies the same follower; a grid-made plan's heights rise
// in 0.05 m steps, and the two end points of a 0.6 m window gave a lean that jumped:
// +58 J on the lattice plan's first wheel segment). Without it the cascade had to build
// every lean (28 degrees on a 10-degree incline) and every wheel speed from its speed
// error: the robot fell 0.09 m behind on entering the incline and ran 0.09 m ahead
// leaving it (docs/control.md).
#pragma once

#include <functional>
#include <string>
#include <utility>
#include <vector>

#include "capsule/control/onboard.h"
#include "capsule/control/params.h"
#include "capsule/control/simulator.h"
#include "capsule/control/terrain.h"
#include "capsule/dynamics/math.h"
#include "capsule/formats/setpoint_clock.h"
#include "capsule/formats/trajectory.h"
#include "capsule/robot/robot.h"

namespace capsule::control {

// What the follower sees of the robot (the simulator's truth).
struct FollowerState {
  formats::Mode onboard_mode = formats::Mode::kWheel;
  Vec3<double> centre_W = Vec3<double>::Zero();
  double yaw_rad = 0;
};

struct FollowerOutput {
  Reference reference;
  const formats::Setpoint* setpoint = nullptr;  // the setpoint in effect (tau)
  bool clock_running = true;                     // false while holding for a mode switch
  bool finished = false;                         // tau reached the last setpoint
};

class TrajectoryFollower {
 public:
  // `setpoints` sorted by t_s, at a constant rate; throws std::invalid_argument if empty.
  TrajectoryFollower(const FollowerParams& params, std::vector<formats::Setpoint> setpoints);
  // The same for a robot file's robot (FollowerParamsFromRobot).
  TrajectoryFollower(const robot::Robot& robot, std::vector<formats::Setpoint> setpoints);

  FollowerOutput Update(double dt_s, const FollowerState& state);
  double clock_s() const { return clock_.t_s(); }
  const std::vector<formats::Setpoint>& setpoints() const { return setpoints_; }

 private:
  WheelFeedForward FeedForwardAt(double tau) const;

  FollowerParams params_;
  std::vector<formats::Setpoint> setpoints_;
  std::vector<double> lean_rad_;         // each wheel setpoint's planned lean (the feed-forward's pitch)
  std::vector<double> takeoff_start_s_;  // the next take-off setpoint's time, s
  formats::SetpointClock clock_;         // tau, from 0
  bool started_ = false;
};

// Tracking figures of a closed-loop run of a trajectory. Position error: the axle
// midpoint against the setpoint's, while the clock runs; in the air over take-off and
// cruise items flown in onboard mode `air` (the landing is flown by the onboard's own
// descent law), on wheels in the plane (x, y) over wheel items in mode `wheel`.
// Energy: the battery's, summed per segment of the setpoint in effect.
struct SegmentTracking {
  double position_rmse_m = 0;
  long samples = 0;
  double energy_j = 0;
};
struct TrajectoryRun {
  bool completed = false;   // the clock reached the last setpoint (and 1 s more was flown)
  bool crashed = false;
  std::string crash_reason;  // Simulator::crash_reason(); empty without a crash
  std::vector<std::pair<double, std::string>> events;  // (t_s, EventText): lift-off, touch-down, contact events
  double duration_s = 0;
  double air_position_rmse_m = 0, wheel_position_rmse_m = 0;
  // Why the position RMSEs (the segments' too) are undefined, empty while they are
  // defined (UndefinedTrackingReason).
  std::string tracking_undefined_reason;
  double energy_j = 0;
  std::vector<SegmentTracking> segments;
  Eigen::Vector3d final_p_WA = Eigen::Vector3d::Zero();  // the true centre when the run ended, W, m
};

// Flies `setpoints` in the closed-loop simulator from the first setpoint's pose (on the
// wheels when it is a wheel or transition setpoint: a take-off's hold runs on the ground;
// else hovering), until the clock has reached the end plus 1 s, or 2 x the duration + 60 s.
TrajectoryRun FlyTrajectory(const SimulatorParams& sim, const FollowerParams& follower, const Terrain& terrain,
                            const std::vector<formats::Setpoint>& setpoints, int segment_count, unsigned seed,
                            const std::function<void(const LogRow&)>& log = nullptr);
// The same for a robot file's robot.
TrajectoryRun FlyTrajectory(const robot::Robot& robot, const Terrain& terrain, const std::vector<formats::Setpoint>& setpoints,
                            int segment_count, unsigned seed, const std::function<void(const LogRow&)>& log = nullptr);

}  // namespace capsule::control
