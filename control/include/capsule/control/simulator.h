// The closed-loop simulator: the onboard controllers (onboard.h) at sim.control_rate_hz
// around the plant, integrated with RK4 (sim.substeps steps a control period).
//
// The plant is hybrid: on the ground, the wheel-mode model (wheel_model.h) on the
// terrain's slope under the axle, with rotor thrusts as first-order lags; in the air, the
// 6-DoF model (aerial_model.h). Lift-off happens when the rotors unload the wheels
// (normal force <= 0); touch-down when a wheel reaches the terrain, where the vertical
// speed is lost (faster than control.mode.max_touchdown_speed_mps counts as a crash) and
// the roll angle is dropped. The servo is one model in both: speed mode tracks a wheel
// speed (ground), position mode tracks a tilt with a first-order lag and rate limit.
//
// Sensors: gyro and accelerometer with white noise and a constant bias drawn per run
// (robot file `sim:`), both sampled at the start of a control step and delayed by
// sim.sensor_delay_s (so the log row of step k, stamped at its end t_k, holds the IMU
// sample of t_k - dt - sensor_delay_s for both). The accelerometer measures the specific
// force f_B = R_WB^T (a_W + g e_z): in the air the model's (aerial_model.h), on the
// ground the COM's mean acceleration over the previous step, (v_k - v_k-1) / dt. The
// estimator is not simulated: attitude, position and velocity reach the controllers as
// truth plus the IMU's noise on the rates; this isolates control from estimation.
//
// Battery: open-circuit voltage linear in charge between battery.empty_voltage_v and
// battery.full_voltage_v, internal resistance; it feeds the thrust curve.
#pragma once

#include <array>
#include <functional>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "capsule/control/onboard.h"
#include "capsule/control/terrain.h"
#include "capsule/dynamics/aerial_model.h"
#include "capsule/dynamics/power.h"
#include "capsule/dynamics/wheel_model.h"
#include "capsule/robot/robot.h"

namespace capsule::control {

// One control step of the simulation, in the flight-log CSV schema (docs/formats.md).
struct LogRow {
  double t_s = 0;
  Mode mode = Mode::kWheel;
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

enum class SimEvent { kNone, kLiftOff, kTouchDown, kCrash };

// The initial condition: on the ground (wheel plant) or in the air.
struct InitialState {
  Mode mode = Mode::kWheel;
  Vec3<double> p_W = Vec3<double>::Zero();  // axle midpoint on the ground, COM in the air
  double yaw_rad = 0;
  double pitch_rad = 0;                     // wheel mode only
  Vec2<double> servo_rad = Vec2<double>::Zero();  // wheel mode: wheel angles
};

class Simulator {
 public:
  // `terrain` must outlive the simulator. `seed` draws sensor noise and biases.
  Simulator(const robot::Robot& robot, const Terrain& terrain, const InitialState& initial,
            unsigned seed = 1);

  // One control period: measure, control, integrate. Returns what happened to the plant.
  SimEvent Step(const Reference& ref);

  double time_s() const { return t_s_; }
  double dt_s() const { return dt_s_; }
  Mode mode() const { return onboard_.mode(); }
  bool airborne() const { return airborne_; }
  bool crashed() const { return crashed_; }
  const LogRow& last_row() const { return row_; }
  const std::array<ModeTotals, kModeCount>& totals() const { return totals_; }
  const OnboardController& onboard() const { return onboard_; }

  // Truth, for tests and metrics (as of the end of the last step).
  Vec3<double> CentrePosition_W() const { return pose_.centre_W; }  // the axle midpoint
  Vec3<double> ComPosition_W() const { return pose_.com_W; }
  Vec3<double> ComVelocity_W() const { return pose_.v_com_W; }
  Vec4<double> Attitude_WB() const { return pose_.q_WB; }
  Vec3<double> BodyRate_B() const { return pose_.w_B; }
  double ForwardSpeed() const;             // along the heading, on the ground
  double Pitch() const;
  Vec2<double> ServoAngles() const;
  double touchdown_speed_mps() const { return touchdown_speed_mps_; }

  // Writes a perturbation into the state (tests: pitch kicks, gusts).
  void AddPitch(double delta_rad);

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
  Vec3<double> AirCentre_W() const;
  OnboardInputs Measure();
  Vec3<double> Noise(double sigma);  // white noise of standard deviation sigma, per axis
  void IntegrateGround(const ActuatorCommand& cmd, double dt);
  void IntegrateAir(const ActuatorCommand& cmd, double dt);
  double Slope(double x, double y, double yaw) const;
  void ToAir();
  void ToGround();
  double PlantPower(const ActuatorCommand& cmd) const;
  void UpdateBattery(double power_w, double dt);

  robot::Robot robot_;
  const Terrain& terrain_;
  double dt_s_;
  dynamics::AerialParams<double> aerial_;
  dynamics::WheelParams<double> wheel_;
  dynamics::PowerParams<double> power_;
  OnboardController onboard_;

  bool airborne_ = false;
  bool crashed_ = false;
  dynamics::AerialState<double> x_air_ = dynamics::AerialState<double>::Zero();
  dynamics::WheelState<double> x_ground_ = dynamics::WheelState<double>::Zero();
  Vec2<double> thrust_ground_ = Vec2<double>::Zero();  // rotor thrust states on the ground
  double t_s_ = 0;
  double battery_charge_ah_ = 0;
  double battery_v_ = 0;
  double touchdown_speed_mps_ = 0;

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
  Vec3<double> last_v_W_ = Vec3<double>::Zero();  // COM velocity one step before pose_

  Pose pose_;
  LogRow row_;
  std::array<ModeTotals, kModeCount> totals_{};
};

// Writes LogRows as the flight-log CSV of docs/formats.md.
class CsvLogWriter {
 public:
  explicit CsvLogWriter(const std::string& path);  // throws std::runtime_error if unwritable
  ~CsvLogWriter();
  void Write(const LogRow& row);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// The header line of the CSV log (no newline).
std::string CsvLogHeader();

}  // namespace capsule::control
