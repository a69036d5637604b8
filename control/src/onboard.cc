#include "capsule/control/onboard.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace capsule::control {

using formats::Mode;

namespace {

constexpr double kStoppedSpeedMps = 0.05;
constexpr double kStoppedPitchRateRadS = 0.2;
constexpr double kLiftOffThrustFraction = 1.3;

}  // namespace

OnboardController::OnboardController(const OnboardParams& p, Mode initial_mode)
    : params_(p),
      dt_s_(1.0 / p.control_rate_hz),
      aerial_(p.aerial, dt_s_),
      wheel_(p.wheel, dt_s_),
      mode_(initial_mode) {
  if (initial_mode == Mode::kHold) throw std::invalid_argument("onboard: hold is the vehicle's failsafe, not an onboard mode");
}

OnboardController::OnboardController(const robot::Robot& robot, Mode initial_mode)
    : OnboardController(OnboardParamsFromRobot(robot), initial_mode) {}

void OnboardController::Enter(Mode mode, const OnboardInputs& in) {
  const Mode previous = mode_;
  mode_ = mode;
  time_in_mode_s_ = 0;
  transition_done_s_ = 0;
  // Integrators restart where a loop starts; take-off -> air keeps the aerial ones.
  if (mode == Mode::kTakeoff) aerial_.Reset();
  if (mode == Mode::kLanding) {
    landing_start_W_ = in.nav.p_W;
    landing_yaw_rad_ = dynamics::YawPitchRollFromQuaternion(in.nav.q_WB)[0];
  }
  if (mode == Mode::kWheel && mode != previous) wheel_.Reset();
}

ActuatorCommand OnboardController::Air(const AerialReference& ref, const OnboardInputs& in) {
  NavigationEstimate nav = in.nav;
  nav.tilt_rad = in.wheel.servo_angle_rad;
  nav.tilt_rate_rad_s = in.wheel.servo_rate_rad_s;
  if (ref.attitude_mode) {
    if (!ref.attitude) throw std::invalid_argument("onboard: an attitude-mode reference without its attitude");
    last_aerial_ = aerial_.UpdateAttitude(ref.attitude->q_WB, ref.attitude->thrust_n, ref.attitude->w_B, nav);
  } else {
    last_aerial_ = aerial_.Update(ref, nav);
  }
  ActuatorCommand cmd;
  cmd.motor_cmd = last_aerial_.motor_cmd;
  cmd.servo_mode = ServoMode::kPosition;
  cmd.servo_cmd = last_aerial_.tilt_cmd_rad;
  return cmd;
}

ActuatorCommand OnboardController::Update(const Reference& ref, const OnboardInputs& in) {
  const double speed = ForwardSpeedFromEncoders(in.wheel, params_.wheel.wheel_radius_m);
  // Guarded switches first, then the controller of the state we are in.
  switch (mode_) {
    case Mode::kWheel:
      if (ref.locomotion == Locomotion::kAir && std::abs(speed) < kStoppedSpeedMps &&
          std::abs(in.wheel.pitch_rate_rad_s) < kStoppedPitchRateRadS) {
        Enter(Mode::kTransition, in);
      }
      break;
    case Mode::kTransition: {
      if (ref.locomotion == Locomotion::kWheel) {
        Enter(Mode::kWheel, in);
        break;
      }
      const double tol = params_.wheel.transition.done_tolerance_deg * M_PI / 180;
      bool vertical = std::abs(in.wheel.pitch_rad) < tol;
      for (int i = 0; i < 2; ++i) {
        vertical &= std::abs(in.wheel.pitch_rad + dynamics::WrapAngle(in.wheel.servo_angle_rad[i])) < tol;
      }
      transition_done_s_ = vertical ? transition_done_s_ + dt_s_ : 0;
      if (transition_done_s_ >= params_.wheel.transition.done_hold_s && !ref.hold_takeoff) Enter(Mode::kTakeoff, in);
      break;
    }
    case Mode::kTakeoff:
      if (!in.ground_contact) Enter(Mode::kAir, in);
      break;
    case Mode::kAir:
      if (ref.locomotion == Locomotion::kWheel) Enter(Mode::kLanding, in);
      break;
    case Mode::kLanding:
      if (in.ground_contact) Enter(Mode::kWheel, in);
      break;
    case Mode::kHold:  // never the onboard's mode (the constructor refuses it)
      break;
  }
  time_in_mode_s_ += dt_s_;

  ActuatorCommand cmd;
  switch (mode_) {
    case Mode::kWheel: {
      const bool braking = ref.locomotion == Locomotion::kAir;
      cmd.servo_cmd = wheel_.Terrestrial(braking ? 0.0 : ref.forward_speed_mps, braking ? 0.0 : ref.yaw_rate_rad_s,
                                         in.wheel, braking ? WheelFeedForward{} : ref.wheel_feed_forward);
      return cmd;
    }
    case Mode::kTransition:
      cmd.servo_cmd = wheel_.Transition(in.wheel);
      return cmd;
    case Mode::kTakeoff: {
      // Rotors vertical (through the axle, so no pitch torque) and ramping past the
      // weight; the wheels keep the body balanced until the robot lifts off.
      const double ramp = std::min(1.0, time_in_mode_s_ / params_.mode.spinup_s);
      const double thrust = kLiftOffThrustFraction * params_.aerial.mass_kg * robot::kGravity / 2 * ramp;
      const double u = dynamics::CommandForThrust(params_.aerial.rotor, thrust, in.nav.battery_v);
      cmd.motor_cmd = Vec2<double>(u, u);
      cmd.servo_cmd = wheel_.Transition(in.wheel);
      return cmd;
    }
    case Mode::kAir:
      return Air(ref.air, in);
    case Mode::kLanding: {
      AerialReference down;
      const double descent = params_.mode.landing_descent_mps;
      down.p_W = landing_start_W_ - Vec3<double>(0, 0, descent * time_in_mode_s_);
      down.v_W = Vec3<double>(0, 0, -descent);
      down.yaw_rad = landing_yaw_rad_;
      return Air(down, in);
    }
    case Mode::kHold:
      break;
  }
  return cmd;
}

}  // namespace capsule::control
