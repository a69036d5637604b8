// The parameters of control's controllers, simulator and trajectory follower, converted
// from the robot file once (the *ParamsFromRobot functions) at control's entry points
// (Simulator, OnboardController, TrajectoryFollower, FlyTrajectory, RunScenario each
// also take a robot::Robot) and passed below them. Gains and limits keep the robot
// file's own section types (robot::AerialControl, ...): they are the controllers'
// parameters as the file states them. Units as the robot file's: SI, the unit in a name.
#pragma once

#include "capsule/dynamics/aerial_model.h"
#include "capsule/dynamics/mixer.h"
#include "capsule/dynamics/power.h"
#include "capsule/dynamics/rotor.h"
#include "capsule/dynamics/wheel_model.h"
#include "capsule/robot/robot.h"

namespace capsule::control {

// The aerial cascade (aerial_controller.h).
struct AerialControllerParams {
  robot::AerialControl gains;           // control.aerial: gains, tilt, acceleration and rate limits
  double mass_kg = 0;                   // body.mass_kg
  dynamics::MixerGeometry mixer;        // the rotors' geometry, for the allocation
  dynamics::RotorParams<double> rotor;  // the thrust curve, for the voltage compensation
  dynamics::Vec3<double> inertia_kg_m2 = dynamics::Vec3<double>::Zero();  // body.inertia_kg_m2: J, diagonal, for the momentum rate
  double assembly_inertia_kg_m2 = 0;    // wheels.inertia_kg_m2: I_a, each assembly about its shaft
};

// The onboard estimator (estimator.h).
struct EstimatorParams {
  robot::EstimatorGains gains;  // control.estimator
  double mocap_noise_m = 0;     // sim.mocap_noise_m: the position source's noise sigma
  double mocap_delay_s = 0;     // sim.mocap_delay_s: its delay
};

// The wheel-mode controllers (wheel_controller.h).
struct WheelControllerParams {
  robot::TerrestrialControl terrestrial;  // control.terrestrial
  robot::TransitionControl transition;    // control.transition
  double wheel_radius_m = 0;              // geometry.wheel_radius_m
  double track_m = 0;                     // geometry.track_m
  dynamics::WheelParams<double> model{};  // the wheel model the balance gains are designed on
};

// The onboard software (onboard.h): the mode manager around both.
struct OnboardParams {
  double control_rate_hz = 0;  // sim.control_rate_hz: the loops' rate
  AerialControllerParams aerial;
  WheelControllerParams wheel;
  robot::ModeControl mode;     // control.mode: spin-up, landing descent, touch-down limit
};

// The closed-loop simulator (simulator.h): the plant's models, its battery and sensors,
// and the onboard it runs.
struct SimulatorParams {
  dynamics::AerialParams<double> aerial;
  dynamics::WheelParams<double> wheel;
  double wheel_friction_coefficient = 0;  // wheels.friction_coefficient: mu of each wheel on the ground
  dynamics::PowerParams<double> power;
  robot::Battery battery;      // battery:
  robot::Simulation sim;       // sim: RK4 substeps, IMU noise, biases and delay, the motion capture
  EstimatorParams estimator;   // used when sim.estimator_in_loop
  OnboardParams onboard;
};

// The trajectory follower (trajectory_follower.h).
struct FollowerParams {
  dynamics::AerialParams<double> aerial;  // the COM from the centre (dynamics/centre.h)
  dynamics::WheelParams<double> wheel;    // the feed-forward's balance pitch
  double takeoff_spinup_s = 0;            // planning.takeoff_spinup_s: the hold's spin-up share
};

AerialControllerParams AerialControllerParamsFromRobot(const robot::Robot& robot);
EstimatorParams EstimatorParamsFromRobot(const robot::Robot& robot);
WheelControllerParams WheelControllerParamsFromRobot(const robot::Robot& robot);
OnboardParams OnboardParamsFromRobot(const robot::Robot& robot);
SimulatorParams SimulatorParamsFromRobot(const robot::Robot& robot);
FollowerParams FollowerParamsFromRobot(const robot::Robot& robot);

}  // namespace capsule::control
