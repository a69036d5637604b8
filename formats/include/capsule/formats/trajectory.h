// A refined trajectory: the optimiser's segments (their knots, states and inputs on the
// trajectory clock), the setpoint stream sampled from them and the mode switches. What
// `capsule refine` writes to trajectory.json; the simulator's follower, the MAVLink
// streamer and the mission upload fly its setpoints. Inside `capsule mission` the
// value is handed over.
//
// Frames, points and names (docs/formats.md):
//   W  the map frame, z up; B the body frame, FLU, at the centre of mass (COM).
//   A  the robot centre: the axle midpoint, the point every plan and setpoint position
//      names (on the ground, wheel_radius_m above the surface).
//   p_WA      position of A in W [m]                 (file: position_m, axle_xy_m)
//   p_WB      position of the COM in W [m]           (file: com_position_m)
//   v_WB_W    velocity of the COM in W [m/s]         (file: velocity_mps of a flight knot)
//   q_WB      attitude R_WB as (w, x, y, z)          (file: attitude_wxyz)
//   w_WB_B    body rates in B [rad/s]                (file: body_rates_rad_s)
// A setpoint's velocity v_W is the velocity its controller tracks: on the wheels A's
// (along the surface), in the air the COM's (file: velocity_mps).
// Times t_s are on the trajectory clock [s] (0 at the first setpoint). Angles rad,
// forces N, energies J.
//
// trajectory.json: {format "capsule-trajectory", version 1, robot, map, status,
// predicted_energy_j, duration_s, segments [...], setpoints {rate_hz, items [...]},
// mode_switches [...]}, keys as named beside the fields below.
// Reading needs format, version, setpoints (at least one item, times increasing) and,
// when there are segments, duration_s and predicted_energy_j; a setpoint-only file
// (written by hand) may leave out the segments, the mode switches and the rest.
// Then CheckTrajectorySequence: the segments in mode order (mode.h,
// SegmentModeMayFollow), each starting (t0_s - hold_s) where the one before ended
// (t0_s + duration_s) within kSegmentJoinTolerance_s, no negative hold or duration,
// at least one setpoint in every segment (a setpoint rate too low for a short segment
// drops it), and every setpoint position within kMaxCoordinate_m (plan.h).
#pragma once

#include <Eigen/Core>

#include <cstddef>
#include <stdexcept>
#include <string>
#include <vector>

#include "capsule/formats/input_error.h"
#include "capsule/formats/mode.h"

namespace capsule::formats {

// One knot of a flight segment (take-off, air, landing): the aerial model's state and
// input.
struct FlightKnot {
  double t_s = 0;                                      // t_s
  Eigen::Vector3d p_WB = Eigen::Vector3d::Zero();      // state.com_position_m
  Eigen::Vector3d v_WB_W = Eigen::Vector3d::Zero();    // state.velocity_mps
  Eigen::Vector4d q_WB = Eigen::Vector4d(1, 0, 0, 0);  // state.attitude_wxyz
  Eigen::Vector3d w_WB_B = Eigen::Vector3d::Zero();    // state.body_rates_rad_s
  Eigen::Vector2d thrust_n = Eigen::Vector2d::Zero();  // state.thrust_n: rotor 1 (left), 2
  Eigen::Vector2d tilt_rad = Eigen::Vector2d::Zero();  // state.tilt_rad: rotor tilts
  Eigen::Vector2d motor_cmd = Eigen::Vector2d::Zero();     // input.motor_cmd, in [0, 1]
  Eigen::Vector2d tilt_cmd_rad = Eigen::Vector2d::Zero();  // input.tilt_cmd_rad
};

// One knot of a wheel segment: the wheel model's state and input.
struct WheelKnot {
  double t_s = 0;                                         // t_s
  Eigen::Vector2d p_WA_xy = Eigen::Vector2d::Zero();      // state.axle_xy_m: A in the plane
  double yaw_rad = 0;                                     // state.yaw_rad: heading about z_W
  double pitch_rad = 0;                                   // state.pitch_rad: body pitch
  Eigen::Vector2d servo_rad = Eigen::Vector2d::Zero();    // state.servo_rad: wheel angles
  double speed_mps = 0;                                   // state.speed_mps: forward, on the surface
  double yaw_rate_rad_s = 0;                              // state.yaw_rate_rad_s
  double pitch_rate_rad_s = 0;                            // state.pitch_rate_rad_s
  double slope_rad = 0;                                   // state.slope_rad: the ground along the heading
  Eigen::Vector2d wheel_cmd_rad_s = Eigen::Vector2d::Zero();  // input.wheel_cmd_rad_s
};

// The solve of one segment (segments[i].solver).
struct SolverSummary {
  std::string status;     // status: the solver's outcome ("solved", ...)
  int iterations = 0;     // iterations
  double solve_time_s = 0;  // solve_time_s: wall time
  int variables = 0;      // variables
  int constraints = 0;    // constraints
};

// One refined segment (segments[i]).
struct TrajectorySegment {
  int index = 0;                  // index: its place in the plan
  Mode mode = Mode::kWheel;       // mode: wheel, takeoff, air or landing
  double t0_s = 0;                // t0_s: start of the optimised motion
  double hold_s = 0;              // hold_s: the take-off's transition hold before t0_s
  double duration_s = 0;          // duration_s: of the optimised motion
  double predicted_energy_j = 0;  // predicted_energy_j: the motion plus the hold
  SolverSummary solver;           // solver
  // knots: flight knots for take-off, air and landing, wheel knots for wheel.
  std::vector<FlightKnot> flight_knots;
  std::vector<WheelKnot> wheel_knots;
};

// One setpoint of the stream (setpoints.items[k]).
struct Setpoint {
  double t_s = 0;                                      // t_s
  Mode mode = Mode::kWheel;                            // mode: wheel, transition, takeoff, air, landing
  Eigen::Vector3d p_WA = Eigen::Vector3d::Zero();      // position_m
  Eigen::Vector3d v_W = Eigen::Vector3d::Zero();       // velocity_mps (see above)
  double yaw_rad = 0;                                  // yaw_rad: heading about z_W
  // Wheel items (wheel, transition).
  double forward_speed_mps = 0;                        // forward_speed_mps: along the heading
  double yaw_rate_rad_s = 0;                           // yaw_rate_rad_s
  // Flight items (takeoff, air, landing); transition items carry the take-off's first
  // (the level attitude at yaw_rad, 0 N, 0 rad/s when a file leaves them out).
  Eigen::Vector4d q_WB = Eigen::Vector4d(1, 0, 0, 0);  // attitude_wxyz: a unit quaternion
  double thrust_n = 0;                                 // thrust_n: collective thrust along z_B
  Eigen::Vector3d w_WB_B = Eigen::Vector3d::Zero();    // body_rates_rad_s: feed-forward
  // Not keys of the file:
  int segment = 0;  // the segment it belongs to (LabelSetpointSegments; 0 without segments)
  // Wheel items: d forward_speed / dt until the next item, the balance loop's feed-forward
  // (derived and carried on the wire by firmware_bridge; 0 elsewhere).
  double forward_accel_mps2 = 0;
};

// A switch of mode on the trajectory clock (mode_switches[k]): at every segment start,
// and to transition at the start of a take-off's hold.
struct ModeSwitch {
  double t_s = 0;         // t_s
  Mode to = Mode::kWheel;  // to
};

struct Trajectory {
  std::string robot;              // robot: the robot file's name
  std::string map;                // map: the map file it was refined on
  std::string status;             // status: "solved" for capsule refine's
  double predicted_energy_j = 0;  // predicted_energy_j: the segments' sum
  double duration_s = 0;          // duration_s: end of the last segment
  std::vector<TrajectorySegment> segments;
  double rate_hz = 0;             // setpoints.rate_hz
  std::vector<Setpoint> setpoints;  // setpoints.items, t_s increasing
  std::vector<ModeSwitch> mode_switches;
};

// Sets each setpoint's `segment`: the last segment that has ended (t0_s + duration_s,
// within 1 ns) before it, counting from the first; 0 without segments.
void LabelSetpointSegments(Trajectory* trajectory);

// A trajectory.json that cannot be read or written; what() names the file and the key
// ("t.json: setpoints.items[3].thrust_n: expected a number").
class TrajectoryFileError : public InputError {
 public:
  using InputError::InputError;
};

// How far a segment's start may lie from the end of the one before on the trajectory
// clock [s]: the optimiser writes one clock, so this only absorbs decimal rounding.
constexpr double kSegmentJoinTolerance_s = 1e-6;

// The largest trajectory.json read: about 1 MB holds 20 s of a mission (its knots and
// its setpoints at the stream rate), so this is over 20 minutes. A larger file or text is
// refused (TrajectoryFileError) before it is parsed, as the JSON tree of it takes
// several times its size.
constexpr std::size_t kMaxTrajectoryFileBytes = std::size_t{64} << 20;

// Throws TrajectoryFileError naming `origin`, the segment and the reason when
// `trajectory` (its setpoints labelled, LabelSetpointSegments) breaks one of the rules
// above.
void CheckTrajectorySequence(const Trajectory& trajectory, const std::string& origin);

// The text of trajectory.json: JSON indented by one space a level, then a newline.
std::string TrajectoryToJsonText(const Trajectory& trajectory);
// Throws TrajectoryFileError naming `origin`; the setpoints are labelled with their
// segments (LabelSetpointSegments).
Trajectory TrajectoryFromJsonText(const std::string& text, const std::string& origin);
// Writes trajectory.json atomically (output_file.h); throws OutputError when it cannot.
void WriteTrajectoryFile(const Trajectory& trajectory, const std::string& path);
Trajectory ReadTrajectoryFile(const std::string& path);

}  // namespace capsule::formats
