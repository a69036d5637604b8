// The closed-loop simulator: the onboard controllers (onboard.h) at sim.control_rate_hz
// around the plant, integrated with RK4 (sim.substeps steps a control period).
//
// The plant is hybrid: on the ground, the wheel-mode model (wheel_model.h) on the slope
// of the wheel's path, with rotor thrusts as first-order lags; in the air, the 6-DoF
// model (aerial_model.h). The servo is one model in both: speed mode tracks a wheel
// speed (ground), position mode tracks a tilt with a first-order lag and rate limit.
//
// Wheel-terrain contact (terrain.h, FindWheelContact), after every RK4 step on the
// ground, at the new axle (x, y) and the heading, from the surfaces at or below the axle
// (so a robot on a building's ground floor stays there):
//   - the axle rides on the envelope at distance r of the surfaces within reach: over a
//     step lower than the axle it rises on the edge, off a step it pivots on the lip; the
//     path's slope beta (on an edge asin(u_c / r)) is the wheel model's slope;
//   - a sudden rise of beta in the direction of travel (the wheel meets a step or the
//     foot of a ramp) is an inelastic impact: the speed normal to the new path is lost,
//     s_dot' = s_dot cos(d beta), and, the ground's impulse acting on the wheel alone
//     (no generalised impulse on delta), the body's momentum p_delta = M_b l cos(delta' +
//     beta) s_dot + (I_b + M_b l^2) delta_dot is kept:
//       delta_dot' = delta_dot + M_b l cos(delta' + beta) (s_dot - s_dot') / (I_b + M_b l^2);
//     a normal speed above control.mode.max_touchdown_speed_mps is a crash;
//   - a face at least as high as the axle within r along the travel blocks: the wheel
//     stops against it (the step is undone, s_dot' = 0 with the same impulse on the
//     body), event kBlocked; faster than max_touchdown_speed_mps it is a crash;
//   - contact is lost (event kLeftGround, then the aerial model with the rotors as they
//     are: free fall with the body's momentum when they are off) when the normal force
//     N = M g cos(beta) - F_T,n - M s_dot^2 kappa <= 0 (kappa the path's curvature, 1/r
//     over a lip: v^2 / r > g cos(beta)), or when no ground remains within reach (the
//     envelope drops by more than the distance travelled). N <= 0 from the rotors' thrust
//     alone is the take-off (kLiftOff);
//   - |pitch| > 90 degrees on the ground is a crash, "fell over": the body (0.28 m long
//     and high, the wheels' diameter, paper II-B) swings inside the wheels and never
//     touches the ground, so nothing stops it before the COM (above the axle) has passed
//     below the axle's horizontal and the rotors point below it;
//   - the ground's force on each wheel (wheel_ground_forces.h, GroundForces at the end
//     of every RK4 step, with the path's curvature: N_i - M s_dot^2 kappa / 2) must be one
//     a real ground can give. N_i <= 0, the motion needs the ground to pull: over an edge
//     the wheels leave the ground (kLeftGround, the free-body phase above); elsewhere the
//     wheel model, which has no hop and no roll, stops being valid: kWheelLifted, a crash
//     whose reason names the wheel, the time and the force, and the plant is then held
//     where the contact failed (Step only advances the clock, last_row() stays the
//     crash's: a log ends there), so nothing after it integrates a ground that pulls. A friction need above mu N_i (mu =
//     wheels.friction_coefficient) is kWheelSlipped, once each time it starts (not against
//     a face, whose push GroundForces does not see): the run goes on, the wheel model
//     still rolling without slip, so from that event on the motion is more than the
//     ground could give. A lift-off by the rotors (N <= 0 from their thrust, kLiftOff
//     above) is not such an event.
// The envelope's z is kinematic (the wheel model has no vertical dynamics on the ground);
// the change of curvature along a path (other than at the impacts) is neglected, as in
// the wheel model. Not modelled: faces above the axle (an overhang the wheel's top
// would hit), the two wheels' own tracks (the envelope is taken along the centre line),
// collisions in the air.
// Touch-down: the wheel's envelope reaches the axle while descending; the speed normal to
// the path is lost (faster than control.mode.max_touchdown_speed_mps is a crash) and the
// roll angle is dropped. A fall that began by leaving the ground is reported with its
// height (the edge's ground above the landing's) and where it began.
// Every event has a reason (event_reason(); a crash's stays in crash_reason()), e.g.
// "fell 1.00 m off an edge at (11.00, 2.00): touch-down 4.43 m/s",
// "blocked by a 0.50 m step at (3.00, 0.00) at 0.30 m/s", "fell over: pitch 95 deg at (x, y)".
//
// Sensors: gyro and accelerometer with white noise and a constant bias drawn per run
// (robot file `sim:`), both sampled at the start of a control step and delayed by
// sim.sensor_delay_s (so the log row of step k, stamped at its end t_k, holds the IMU
// sample of t_k - dt - sensor_delay_s for both). The accelerometer measures the specific
// force f_B = R_WB^T (a_W + g e_z): in the air the model's (aerial_model.h), on the
// ground the COM's mean acceleration over the previous step, (v_k - v_k-1) / dt. A motion
// capture samples the COM's position and the heading at sim.mocap_rate_hz with white
// noise (sim.mocap_noise_m, sim.mocap_yaw_noise_rad) and delivers each sample
// sim.mocap_delay_s later. With sim.estimator_in_loop (the default) the onboard
// estimator (estimator.h) turns these into the attitude, rates, position and velocity
// the controllers see; with it off they see the truth plus the IMU's noise on the rates,
// which isolates control from estimation. The servo encoders and the ESCs' speeds reach
// the controllers as they are.
//
// Battery: open-circuit voltage linear in charge between battery.empty_voltage_v and
// battery.full_voltage_v, internal resistance; it feeds the thrust curve.
#pragma once

#include <array>
#include <functional>
#include <memory>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "capsule/control/estimator.h"
#include "capsule/control/onboard.h"
#include "capsule/control/params.h"
#include "capsule/control/terrain.h"
#include "capsule/dynamics/aerial_model.h"
#include "capsule/dynamics/power.h"
#include "capsule/dynamics/wheel_ground_forces.h"
#include "capsule/dynamics/wheel_model.h"
#include "capsule/robot/robot.h"

namespace capsule::control {

// One control step of the simulation, in the flight-log CSV schema (docs/formats.md).
struct LogRow {
  double t_s = 0;
  formats::Mode mode = formats::Mode::kWheel;
  Vec3<double> gyro_B = Vec3<double>::Zero();
  Vec3<double> accel_B = Vec3<double>::Zero();
  Vec4<double> q_WB = Vec4<double>(1, 0, 0, 0);
  Vec3<double> p_W = Vec3<double>::Zero();   // COM
  Vec3<double> v_W = Vec3<double>::Zero();
  Vec2<double> motor_cmd = Vec2<double>::Zero();
  Vec2<double> thrust_n = Vec2<double>::Zero();
  Vec2<double> servo_cmd_rad = Vec2<double>::Zero();   // tilt command (position mode)
  Vec2<double> servo_rad = Vec2<double>::Zero();
  Vec2<double> servo_rate_rad_s = Vec2<double>::Zero();
  Vec2<double> wheel_cmd_rad_s = Vec2<double>::Zero(); // speed command (speed mode)
  double battery_v = 0;
  double battery_a = 0;
  double power_w = 0;
};

// Energy and time spent in each onboard mode.
struct ModeTotals {
  double time_s = 0;
  double energy_j = 0;
};

// What a step did to the plant. kLiftOff: the rotors lifted it; kLeftGround: the wheels
// lost the ground (an edge, a drop); kBlocked: a face stopped the wheels; kWheelLifted:
// the motion needs a ground that pulls (a crash); kWheelSlipped: it needs more friction
// than the ground has.
enum class SimEvent { kNone, kLiftOff, kTouchDown, kCrash, kLeftGround, kBlocked, kWheelLifted, kWheelSlipped };

// Whether the event ends the run (crashed() is true after it).
inline bool IsCrash(SimEvent e) { return e == SimEvent::kCrash || e == SimEvent::kWheelLifted; }

// The initial condition: on the ground (wheel plant) or in the air.
struct InitialState {
  formats::Mode mode = formats::Mode::kWheel;
  // Starting on the wheels (mode wheel, transition or takeoff): p_WA, the axle midpoint
  // A in W (the robot stands on the surface at or below z + r, else on the column's top).
  Vec3<double> p_WA = Vec3<double>::Zero();
  // Starting in the air (mode air or landing): p_WB, the COM in W, hovering.
  Vec3<double> p_WB = Vec3<double>::Zero();
  double yaw_rad = 0;
  // Starting in the air: the attitude R_WB as a unit quaternion (none: level at yaw_rad).
  std::optional<Vec4<double>> q_WB;
  double pitch_rad = 0;                     // wheel mode only
  Vec2<double> servo_rad = Vec2<double>::Zero();  // wheel mode: wheel angles
};

class Simulator {
 public:
  // `terrain` must outlive the simulator. `seed` draws sensor noise and biases.
  Simulator(const SimulatorParams& params, const Terrain& terrain, const InitialState& initial, unsigned seed = 1);
  // The same for a robot file's robot (SimulatorParamsFromRobot).
  Simulator(const robot::Robot& robot, const Terrain& terrain, const InitialState& initial, unsigned seed = 1);

  // One control period: measure, control, integrate. Returns what happened to the plant.
  SimEvent Step(const Reference& ref);

  double time_s() const { return t_s_; }
  double dt_s() const { return dt_s_; }
  formats::Mode mode() const { return onboard_.mode(); }
  bool airborne() const { return airborne_; }
  bool crashed() const { return crashed_; }
  // The integration diverged (a crash; its state no longer describes a robot).
  bool diverged() const { return diverged_; }
  const LogRow& last_row() const { return row_; }
  const std::array<ModeTotals, formats::kOnboardModeCount>& totals() const { return totals_; }
  const OnboardController& onboard() const { return onboard_; }

  // What the onboard estimated for the last step (the estimator's output, or the truth
  // with sim.estimator_in_loop 0): the state its controllers used.
  const NavigationEstimate& navigation() const { return navigation_; }
  Vec3<double> EstimatedCentre_W() const;  // the axle midpoint by the estimate

  // Truth, for tests and metrics (as of the end of the last step).
  Vec3<double> CentrePosition_W() const { return pose_.centre_W; }  // the axle midpoint
  Vec3<double> ComPosition_W() const { return pose_.com_W; }
  Vec3<double> ComVelocity_W() const { return pose_.v_com_W; }
  Vec4<double> Attitude_WB() const { return pose_.q_WB; }
  Vec3<double> BodyRate_B() const { return pose_.w_B; }
  double ForwardSpeed() const;             // along the heading, on the ground
  double Pitch() const;
  Vec2<double> ServoAngles() const;
  Vec2<double> ServoRates() const;         // relative to the body, rad/s
  // The aerial model's state (meaningful while airborne) and the battery's voltage.
  const dynamics::AerialState<double>& AirState() const { return x_air_; }
  double battery_voltage_v() const { return battery_v_; }
  double touchdown_speed_mps() const { return touchdown_speed_mps_; }
  // The last Step's event in words (empty after kNone), and why the run crashed (empty
  // while it has not).
  const std::string& event_reason() const { return event_reason_; }
  const std::string& crash_reason() const { return crash_reason_; }
  const WheelContact& contact() const { return contact_; }  // on the ground, as of the last step
  // The ground's force on each wheel at the end of the last step on the ground (with the
  // path's curvature), and the friction coefficient each needs (FrictionNeeded).
  const dynamics::WheelGroundForces<double>& ground_forces() const { return ground_forces_; }
  Vec2<double> FrictionNeeded() const { return dynamics::FrictionNeeded(ground_forces_); }

  // Writes a perturbation into the state (tests: pitch kicks, gusts). AddPitch moves the
  // body's pitch at once, which no gyro sees; KickPitch gives the body a pitch impulse
  // (N m s, a generalised impulse on delta alone: a push, which the gyro sees).
  void AddPitch(double delta_rad);
  void KickPitch(double impulse_n_m_s);

 private:
  // The plant's kinematics in W, computed once a step from either plant state.
  struct Pose {
    Vec4<double> q_WB = Vec4<double>(1, 0, 0, 0);
    dynamics::Mat3<double> R_WB = dynamics::Mat3<double>::Identity();
    Vec3<double> w_B = Vec3<double>::Zero();
    Vec3<double> centre_W = Vec3<double>::Zero();
    Vec3<double> com_W = Vec3<double>::Zero();
    Vec3<double> v_com_W = Vec3<double>::Zero();
  };
  Pose ComputePose() const;
  // Why the state has left physics (a non-finite value, a speed, body rate or position
  // no CapsuleBot reaches: kMaxSpeed_mps, kMaxBodyRate_rad_s, formats::kMaxCoordinate_m);
  // empty while it has not. A diverging integration (a control rate or step too coarse
  // for the loops, docs/control.md "Stability bounds") ends there as a crash.
  std::string Divergence() const;
  Vec3<double> AirCentre_W() const;
  OnboardInputs Measure();
  Vec3<double> Noise(double sigma);  // white noise of standard deviation sigma, per axis
  void IntegrateGround(const ActuatorCommand& cmd, double dt);
  void IntegrateAir(const ActuatorCommand& cmd, double dt);
  WheelContact GroundContact(double z_query) const;
  // Applies an impulse of the ground on the wheel that sets the speed along the path.
  void WheelImpulse(double new_speed);
  // The contact after a ground RK4 step from `before`; returns the event it caused.
  SimEvent ResolveContact(const dynamics::WheelState<double>& before, const WheelContact& contact_before, double h);
  // Stops the wheel against the face of contact c it rolled into at `speed`.
  SimEvent StopAtFace(const dynamics::WheelState<double>& before, const WheelContact& c, double speed);
  // To the air when no ground is within reach or the normal force is gone (an edge, the
  // rotors); empty while the wheels keep the ground c.
  std::optional<SimEvent> LeaveGround(const dynamics::WheelState<double>& before, const WheelContact& contact_before,
                                      const WheelContact& c, double h);
  void Crash(const std::string& reason);
  // The wheel model's input for the servo command (speed mode: the speed command; position
  // mode on the ground: the tilt law's rate).
  dynamics::WheelInput<double> WheelInputFor(const ActuatorCommand& cmd, const dynamics::WheelState<double>& x) const;
  // The ground's forces after a ground RK4 step ending at time t_end_s: kWheelLifted,
  // kLeftGround (over an edge) or kWheelSlipped when no real ground can give them.
  SimEvent CheckGroundForces(const ActuatorCommand& cmd, double t_end_s);
  void ToAir();
  SimEvent ToGround(const WheelContact& contact);
  // Records where the wheels lost the ground; false when it continues a fall begun
  // within 2 r of it (after a re-contact on the same edge).
  bool StartFall(const Vec3<double>& from);
  double PlantPower(const ActuatorCommand& cmd) const;
  void UpdateBattery(double power_w, double dt);

  SimulatorParams params_;
  const Terrain& terrain_;
  double dt_s_;
  OnboardController onboard_;

  bool airborne_ = false;
  bool crashed_ = false;
  bool diverged_ = false;
  bool contact_failed_ = false;  // kWheelLifted: the plant is held
  bool slipping_ = false;        // the friction need is above mu (kWheelSlipped reported)
  dynamics::WheelGroundForces<double> ground_forces_{};
  dynamics::AerialState<double> x_air_ = dynamics::AerialState<double>::Zero();
  dynamics::WheelState<double> x_ground_ = dynamics::WheelState<double>::Zero();
  Vec2<double> thrust_ground_ = Vec2<double>::Zero();  // rotor thrust states on the ground
  Vec2<double> tilt_rate_rad_s_ = Vec2<double>::Zero(); // in the air: the servos' rates as of the last step
  double t_s_ = 0;
  double battery_charge_ah_ = 0;
  double battery_v_ = 0;
  double touchdown_speed_mps_ = 0;
  WheelContact contact_;   // the wheel's contact on the ground (its slope, axle height)
  double axle_z_m_ = 0;    // the axle midpoint's height on the ground
  bool in_contact_with_face_ = false;  // one kBlocked a contact: until 1 cm away from it
  static constexpr double kFaceReleaseM = 0.01;
  dynamics::Vec2<double> face_contact_xy_ = dynamics::Vec2<double>::Zero();
  bool fell_ = false;      // airborne since the wheels lost the ground
  // Re-contacts less than this below the edge, soft enough, continue the fall (a sampled
  // envelope's facets around a map's lip), as do departures within 2 r of the first.
  static constexpr double kEdgeBounceM = 0.01;
  bool fall_pending_ = false;
  Vec3<double> fall_from_ = Vec3<double>::Zero();  // the axle's (x, y) and the ground's z where they lost it
  std::string event_reason_, crash_reason_;

  std::mt19937 rng_;
  std::normal_distribution<double> normal_{0.0, 1.0};
  Vec3<double> gyro_bias_ = Vec3<double>::Zero();
  Vec3<double> accel_bias_ = Vec3<double>::Zero();
  // What the sensors measured at one instant: the controllers' inputs and the specific force.
  struct Sample {
    OnboardInputs inputs;
    Vec3<double> accel_B = Vec3<double>::Zero();
  };
  Sample MeasureSample();
  std::vector<Sample> delay_line_;
  size_t delay_head_ = 0;
  // The estimator (sim.estimator_in_loop) and its motion-capture samples on their way.
  std::optional<Estimator> estimator_;
  std::vector<MocapSample> mocap_pending_;
  long step_count_ = 0;
  void SampleMocap();
  // Replaces the truth in `in` with the estimator's output after feeding it `measured`.
  void Estimate(const Sample& measured, OnboardInputs* in);
  NavigationEstimate navigation_;
  Vec3<double> last_v_W_ = Vec3<double>::Zero();  // COM velocity one step before pose_

  Pose pose_;
  LogRow row_;
  std::array<ModeTotals, formats::kOnboardModeCount> totals_{};
};

// A step's event as the scenarios list it: "lift-off", "touch-down 0.395316 m/s" (a
// flight's landing), "crash: <reason>", or the simulator's reason (a drop off an edge,
// leaving the ground, blocked); empty for kNone.
std::string EventText(SimEvent event, const Simulator& sim);

// Why a run's tracking figures (RMSEs, largest errors) are undefined, empty when they
// are defined: a run that diverged ("the run diverged: <where and why>"), or figures
// that are not all finite (`figures_finite` false).
std::string UndefinedTrackingReason(const Simulator& sim, bool figures_finite);

// Writes LogRows as the flight-log CSV of docs/formats.md, atomically
// (formats/output_file.h): the rows go to a temporary file beside `path`, and Commit()
// puts it in place. A writer destroyed without Commit() leaves `path` as it was. Every
// call throws formats::OutputError when the file cannot be written.
class CsvLogWriter {
 public:
  explicit CsvLogWriter(const std::string& path);
  ~CsvLogWriter();
  // Throws std::runtime_error for a row whose t_s is not after the last one's (the
  // simulator's clock goes on after a kWheelLifted crash, its last_row() does not: a log
  // ends at the crash).
  void Write(const LogRow& row);
  void Commit();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// The header line of the CSV log (no newline).
std::string CsvLogHeader();

}  // namespace capsule::control
