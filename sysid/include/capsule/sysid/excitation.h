// The identification flight: a trajectory.json whose sweeps excite the parameters the
// aerial and wheel fits estimate (capsule excite, docs/sysid.md "Designing the flight").
//
// Frames and units: W the map frame (z up), B the body frame (FLU) at the COM, A the robot
// centre (formats/trajectory.h); SI units, angles in rad.
//
// The flight, on one 50 Hz setpoint stream: (bi-copter) speed steps on the wheels along
// x_W, the take-off's hold (transition), a take-off to the hover point at the box's
// centre, the sweeps, the landing where it took off, a second at rest. The sweeps are four
// Schroeder-phased multi-sines on one harmonic grid f_k = k f_0, each channel on its own
// harmonics (k mod 4), so the four are orthogonal over every period T_0 = 1 / f_0:
//   x   the COM's acceleration along x_W  -> pitch       J_y, H, c_x (and the drags)
//   y   the COM's acceleration along y_W  -> roll        J_x (and the drags)
//   z   the COM's acceleration along z_W  -> thrust      F_max, k, tau_m
//   yaw the yaw angle                     -> yaw         J_z, c_q
// a channel c = sum_k A_c sin(2 pi f_k t + phi_k) over its harmonics k = 1..N (in order),
// phi_k = -pi k (k - 1) / N (Schroeder: a crest factor near sqrt(2) with every harmonic
// at the same amplitude A_c), faded in and out over kFadeS by a quintic ramp. The x, y, z
// channels are accelerations of flat amplitude; the positions are their double integrals
// (amplitude A_c / (2 pi f_k)^2), so the low harmonics set the excursion. The attitude
// follows from the COM's acceleration (differential flatness): the thrust vector
// f_W = m (a_W + g z_W) + c_d v_W sets z_B, the yaw x_B; the collective thrust is |f_W|,
// the body rates w_B = vee(R_WB^T dR_WB/dt).
//
// Frequencies: the attitude loop (control.aerial.attitude_p_1_s K) is a first-order
// loop of bandwidth K rad/s, f_bw = K / (2 pi); each channel sweeps [f_bw / 4, 1.25 f_bw]
// (roll and pitch: K_x, K_y; the thrust with them; yaw: K_z): up to f_bw the loop tracks
// the attitude, the body-rate feed-forward carries it a little beyond, and the angular
// acceleration (what the inertia is fitted from) grows with f^2; the top stays where the
// fit's 5-point gyro derivative loses under 0.03 % of it at 400 Hz. f_0 is half the
// lowest band edge. Amplitudes: the largest that keep every setpoint within 85 % of the
// robot's limits and the box (ExcitationLimitsOf): the tilt within
// control.aerial.max_tilt_deg, |w_B| within control.aerial.max_rate_rad_s, each rotor's
// thrust in [min_thrust_n, max_thrust_n], and (bi-copter, the mixer's inverse of the
// wrench J dw/dt + w x J w) the servos' tilt within servos.tilt_limit_deg, their rate
// within servos.rate_limit_deg_s and under the torque-speed line
// |dtheta/dt| <= speed_limit_rad_s (1 - |tau_s| / torque_limit_n_m), tau_s the
// gyroscopic torque of the spinning rotor (spin_inertia_kg_m2 Omega (w_z sin theta -
// w_x cos theta)) plus the assembly's inertia (wheels.inertia_kg_m2) times the tilt's
// acceleration. The COM stays inside the box less half the robot's largest size and
// maps.clearance_margin_m.
#pragma once

#include <Eigen/Core>

#include <string>
#include <vector>

#include "capsule/formats/input_error.h"
#include "capsule/formats/trajectory.h"
#include "capsule/robot/robot.h"

namespace capsule::sysid {

// A request the flight cannot be designed for: a box too small, a duration too short, an
// unknown parameter name. what() says which and what is needed.
class ExcitationError : public InputError {
 public:
  using InputError::InputError;
};

// The space the flight stays in (W, m): the robot stands on the floor at z = lo.z().
struct ExcitationBox {
  Eigen::Vector3d lo = Eigen::Vector3d(0, 0, 0);
  Eigen::Vector3d hi = Eigen::Vector3d(4, 4, 2.5);
};

// Parses "X0:X1,Y0:Y1,Z0:Z1"; throws ExcitationError naming the flag and the item.
ExcitationBox ParseExcitationBox(const std::string& text);

struct ExcitationOptions {
  ExcitationBox box;
  double sweep_duration_s = 60;  // the sweeps (air), fades included
  unsigned seed = 1;             // each channel's time shift within its period
  // The parameters to excite, as `capsule fit --set` names them (AerialParameterNames);
  // empty: all of them.
  std::vector<std::string> unknown;
  std::string map;  // written as the trajectory's map
};

// One sweep channel of the design.
struct ExcitationChannel {
  std::string name;                      // "x", "y", "z", "yaw"
  std::string excites;                   // what it moves ("pitch", ...)
  std::vector<std::string> parameters;   // the unknown parameters it is there for
  std::vector<double> frequencies_hz;    // its harmonics
  double amplitude = 0;                  // A_c per harmonic: m/s^2 (x, y, z) or rad/s^2 (yaw)
  double peak_accel = 0;                 // largest |acceleration| (m/s^2, rad/s^2)
  double peak_excursion = 0;             // largest |position| from the hover point (m; yaw: rad)
};

// The largest value along the flight of each limited quantity, and its limit.
struct ExcitationLimit {
  std::string name;  // "tilt_rad", "body_rate_rad_s", ...
  double value = 0;
  double limit = 0;
  double t_s = 0;    // where the value is reached (trajectory clock)
};

struct ExcitationDesign {
  formats::Trajectory trajectory;
  std::vector<ExcitationChannel> channels;  // the ones in use
  std::vector<ExcitationLimit> limits;      // ExcitationLimitsOf the trajectory
  double period_s = 0;                      // T_0
  double hover_com_m[3] = {0, 0, 0};        // the hover point (COM, W)
  double wheel_step_speed_mps = 0;          // 0: no wheel steps
  std::vector<std::string> notes;           // parameters no part excites, and why
};

// The dotted names of the parameters the fits estimate (capsule fit's table).
const std::vector<std::string>& ExcitedParameterNames();

// The part of the identification flight that excites `parameter` (a dotted name), for
// capsule fit's message; empty when none does.
std::string ExcitingPart(const std::string& parameter);

// Throws ExcitationError for a box too small, a sweep duration under one period plus the
// fades, an unknown parameter name, or a robot whose limits leave no excitation.
ExcitationDesign DesignExcitation(const robot::Robot& robot, const ExcitationOptions& options);

// The limited quantities along the flight setpoints (take-off, air, landing) of
// `trajectory` flown by `robot`, and the COM's distance outside `box` (0 inside; its
// limit 0): the checks DesignExcitation keeps every setpoint within.
std::vector<ExcitationLimit> ExcitationLimitsOf(const robot::Robot& robot, const formats::Trajectory& trajectory,
                                                const ExcitationBox& box);

}  // namespace capsule::sysid
