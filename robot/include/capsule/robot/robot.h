// The robot description: every number capsule knows about one CapsuleBot.
//
// One plain aggregate, read from a YAML robot file (robot_file.h) and passed by
// const reference to every module. SI units throughout; a field whose unit is not
// obvious carries it in its name. Frames (docs/dynamics.md, "Frames and conventions"):
//   W  world/map frame, z up (x, y horizontal), origin of the map;
//   B  body frame at the centre of mass: x forward, y left (along the wheel axle,
//      towards rotor 1), z up (FLU). Rotor 1 is the left rotor (+y_B), rotor 2 the
//      right one (-y_B). Tilt angle theta_i > 0 turns rotor i's thrust from +z_B
//      towards +x_B (a positive rotation about +y_B).
#pragma once

#include <array>
#include <optional>
#include <string>
#include <vector>

namespace capsule::robot {

struct Body {
  double mass_kg = 0;                           // total mass, wheels included
  std::array<double, 3> inertia_kg_m2{};        // diagonal of J_B about the COM
  double linear_drag_n_s_m = 0;                 // aerodynamic drag force per m/s of airspeed
};

struct Geometry {
  double rotor_spacing_m = 0;     // D: distance between the two rotor hubs (along y_B)
  double rotor_height_m = 0;      // H: height of the rotor hubs (on the wheel axle) above the COM, z_B
  double com_offset_x_m = 0;      // COM ahead of the axle along x_B
  double wheel_radius_m = 0;
  double track_m = 0;             // distance between the two wheels' contact points
  std::array<double, 3> size_m{}; // body box: length (x), width (y), height (z)
};

struct Wheels {
  double mass_kg = 0;              // one wheel assembly turning with the shaft
  double inertia_kg_m2 = 0;        // one wheel-rotor assembly (wheel, motor, propeller) about the shaft:
                                   // the wheel's inertia on the ground, the tilt axis's in the air
  double rolling_resistance = 0;   // C_rr: rolling force = C_rr * normal force
  double yaw_damping_n_m_s = 0;    // tyre scrub torque per yaw rate
  double friction_coefficient = 0; // mu: the ground's friction on a wheel is at most mu times its normal force
};

struct Rotors {
  double max_thrust_n = 0;          // one rotor at full command and nominal voltage
  double min_thrust_n = 0;          // one rotor at idle (armed)
  double thrust_curve_quadratic = 0;// k in F = F_max ((1-k) u + k u^2), u in [0,1]
  double thrust_voltage_exponent = 0;// F scales with (V / V_nominal)^e; 0 ignores voltage
  double time_constant_s = 0;       // first-order lag from commanded to actual thrust
  double drag_torque_coeff_m = 0;   // c_q: reaction torque = c_q * F about the rotor axis
  // Rotor drag of one rotor at full speed (n = sqrt(F / F_max) = 1), per m/s of body velocity
  // in its disc's plane: the in-plane force c_rd n v and the flapping moment c_rm n t x v
  // (dynamics/aerial_model.h, sysid/multirotor.h).
  double rotor_drag_n_s_m = 0;      // c_rd
  double rotor_drag_moment_n_s = 0; // c_rm (N m per m/s)
  double diameter_m = 0;
  double spin_inertia_kg_m2 = 0;    // propeller and motor bell about the spin axis
  double max_speed_rad_s = 0;       // propeller speed at max_thrust_n (F = k Omega^2)
};

struct Servos {
  double tilt_limit_deg = 0;        // |theta_i| in the air
  double rate_limit_deg_s = 0;      // |theta_i dot| in the air
  double time_constant_s = 0;       // first-order lag of the tilt position loop
  double torque_limit_n_m = 0;      // stall torque at the shaft (1:1 gear) at the servo's supply voltage
  double speed_limit_rad_s = 0;     // no-load speed at the supply voltage, relative to the body
  double velocity_gain_n_m_s = 0;   // servo speed loop: torque per (rad/s) of speed error
};

struct Power {
  double air_density_kg_m3 = 0;
  double figure_of_merit = 0;       // rotor: ideal induced power / shaft power
  double motor_esc_efficiency = 0;  // shaft power / electrical power
  double avionics_w = 0;            // flight controller, receiver, ESC standby; both modes
  double servo_idle_w = 0;          // one servo's electronics, powered in both modes
  double servo_torque_constant_n_m_per_a = 0;  // at the shaft
  double servo_resistance_ohm = 0;
  double servo_gear_efficiency = 0;
};

struct Battery {
  double full_voltage_v = 0;
  double empty_voltage_v = 0;
  double nominal_voltage_v = 0;     // thrust curve reference voltage
  double capacity_ah = 0;
  double internal_resistance_ohm = 0;
  double reserve_fraction = 0;      // share of the capacity a mission must leave in the battery
};

struct AerialControl {
  std::array<double, 3> position_p_1_s{};    // velocity command per metre of position error
  std::array<double, 3> velocity_p_1_s{};    // acceleration per m/s of velocity-command error
  std::array<double, 3> velocity_i_1_s2{};   // on the integral of the velocity-command error
  double max_tilt_deg = 0;                   // attitude the position loop may ask for
  double max_accel_mps2 = 0;                 // horizontal acceleration the position loop may ask for
  std::array<double, 3> attitude_p_1_s{};    // K_p^att, per axis
  std::array<double, 3> rate_p{};            // K_p^rt  [N m s/rad], per axis
  std::array<double, 3> rate_i{};            // K_i^rt  [N m/rad]
  std::array<double, 3> rate_d{};            // K_d^rt  [N m s^2/rad]
  std::array<double, 3> rate_integral_limit_n_m{};  // anti-windup clamp on the I term
  double max_rate_rad_s = 0;                 // clamp on the attitude loop's output
};

// The balance cascade's K_p, K_d, K_v and K_vi are not here: control places the closed
// loop's poles below on the wheel model at the control rate (control/wheel_balance_design.h).
struct TerrestrialControl {
  double balance_natural_frequency_rad_s = 0;  // the fast pole pair: |s|
  double balance_damping = 0;                  // and its damping ratio
  std::array<double, 2> balance_decay_rates_1_s{};  // the two real poles, -s
  double max_pitch_ref_deg = 0;
  double pitch_i = 0;                    // K_i^terr: wheel rad/s per rad s of integrated pitch error
  double yaw_rate_gain = 0;              // K_gamma^terr: wheel rad/s per rad/s of yaw-rate error
};

struct TransitionControl {
  // The wheel-position loop around the balance cascade (docs/control.md, "Controllers").
  double position_p_1_s = 0;       // speed command per metre of mean wheel-angle error (r x)
  double position_i_1_s2 = 0;      // on its integral
  double max_speed_mps = 0;        // limit of that speed command
  double max_accel_mps2 = 0;       // and of its rate of change
  double differential_p_1_s = 0;   // turn rate per unit of half the wheel-angle difference
  double done_tolerance_deg = 0;   // rotors this close to vertical ...
  double done_hold_s = 0;          // ... for this long ends the transition
};

struct ModeControl {
  double spinup_s = 0;            // rotor ramp from idle to hover thrust before lift-off
  double landing_descent_mps = 0; // vertical speed commanded while landing
  double max_touchdown_speed_mps = 0;  // faster contact counts as a crash in the simulator
};

// The onboard estimator's tuning (control/estimator.h).
struct EstimatorGains {
  double accel_gain_1_s = 0;          // k_a: attitude correction per rad of specific-force direction error
  double gyro_bias_gain_1_s2 = 0;     // k_b: gyro bias rate per rad of that error
  double heading_gain = 0;            // k_psi: fraction of the heading error turned out per motion-capture sample
  double heading_bias_gain_rad_s = 0; // k_psi,b: gyro bias change per rad of heading error, per sample
  double jerk_noise_m2_s5 = 0;        // q_j: white jerk spectral density of the position filter
};

struct Control {
  AerialControl aerial;
  TerrestrialControl terrestrial;
  TransitionControl transition;
  ModeControl mode;
  EstimatorGains estimator;
};

struct Planning {
  double wheel_power_w = 0, wheel_speed_mps = 0, wheel_climb_efficiency = 0;
  // Flight is priced from the rotor and power models (dynamics/flight_power.h); this
  // factor scales the model's flight power (1: the model as it is).
  double air_power_factor = 1;
  double max_air_speed_mps = 0;    // |v_WB_W| limit of the planned and optimised flight
  double max_climb_mps = 0;        // |v_z| limit in the air
  double takeoff_climb_mps = 0;    // v_z limit of the take-off's rise (the lift-off transient)
  double takeoff_align_s = 0, takeoff_spinup_s = 0;  // the trajectory's hold before a take-off
  double time_weight_j_per_s = 0;
  double air_noise_db_at_1m = 0, wheel_noise_db_at_1m = 0;
};

// What unobserved space counts as (docs/maps.md, "Unknown space"): an obstacle, free,
// or (rolling only) head room: free above observed free space, never ground.
enum class UnknownSpace { kObstacle, kHeadRoom, kFree };

struct MapRules {
  UnknownSpace unknown_space_roll = UnknownSpace::kHeadRoom;
  UnknownSpace unknown_space_fly = UnknownSpace::kObstacle;
  double max_slope_deg = 0;
  double max_step_m = 0;
  double clearance_margin_m = 0;   // above the robot's height, and around it in the air
  // Map conditioning (docs/maps.md, "Conditioning"): the floor under free space that has
  // no support ("auto", "none" or a height in m in the map frame W), the band above the
  // floor the mapping sensor never observed [m], the largest unknown pocket inside
  // observed free space that counts as free [m], the radius that turns a point map's
  // voxels into surfaces [m] (0: off), and the map's frame: p_W = s R p_map + t with
  // R = Rz(yaw) Ry(pitch) Rx(roll).
  std::string floor = "auto";
  double sensor_blind_band_m = 0;
  double max_hole_m = 0;
  double inflate_m = 0;
  double transform_scale = 1;
  std::array<double, 3> transform_rpy_deg{};
  std::array<double, 3> transform_translation_m{};
};

struct Simulation {
  double control_rate_hz = 0;       // onboard loop rate (the paper's 400 Hz)
  int substeps = 0;                 // RK4 steps per control period
  double gyro_noise_rad_s = 0;      // white noise sigma per sample
  double accel_noise_mps2 = 0;
  double gyro_bias_rad_s = 0;       // constant bias sigma, drawn per run
  double accel_bias_mps2 = 0;
  double sensor_delay_s = 0;
  int estimator_in_loop = 1;        // 1: the controllers see the estimator's output; 0: truth plus the IMU's noise
  double mocap_rate_hz = 0;         // the position source: motion capture
  double mocap_noise_m = 0;         // position noise sigma per axis
  double mocap_yaw_noise_rad = 0;   // heading noise sigma
  double mocap_delay_s = 0;         // from the cameras' exposure to the sample's arrival onboard
};

// The MAVLink link's own settings (capsule::firmware_bridge; docs/firmware_bridge.md).
// Thrust, tilt and wheel-speed refusal limits come from rotors, control and servos.
struct Bridge {
  double max_air_speed_mps = 0;     // refuse faster setpoints in the air
  double max_setpoint_jump_m = 0;   // refuse a larger step between consecutive positions
  double link_timeout_s = 0;        // no vehicle heartbeat this long: the link is lost
  double prestream_s = 0;           // first setpoint streamed this long before the mode switch
  double setpoint_timeout_s = 0;    // vehicle holds (wheels) or lands (air) after this silence
  double heartbeat_rate_hz = 0;     // HEARTBEAT (and the vehicle's SYSTEM_TIME)
  double telemetry_rate_hz = 0;     // vehicle ATTITUDE and LOCAL_POSITION_NED
  double heartbeat_wait_s = 0;      // how long stream/upload wait for the first heartbeat
  double command_timeout_s = 0;     // COMMAND_LONG resent after this long without its ACK
  double mission_timeout_s = 0;     // mission message resent / item re-requested after this
};

// The rotor layout system identification fits (capsule fit, docs/sysid.md). The other
// commands model the bi-copter of `geometry` and ignore this section.
enum class AirframeModel { kBicopter, kMultirotor };

// One rotor of the generic multirotor model. Positions are in B axes from a reference
// point; the COM sits at (geometry.com_offset_x_m, 0, -geometry.rotor_height_m) from it,
// so for the bi-copter the reference point is the axle's midpoint.
struct AirframeRotor {
  std::array<double, 3> position_m{};  // hub
  std::array<double, 3> axis{};        // thrust direction at zero tilt (unit)
  double spin = 0;                     // +1 counter-clockwise about +axis (drag torque -c_q F axis), -1 clockwise
  std::array<double, 3> tilt_axis{};   // zero: fixed rotor; else the unit axis its servo turns the thrust about
  std::optional<int> servo;            // a tilting rotor's servo: column of servo_rad (0-based); empty: fixed
};

// What a log's motor commands are: normalised (PX4 actuator_motors, the flight-log CSV)
// or PWM pulse widths in microseconds (PX4 actuator_outputs, a CSV mapped as pwm_us).
enum class MotorCommandUnit { kNormalised, kPwmUs };

struct Airframe {
  AirframeModel model = AirframeModel::kBicopter;  // bicopter: the two tilting rotors of `geometry`
  std::vector<AirframeRotor> rotors;               // multirotor: the rotors, in motor_outputs' order
  // Rotor i's command is the log's actuator output motor_outputs[i] (0-based: PX4
  // actuator_outputs.output[k] or actuator_motors.control[k], the CSV's motor{k+1}_cmd),
  // one entry per rotor (2 for the bi-copter: left, right).
  std::vector<int> motor_outputs;
  MotorCommandUnit command_unit = MotorCommandUnit::kNormalised;
  // The command at zero thrust (u = 0) and at full thrust (u = 1), in command_unit.
  std::array<double, 2> command_range{};
};

struct Robot {
  std::string name;
  Body body;
  Geometry geometry;
  Wheels wheels;
  Rotors rotors;
  Servos servos;
  Power power;
  Battery battery;
  Control control;
  Planning planning;
  MapRules maps;
  Simulation sim;
  Bridge bridge;
  Airframe airframe;
};

constexpr double kGravity = 9.80665;  // m/s^2, standard gravity

}  // namespace capsule::robot
