#include "capsule/control/simulator.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>
#include <limits>
#include <optional>
#include <stdexcept>

#include "capsule/dynamics/battery.h"
#include "capsule/dynamics/centre.h"
#include "capsule/formats/output_file.h"
#include "capsule/formats/plan.h"
#include "capsule/dynamics/integrator.h"

namespace capsule::control {

using formats::Mode;

namespace {

using AI = dynamics::AerialIndex;
using WI = dynamics::WheelIndex;
using dynamics::Mat3;

template <class... Args>
std::string Format(const char* fmt, Args... args) {
  char buf[256];
  std::snprintf(buf, sizeof buf, fmt, args...);
  return buf;
}

}  // namespace

Simulator::Simulator(const SimulatorParams& params, const Terrain& terrain, const InitialState& initial, unsigned seed)
    : params_(params),
      terrain_(terrain),
      dt_s_(1.0 / params.onboard.control_rate_hz),
      onboard_(params.onboard, initial.mode),
      rng_(seed) {
  battery_charge_ah_ = params.battery.capacity_ah;
  battery_v_ = params.battery.full_voltage_v;
  for (int i = 0; i < 3; ++i) {
    gyro_bias_[i] = params.sim.gyro_bias_rad_s * normal_(rng_);
    accel_bias_[i] = params.sim.accel_bias_mps2 * normal_(rng_);
  }
  const size_t delay_steps = static_cast<size_t>(std::lround(params.sim.sensor_delay_s / dt_s_));
  delay_line_.resize(delay_steps + 1);

  const bool in_air = initial.mode == Mode::kAir || initial.mode == Mode::kLanding;
  if (in_air) {
    airborne_ = true;
    x_air_ = dynamics::HoverState(params_.aerial, initial.p_WB, initial.yaw_rad);
    if (initial.q_WB) {
      if (!(initial.q_WB->norm() > 1e-9)) {
        throw std::invalid_argument("simulator: the initial attitude q_WB is not a rotation");
      }
      x_air_.segment<4>(AI::kQuaternion) = initial.q_WB->normalized();
    }
  } else {
    x_ground_.setZero();
    x_ground_[WI::kX] = initial.p_WA[0];
    x_ground_[WI::kY] = initial.p_WA[1];
    x_ground_[WI::kYaw] = initial.yaw_rad;
    x_ground_[WI::kPitch] = initial.pitch_rad;
    x_ground_.segment<2>(WI::kServo) = initial.servo_rad;
    contact_ = GroundContact(initial.p_WA[2] + params_.wheel.wheel_radius_m);
    if (!contact_.ground || contact_.blocked_ahead || contact_.blocked_behind) {
      contact_ = GroundContact(std::numeric_limits<double>::infinity());  // placed below its ground: the top
    }
    axle_z_m_ = contact_.axle_z_m;
  }
  pose_ = ComputePose();
  last_v_W_ = pose_.v_com_W;
  // Fill the delay line with the initial measurement.
  const Sample first = MeasureSample();
  std::fill(delay_line_.begin(), delay_line_.end(), first);
  if (params_.sim.estimator_in_loop) estimator_.emplace(params_.estimator, dt_s_, pose_.com_W, pose_.v_com_W, pose_.q_WB);
  navigation_ = first.inputs.nav;
}

Vec3<double> Simulator::EstimatedCentre_W() const {
  return dynamics::CentreFromCom(params_.aerial, navigation_.p_W, dynamics::RotationFromQuaternion<double>(navigation_.q_WB));
}

void Simulator::SampleMocap() {
  const auto& s = params_.sim;
  const long period = std::max(1L, std::lround(1.0 / (s.mocap_rate_hz * dt_s_)));
  if (step_count_ % period != 0) return;
  MocapSample m;
  m.t_s = t_s_;
  m.p_W = pose_.com_W + Noise(s.mocap_noise_m);
  m.yaw_rad = dynamics::YawPitchRollFromQuaternion(pose_.q_WB)[0];
  if (s.mocap_yaw_noise_rad > 0) m.yaw_rad += s.mocap_yaw_noise_rad * normal_(rng_);
  mocap_pending_.push_back(m);
}

void Simulator::Estimate(const Sample& measured, OnboardInputs* in) {
  SampleMocap();
  // The samples whose delay has passed, oldest first.
  size_t done = 0;
  while (done < mocap_pending_.size() && mocap_pending_[done].t_s + params_.sim.mocap_delay_s <= t_s_ + 1e-9) {
    estimator_->AddMocap(mocap_pending_[done++]);
  }
  mocap_pending_.erase(mocap_pending_.begin(), mocap_pending_.begin() + done);
  estimator_->Update(t_s_, measured.inputs.nav.w_B, measured.accel_B);
  in->nav.p_W = estimator_->Position_W();
  in->nav.v_W = estimator_->Velocity_W();
  in->nav.q_WB = estimator_->Attitude_WB();
  in->nav.w_B = estimator_->BodyRate_B();
  const double pitch = dynamics::YawPitchRollFromQuaternion(in->nav.q_WB)[1];
  const Vec3<double>& w = in->nav.w_B;
  in->wheel.pitch_rad = pitch;
  in->wheel.pitch_rate_rad_s = w[1];
  in->wheel.yaw_rate_rad_s = w[2] * std::cos(pitch) - w[0] * std::sin(pitch);
}

Simulator::Simulator(const robot::Robot& robot, const Terrain& terrain, const InitialState& initial, unsigned seed)
    : Simulator(SimulatorParamsFromRobot(robot), terrain, initial, seed) {}

WheelContact Simulator::GroundContact(double z_query) const {
  return FindWheelContact(terrain_, x_ground_[WI::kX], x_ground_[WI::kY], x_ground_[WI::kYaw], z_query,
                          params_.wheel.wheel_radius_m);
}

Simulator::Pose Simulator::ComputePose() const {
  Pose pose;
  if (airborne_) {
    pose.q_WB = x_air_.segment<4>(AI::kQuaternion);
    pose.R_WB = dynamics::RotationFromQuaternion<double>(pose.q_WB);
    pose.w_B = x_air_.segment<3>(AI::kRate);
    pose.com_W = x_air_.segment<3>(AI::kPosition);
    pose.centre_W = dynamics::CentreFromCom(params_.aerial, pose.com_W, pose.R_WB);
    pose.v_com_W = x_air_.segment<3>(AI::kVelocity);
    return pose;
  }
  const double x = x_ground_[WI::kX], y = x_ground_[WI::kY], yaw = x_ground_[WI::kYaw];
  const double beta = contact_.slope_rad;
  const double cy = std::cos(yaw), sy = std::sin(yaw), cb = std::cos(beta), sb = std::sin(beta);
  pose.q_WB = dynamics::QuaternionFromYawPitchRoll(yaw, x_ground_[WI::kPitch], 0);
  pose.R_WB = dynamics::RotationFromQuaternion<double>(pose.q_WB);
  // Pitching turns about the heading's left axis, yawing about the world vertical.
  const Vec3<double> w_W = x_ground_[WI::kPitchRate] * Vec3<double>(-sy, cy, 0) + Vec3<double>(0, 0, x_ground_[WI::kYawRate]);
  pose.w_B = pose.R_WB.transpose() * w_W;
  pose.centre_W = Vec3<double>(x, y, axle_z_m_);
  const Vec3<double> r_com_W = pose.R_WB * dynamics::ComFromCentre_B(params_.aerial);  // the COM from the centre
  pose.com_W = pose.centre_W + r_com_W;
  const Vec3<double> tangent(cb * cy, cb * sy, sb);
  pose.v_com_W = x_ground_[WI::kSpeed] * tangent + w_W.cross(r_com_W);
  return pose;
}

Vec3<double> Simulator::AirCentre_W() const {
  const Mat3<double> R = dynamics::RotationFromQuaternion<double>(x_air_.segment<4>(AI::kQuaternion));
  return dynamics::CentreFromCom(params_.aerial, Vec3<double>(x_air_.segment<3>(AI::kPosition)), R);
}

double Simulator::ForwardSpeed() const {
  if (!airborne_) return x_ground_[WI::kSpeed];
  const double yaw = dynamics::YawPitchRollFromQuaternion(pose_.q_WB)[0];
  return pose_.v_com_W.head<2>().dot(dynamics::Vec2<double>(std::cos(yaw), std::sin(yaw)));
}

double Simulator::Pitch() const {
  if (!airborne_) return x_ground_[WI::kPitch];
  return dynamics::YawPitchRollFromQuaternion(pose_.q_WB)[1];
}

Vec2<double> Simulator::ServoAngles() const {
  return airborne_ ? Vec2<double>(x_air_.segment<2>(AI::kTilt)) : Vec2<double>(x_ground_.segment<2>(WI::kServo));
}

Vec2<double> Simulator::ServoRates() const {
  return airborne_ ? tilt_rate_rad_s_ : dynamics::ServoRelativeSpeed(params_.wheel, x_ground_);
}

void Simulator::KickPitch(double impulse_n_m_s) {
  if (airborne_) throw std::logic_error("KickPitch: only on the ground");
  // M [d s_dot; d delta_dot] = [0; J] with the wheel model's mass matrix.
  const double r = params_.wheel.wheel_radius_m, ml = params_.wheel.body_mass_kg * params_.wheel.body_com_distance_m;
  const double m11 = params_.wheel.total_mass_kg + 2 * params_.wheel.wheel_inertia_kg_m2 / (r * r);
  const double m12 = ml * std::cos(x_ground_[WI::kPitch] + params_.wheel.body_com_angle_rad + contact_.slope_rad);
  const double m22 = params_.wheel.body_pitch_inertia_kg_m2 + ml * params_.wheel.body_com_distance_m;
  const double det = m11 * m22 - m12 * m12;
  x_ground_[WI::kSpeed] += -m12 * impulse_n_m_s / det;
  x_ground_[WI::kPitchRate] += m11 * impulse_n_m_s / det;
  pose_ = ComputePose();
}

void Simulator::AddPitch(double delta_rad) {
  if (airborne_) throw std::logic_error("AddPitch: only on the ground");
  x_ground_[WI::kPitch] += delta_rad;
  pose_ = ComputePose();
}

Vec3<double> Simulator::Noise(double sigma) {
  if (sigma == 0) return Vec3<double>::Zero();  // no draws: noise-free runs stay fast
  return sigma * Vec3<double>(normal_(rng_), normal_(rng_), normal_(rng_));
}

OnboardInputs Simulator::Measure() {
  OnboardInputs in;
  in.ground_contact = !airborne_;
  const Vec3<double> w_B = pose_.w_B + gyro_bias_ + Noise(params_.sim.gyro_noise_rad_s);
  in.nav.p_W = pose_.com_W;
  in.nav.v_W = pose_.v_com_W;
  in.nav.q_WB = pose_.q_WB;
  in.nav.w_B = w_B;
  in.nav.battery_v = battery_v_;
  const Vec2<double> thrust = airborne_ ? Vec2<double>(x_air_.segment<2>(AI::kThrust)) : thrust_ground_;
  for (int i = 0; i < 2; ++i) in.nav.rotor_speed_rad_s[i] = dynamics::RotorSpeed(params_.aerial.rotor, thrust[i]);
  if (airborne_) {
    const Vec3<double> ypr = dynamics::YawPitchRollFromQuaternion(in.nav.q_WB);
    in.wheel.pitch_rad = ypr[1];
    in.wheel.pitch_rate_rad_s = w_B[1];
    in.wheel.yaw_rate_rad_s = w_B[2];
    in.wheel.servo_angle_rad = x_air_.segment<2>(AI::kTilt);
    in.wheel.servo_rate_rad_s = tilt_rate_rad_s_;
  } else {
    const double pitch = x_ground_[WI::kPitch];
    in.wheel.pitch_rad = pitch;
    // The gyro's pitch and yaw rates in the heading frame.
    in.wheel.pitch_rate_rad_s = w_B[1];
    in.wheel.yaw_rate_rad_s = w_B[2] * std::cos(pitch) - w_B[0] * std::sin(pitch);
    in.wheel.servo_angle_rad = x_ground_.segment<2>(WI::kServo);
    in.wheel.servo_rate_rad_s = dynamics::ServoRelativeSpeed(params_.wheel, x_ground_);
  }
  return in;
}

Simulator::Sample Simulator::MeasureSample() {
  Sample s;
  s.inputs = Measure();
  Vec3<double> f_B;
  if (airborne_) {
    f_B = dynamics::AerialSpecificForce_B(params_.aerial, x_air_);
  } else {
    f_B = pose_.R_WB.transpose() * ((pose_.v_com_W - last_v_W_) / dt_s_ + Vec3<double>(0, 0, robot::kGravity));
  }
  s.accel_B = f_B + accel_bias_ + Noise(params_.sim.accel_noise_mps2);
  return s;
}

dynamics::WheelInput<double> Simulator::WheelInputFor(const ActuatorCommand& cmd,
                                                     const dynamics::WheelState<double>& x) const {
  if (cmd.servo_mode == ServoMode::kSpeed) return cmd.servo_cmd;
  const double tau_s = params_.aerial.servo_time_constant_s;
  const double rate_max = params_.aerial.servo_rate_limit_rad_s;
  dynamics::WheelInput<double> u;
  for (int i = 0; i < 2; ++i) u[i] = std::clamp((cmd.servo_cmd[i] - x[WI::kServo + i]) / tau_s, -rate_max, rate_max);
  return u;
}

void Simulator::IntegrateGround(const ActuatorCommand& cmd, double dt) {
  dynamics::WheelEnvironment<double> env;
  env.slope_rad = contact_.slope_rad;
  env.thrust_n = thrust_ground_;
  auto flow = [&](const dynamics::WheelState<double>& x) {
    return dynamics::WheelDerivative(params_.wheel, x, WheelInputFor(cmd, x), env);
  };
  x_ground_ = dynamics::Rk4Step(x_ground_, dt, flow);
  x_ground_[WI::kYaw] = dynamics::WrapAngle(x_ground_[WI::kYaw]);  // keeps the trig on small angles
  // Rotor thrust lag, exact for a command held over the step.
  const double decay = std::exp(-dt / params_.aerial.rotor.time_constant_s);
  for (int i = 0; i < 2; ++i) {
    const double target = dynamics::SteadyThrust(params_.aerial.rotor, cmd.motor_cmd[i], battery_v_);
    thrust_ground_[i] = target + (thrust_ground_[i] - target) * decay;
  }
}

void Simulator::IntegrateAir(const ActuatorCommand& cmd, double dt) {
  dynamics::AerialInput<double> u;
  u.segment<2>(AI::kMotorCommand) = cmd.motor_cmd;
  u.segment<2>(AI::kTiltCommand) = cmd.servo_mode == ServoMode::kPosition
                                       ? cmd.servo_cmd
                                       : Vec2<double>(x_air_.segment<2>(AI::kTilt));
  // A new tilt command steps the servos' rates; their impulse on the body keeps the
  // angular momentum (aerial_model.h).
  x_air_ = dynamics::AerialStep(params_.aerial, x_air_, u, battery_v_, dt, &tilt_rate_rad_s_);
}

void Simulator::ToAir() {
  const Pose pose = ComputePose();
  const Vec3<double> p = pose.com_W;
  const Vec3<double> v = pose.v_com_W;
  const Vec3<double> w_B = pose.w_B;
  const Vec4<double> q = pose.q_WB;
  x_air_.setZero();
  x_air_.segment<3>(AI::kPosition) = p;
  x_air_.segment<3>(AI::kVelocity) = v;
  x_air_.segment<4>(AI::kQuaternion) = q;
  x_air_.segment<3>(AI::kRate) = w_B;
  x_air_.segment<2>(AI::kThrust) = thrust_ground_;
  for (int i = 0; i < 2; ++i) x_air_[AI::kTilt + i] = dynamics::WrapAngle(x_ground_[WI::kServo + i]);
  // The wheels' speeds relative to the body become the tilt rates the next air step's
  // servo law replaces (with the impulse that keeps the angular momentum).
  tilt_rate_rad_s_ = dynamics::ServoRelativeSpeed(params_.wheel, x_ground_);
  airborne_ = true;
  slipping_ = false;
}

SimEvent Simulator::ToGround(const WheelContact& contact) {
  const Vec4<double> q = x_air_.segment<4>(AI::kQuaternion);
  const Vec3<double> ypr = dynamics::YawPitchRollFromQuaternion(q);
  const Mat3<double> R = dynamics::RotationFromQuaternion<double>(q);
  const Vec3<double> w_W = R * Vec3<double>(x_air_.segment<3>(AI::kRate));
  const Vec3<double> axle = dynamics::CentreFromCom(params_.aerial, Vec3<double>(x_air_.segment<3>(AI::kPosition)), R);
  const Vec3<double> r_axle = -(R * dynamics::ComFromCentre_B(params_.aerial));  // the centre from the COM, in W
  const Vec3<double> v_axle = Vec3<double>(x_air_.segment<3>(AI::kVelocity)) + w_W.cross(r_axle);
  const double yaw = ypr[0];
  const double beta = contact.slope_rad;
  const Vec3<double> tangent(std::cos(beta) * std::cos(yaw), std::cos(beta) * std::sin(yaw), std::sin(beta));
  const Vec3<double> normal(-std::sin(beta) * std::cos(yaw), -std::sin(beta) * std::sin(yaw), std::cos(beta));
  touchdown_speed_mps_ = std::abs(v_axle.dot(normal));
  const double limit = params_.onboard.mode.max_touchdown_speed_mps;
  SimEvent event = SimEvent::kTouchDown;
  const bool was_crashed = crashed_;
  if (fell_) {
    const double height = fall_from_[2] - contact.ground_z_m;
    if (height < kEdgeBounceM && touchdown_speed_mps_ <= limit) {
      // Back on the same edge (a sampled envelope's facet): the fall goes on, not an event.
      fall_pending_ = true;
      event = SimEvent::kNone;
    } else {
      event_reason_ = Format("%s %.2f m off an edge at (%.2f, %.2f): touch-down %.2f m/s",
                             touchdown_speed_mps_ > limit ? "fell" : "dropped", height, fall_from_[0], fall_from_[1],
                             touchdown_speed_mps_);
    }
  } else {
    event_reason_ = Format("touch-down %.2f m/s at (%.2f, %.2f)", touchdown_speed_mps_, axle[0], axle[1]);
  }
  if (touchdown_speed_mps_ > limit) {
    Crash(event_reason_ + (fell_ ? "" : Format(", above control.mode.max_touchdown_speed_mps %.2f", limit)));
    if (!was_crashed) event = SimEvent::kCrash;
  }
  fell_ = false;
  // The wheel plant takes over the air state at the touch-down point.
  x_ground_.setZero();
  x_ground_[WI::kX] = axle[0];
  x_ground_[WI::kY] = axle[1];
  x_ground_[WI::kYaw] = yaw;
  x_ground_[WI::kPitch] = ypr[1];
  x_ground_.segment<2>(WI::kServo) = x_air_.segment<2>(AI::kTilt);
  x_ground_[WI::kSpeed] = v_axle.dot(tangent);
  x_ground_[WI::kYawRate] = w_W[2];
  x_ground_[WI::kPitchRate] = w_W.dot(Vec3<double>(-std::sin(yaw), std::cos(yaw), 0));
  thrust_ground_ = x_air_.segment<2>(AI::kThrust);
  contact_ = contact;
  axle_z_m_ = contact.axle_z_m;
  airborne_ = false;
  return event;
}

double Simulator::PlantPower(const ActuatorCommand& cmd) const {
  if (airborne_) return dynamics::AerialElectricalPower(params_.aerial, params_.power, x_air_);
  double p = dynamics::WheelElectricalPower(params_.wheel, params_.power, x_ground_, WheelInputFor(cmd, x_ground_));
  for (int i = 0; i < 2; ++i) p += dynamics::RotorElectricalPower(params_.aerial.rotor, thrust_ground_[i], 0.0);
  return p;
}

void Simulator::UpdateBattery(double power_w, double dt) {
  // The battery law the planner's state of charge uses too (dynamics/battery.h).
  battery_v_ = dynamics::TerminalVoltage(params_.battery, battery_charge_ah_, power_w);
  const double current = power_w / battery_v_;
  battery_charge_ah_ -= current * dt / 3600;
  row_.battery_a = current;
}

namespace {
// Bounds of the physical state: a hundred times the robot's speeds and rates.
constexpr double kMaxSpeed_mps = 100;
constexpr double kMaxBodyRate_rad_s = 200;
}  // namespace

std::string Simulator::Divergence() const {
  const bool finite = (airborne_ ? x_air_.allFinite() : x_ground_.allFinite()) && pose_.centre_W.allFinite() &&
                      pose_.v_com_W.allFinite() && pose_.w_B.allFinite() && pose_.q_WB.allFinite();
  if (!finite) return "diverged: the state is not finite";
  const double speed = pose_.v_com_W.norm(), rate = pose_.w_B.norm(), far = pose_.centre_W.cwiseAbs().maxCoeff();
  if (speed > kMaxSpeed_mps) return Format("diverged: speed %.3g m/s, above %.0f m/s", speed, kMaxSpeed_mps);
  if (rate > kMaxBodyRate_rad_s) return Format("diverged: body rate %.3g rad/s, above %.0f rad/s", rate, kMaxBodyRate_rad_s);
  if (far > formats::kMaxCoordinate_m) return Format("diverged: position %.3g m from the origin", far);
  return "";
}

void Simulator::Crash(const std::string& reason) {
  if (!crashed_) crash_reason_ = reason;
  crashed_ = true;
  event_reason_ = reason;
}

void Simulator::WheelImpulse(double new_speed) {
  const double l = params_.wheel.body_com_distance_m;
  const double ml = params_.wheel.body_mass_kg * l;
  const double m22 = params_.wheel.body_pitch_inertia_kg_m2 + ml * l;
  const double pitch = x_ground_[WI::kPitch] + params_.wheel.body_com_angle_rad;
  x_ground_[WI::kPitchRate] += ml * std::cos(pitch + contact_.slope_rad) * (x_ground_[WI::kSpeed] - new_speed) / m22;
  x_ground_[WI::kSpeed] = new_speed;
}

bool Simulator::StartFall(const Vec3<double>& from) {
  const bool continuing =
      fall_pending_ && (from.head<2>() - fall_from_.head<2>()).norm() <= 2 * params_.wheel.wheel_radius_m;
  fell_ = true;
  fall_pending_ = false;
  if (!continuing) fall_from_ = from;
  return !continuing;
}

SimEvent Simulator::StopAtFace(const dynamics::WheelState<double>& before, const WheelContact& c, double speed) {
  const double limit = params_.onboard.mode.max_touchdown_speed_mps;
  x_ground_[WI::kX] = before[WI::kX];
  x_ground_[WI::kY] = before[WI::kY];
  WheelImpulse(0.0);
  const bool new_contact = !in_contact_with_face_;
  in_contact_with_face_ = true;
  face_contact_xy_ = dynamics::Vec2<double>(x_ground_[WI::kX], x_ground_[WI::kY]);
  if (!new_contact) return SimEvent::kNone;
  const double step = c.face_top_m - contact_.ground_z_m;
  const std::string what = std::isfinite(step) ? Format("a %.2f m step", step) : std::string("a wall");
  if (std::abs(speed) > limit) {
    Crash(Format("hit %s at (%.2f, %.2f) at %.2f m/s, above control.mode.max_touchdown_speed_mps %.2f", what.c_str(),
                 c.face_xy[0], c.face_xy[1], std::abs(speed), limit));
    return SimEvent::kCrash;
  }
  event_reason_ = Format("blocked by %s at (%.2f, %.2f) at %.2f m/s", what.c_str(), c.face_xy[0], c.face_xy[1],
                         std::abs(speed));
  return SimEvent::kBlocked;
}

std::optional<SimEvent> Simulator::LeaveGround(const dynamics::WheelState<double>& before,
                                               const WheelContact& contact_before, const WheelContact& c, double h) {
  const double x = x_ground_[WI::kX], y = x_ground_[WI::kY];
  const double speed = x_ground_[WI::kSpeed];
  // No ground within reach below: the envelope fell away by more than the path travelled.
  const double travelled = 0.5 * (std::abs(before[WI::kSpeed]) + std::abs(speed)) * h;
  if (!c.ground || c.axle_z_m < axle_z_m_ - travelled - std::max(1e-4, terrain_.HeightTolerance())) {
    axle_z_m_ += travelled * std::sin(contact_before.slope_rad) * (speed >= 0 ? 1 : -1);
    ToAir();
    if (!StartFall(Vec3<double>(x, y, contact_before.ground_z_m))) return SimEvent::kNone;
    event_reason_ = Format("left the ground at (%.2f, %.2f) at %.2f m/s: no ground within reach", x, y, std::abs(speed));
    return SimEvent::kLeftGround;
  }
  // Normal force, with the path's curvature (an edge): the wheel leaves when it is <= 0.
  dynamics::WheelEnvironment<double> env;
  env.slope_rad = c.slope_rad;
  env.thrust_n = thrust_ground_;
  const double n_static = dynamics::WheelNormalForce(params_.wheel, x_ground_, env);
  if (!(n_static - params_.wheel.total_mass_kg * speed * speed * c.curvature_1pm <= 0)) return std::nullopt;
  contact_ = c;
  axle_z_m_ = c.axle_z_m;
  ToAir();
  if (n_static <= 0) return SimEvent::kLiftOff;  // the rotors lifted it
  if (!StartFall(Vec3<double>(x, y, c.ground_z_m))) return SimEvent::kNone;
  event_reason_ = Format("left the ground over an edge at (%.2f, %.2f) at %.2f m/s (v^2 / r > g cos %.0f deg)", x, y,
                         std::abs(speed), std::abs(c.slope_rad) * 180 / M_PI);
  return SimEvent::kLeftGround;
}

SimEvent Simulator::ResolveContact(const dynamics::WheelState<double>& before, const WheelContact& contact_before,
                                   double h) {
  const double limit = params_.onboard.mode.max_touchdown_speed_mps;
  const double x = x_ground_[WI::kX], y = x_ground_[WI::kY];
  const double speed = x_ground_[WI::kSpeed];
  const WheelContact c = GroundContact(axle_z_m_);

  // A face the wheel cannot climb, in the direction of travel: it stops against it.
  if ((c.blocked_ahead && speed > 0) || (c.blocked_behind && speed < 0)) return StopAtFace(before, c, speed);
  if (in_contact_with_face_ && (dynamics::Vec2<double>(x, y) - face_contact_xy_).norm() > kFaceReleaseM) {
    in_contact_with_face_ = false;
  }
  if (const std::optional<SimEvent> left = LeaveGround(before, contact_before, c, h)) return *left;

  if (fall_pending_ && (dynamics::Vec2<double>(x, y) - fall_from_.head<2>()).norm() > 2 * params_.wheel.wheel_radius_m) {
    fall_pending_ = false;
  }

  // The path turning into the ground (a step's edge, the foot of a ramp): an impact.
  const double turn = c.slope_rad - contact_before.slope_rad;
  contact_ = c;
  axle_z_m_ = c.axle_z_m;
  if (speed * turn > 0) {
    const double normal_speed = std::abs(speed * std::sin(turn));
    WheelImpulse(speed * std::cos(turn));
    if (normal_speed > limit) {
      Crash(Format("hit the ground at (%.2f, %.2f): %.2f m/s normal to the path (it turned %.0f deg), above "
                   "control.mode.max_touchdown_speed_mps %.2f",
                   x, y, normal_speed, std::abs(turn) * 180 / M_PI, limit));
      return SimEvent::kCrash;
    }
  }

  if (std::abs(x_ground_[WI::kPitch]) > M_PI / 2 && !crashed_) {
    Crash(Format("fell over: pitch %.0f deg at (%.2f, %.2f)", x_ground_[WI::kPitch] * 180 / M_PI, x, y));
    return SimEvent::kCrash;
  }
  return SimEvent::kNone;
}

SimEvent Simulator::CheckGroundForces(const ActuatorCommand& cmd, double t_end_s) {
  dynamics::WheelEnvironment<double> env;
  env.slope_rad = contact_.slope_rad;
  env.thrust_n = thrust_ground_;
  const auto& p = params_.wheel;
  ground_forces_ = dynamics::GroundForces(p, x_ground_, WheelInputFor(cmd, x_ground_), env);
  // Over an edge the path curves: the centripetal force comes off the normal force.
  const double speed = x_ground_[WI::kSpeed];
  for (int i = 0; i < 2; ++i) ground_forces_.normal_n[i] -= 0.5 * p.total_mass_kg * speed * speed * contact_.curvature_1pm;
  const Vec2<double> mu_needed = dynamics::FrictionNeeded(ground_forces_);
  const double mu = params_.wheel_friction_coefficient;
  const double x = x_ground_[WI::kX], y = x_ground_[WI::kY];
  const Vec2<double>& n = ground_forces_.normal_n;
  // With the rotors lifting (a take-off spinning up, or the air or landing controller flying
  // the robot while it stands on the ground, thrust near its weight), a wheel that lifts is
  // the lift-off beginning (one wheel first under differential thrust): the lift-off by the
  // rotors. So is a wheel that the rotors' thrust alone unloads (its normal force positive
  // without its half of the thrust's normal part), e.g. just after a touchdown in wheel mode
  // while the rotors spin down.
  const Mode mode = onboard_.mode();
  const bool rotors_fly = mode == Mode::kTakeoff || mode == Mode::kAir || mode == Mode::kLanding;
  const double thrust_normal_n = dynamics::ThrustOnSurface(x_ground_, env)[1];
  const bool rotors_lift = rotors_fly && thrust_normal_n > 0;
  for (int i = 0; i < 2; ++i) {
    if (n[i] > 0) continue;
    if (rotors_lift || (thrust_normal_n > 0 && n[i] + 0.5 * thrust_normal_n > 0)) {
      ToAir();
      return SimEvent::kLiftOff;
    }
    if (contact_.curvature_1pm > 0) {  // over an edge: the free-body phase, as when v^2 / r > g cos(beta)
      ToAir();
      if (!StartFall(Vec3<double>(x, y, contact_.ground_z_m))) return SimEvent::kNone;
      event_reason_ = Format("left the ground over an edge at (%.2f, %.2f) at %.2f m/s: wheel %d's normal force would "
                             "be %.1f N", x, y, std::abs(speed), i + 1, n[i]);
      return SimEvent::kLeftGround;
    }
    Crash(Format("wheel %d lifted at %.3f s at (%.2f, %.2f): its normal force would be %.1f N, a ground that pulls "
                 "(the wheel model has no hop)",
                 i + 1, t_end_s, x, y, n[i]));
    contact_failed_ = true;
    return SimEvent::kWheelLifted;
  }
  // Against a face the face's push carries the wheel, which GroundForces does not see.
  const bool slipping = !in_contact_with_face_ && std::max(mu_needed[0], mu_needed[1]) > mu;
  const bool new_slip = slipping && !slipping_;
  slipping_ = slipping;
  if (!new_slip) return SimEvent::kNone;
  const int i = mu_needed[0] >= mu_needed[1] ? 0 : 1;
  event_reason_ = Format("wheel %d slipped at %.3f s at (%.2f, %.2f): it needs %.1f N of friction on %.1f N of normal "
                         "force, mu %.3f, above wheels.friction_coefficient %.3f",
                         i + 1, t_end_s, x, y, std::hypot(ground_forces_.traction_n[i], ground_forces_.lateral_n[i]),
                         n[i], mu_needed[i], mu);
  return SimEvent::kWheelSlipped;
}

namespace {
// The log row's sensor and command columns: the readings as sampled with the IMU
// (gyro, accelerometer, voltage, servo angle and speed: what the controllers used), the
// navigation estimate the controllers used, and their command.
void RecordReadings(const OnboardInputs& measured, const Vec3<double>& accel_B, const NavigationEstimate& nav_used,
                    const ActuatorCommand& cmd, LogRow* row) {
  row->gyro_B = measured.nav.w_B;
  row->accel_B = accel_B;
  row->battery_v = measured.nav.battery_v;
  row->q_WB = nav_used.q_WB;
  row->p_W = nav_used.p_W;
  row->v_W = nav_used.v_W;
  row->motor_cmd = cmd.motor_cmd;
  row->servo_cmd_rad = cmd.servo_mode == ServoMode::kPosition ? cmd.servo_cmd : Vec2<double>::Zero();
  row->wheel_cmd_rad_s = cmd.servo_mode == ServoMode::kSpeed ? cmd.servo_cmd : Vec2<double>::Zero();
  row->servo_rad = measured.wheel.servo_angle_rad;
  row->servo_rate_rad_s = measured.wheel.servo_rate_rad_s;
}
}  // namespace

SimEvent Simulator::Step(const Reference& ref) {
  if (contact_failed_) {  // the run ended where the ground could not hold the wheels
    t_s_ += dt_s_;
    event_reason_.clear();
    return SimEvent::kNone;
  }
  // Measurements, delayed through the ring buffer.
  delay_line_[delay_head_] = MeasureSample();
  delay_head_ = (delay_head_ + 1) % delay_line_.size();
  const Sample& measured = delay_line_[delay_head_];
  // The contact switch is not delayed.
  OnboardInputs inputs = measured.inputs;
  inputs.ground_contact = !airborne_;
  if (estimator_) Estimate(measured, &inputs);
  ++step_count_;
  navigation_ = inputs.nav;
  const ActuatorCommand cmd = onboard_.Update(ref, inputs);

  SimEvent event = SimEvent::kNone;
  event_reason_.clear();
  std::string reason;
  // One event a step: a crash wins over the others, otherwise the last one.
  auto note = [&](SimEvent e) {
    if (e == SimEvent::kNone || IsCrash(event)) return;
    event = e;
    reason = event_reason_;
  };
  const int substeps = params_.sim.substeps;
  const double h = dt_s_ / substeps;
  for (int k = 0; k < substeps; ++k) {
    if (airborne_) {
      IntegrateAir(cmd, h);
      if (x_air_[AI::kVelocity + 2] <= 0) {
        const Vec3<double> c = AirCentre_W();
        const Mat3<double> R = dynamics::RotationFromQuaternion<double>(x_air_.segment<4>(AI::kQuaternion));
        const WheelContact wc = FindWheelContact(terrain_, c[0], c[1], std::atan2(R(1, 0), R(0, 0)), c[2],
                                                 params_.wheel.wheel_radius_m, /*faces=*/false);
        if (wc.ground && c[2] <= wc.axle_z_m) note(ToGround(wc));
      }
    } else {
      const dynamics::WheelState<double> before = x_ground_;
      const WheelContact contact_before = contact_;
      IntegrateGround(cmd, h);
      note(ResolveContact(before, contact_before, h));
      if (!airborne_ && !crashed_) note(CheckGroundForces(cmd, t_s_ + (k + 1) * h));
      if (contact_failed_) break;
    }
  }
  event_reason_ = reason;
  t_s_ += dt_s_;
  last_v_W_ = pose_.v_com_W;
  pose_ = ComputePose();
  const std::string diverged = Divergence();
  if (!diverged.empty()) {
    diverged_ = true;
    Crash(Format("%s at t = %.3f s (control rate %.0f Hz, %d substeps)", diverged.c_str(), t_s_, 1 / dt_s_, substeps));
    event = SimEvent::kCrash;
  }

  const double power = PlantPower(cmd);
  const Mode mode = onboard_.mode();
  if (diverged.empty()) {  // the energy figures stay those of the physical part of the run
    UpdateBattery(power, dt_s_);
    totals_[static_cast<int>(mode)].time_s += dt_s_;
    totals_[static_cast<int>(mode)].energy_j += power * dt_s_;
  }

  // The log row: what the robot's own logger would record.
  row_.t_s = t_s_;
  row_.mode = mode;
  RecordReadings(measured.inputs, measured.accel_B, inputs.nav, cmd, &row_);
  row_.thrust_n = airborne_ ? Vec2<double>(x_air_.segment<2>(AI::kThrust)) : thrust_ground_;
  row_.power_w = power;
  return event;
}

std::string UndefinedTrackingReason(const Simulator& sim, bool figures_finite) {
  if (sim.diverged()) {
    const std::string& crash = sim.crash_reason();  // the first crash's, a divergence's when it came first
    return crash.rfind("diverged", 0) == 0 ? "the run " + crash : "the run diverged after it crashed: " + crash;
  }
  if (!figures_finite) return "a tracking error is not finite";
  return "";
}

std::string EventText(SimEvent event, const Simulator& sim) {
  switch (event) {
    case SimEvent::kNone:
      return "";
    case SimEvent::kLiftOff:
      return "lift-off";
    case SimEvent::kTouchDown:
      // A flight's landing with its touch-down speed; a drop off an edge with its reason.
      if (sim.event_reason().rfind("touch-down", 0) == 0) {
        return Format("touch-down %.2f m/s", sim.touchdown_speed_mps());
      }
      return sim.event_reason();
    case SimEvent::kCrash:
    case SimEvent::kWheelLifted:
      return "crash: " + sim.event_reason();
    case SimEvent::kLeftGround:
    case SimEvent::kBlocked:
    case SimEvent::kWheelSlipped:
      return sim.event_reason();
  }
  return "";
}

std::string CsvLogHeader() {
  return "t_s,mode,gyro_x_rad_s,gyro_y_rad_s,gyro_z_rad_s,accel_x_mps2,accel_y_mps2,accel_z_mps2,"
         "q_w,q_x,q_y,q_z,x_m,y_m,z_m,vx_mps,vy_mps,vz_mps,motor1_cmd,motor2_cmd,thrust1_n,thrust2_n,"
         "servo1_cmd_rad,servo2_cmd_rad,servo1_rad,servo2_rad,servo1_rate_rad_s,servo2_rate_rad_s,"
         "wheel1_cmd_rad_s,wheel2_cmd_rad_s,battery_v,battery_a,power_w";
}

struct CsvLogWriter::Impl {
  explicit Impl(const std::string& p) : path(p), file(p) {}
  // Hands the formatted rows to the file once they fill a buffer.
  void Drain(std::size_t at_least) {
    if (static_cast<std::size_t>(text.tellp()) < at_least) return;
    file.Write(text.str());
    text.str("");
  }
  std::string path;
  formats::OutputFile file;
  std::ostringstream text;
  std::optional<double> last_t_s;  // the time of the row written last
};

CsvLogWriter::CsvLogWriter(const std::string& path) : impl_(std::make_unique<Impl>(path)) {
  impl_->text << CsvLogHeader() << "\n";
  impl_->text.precision(9);
}

CsvLogWriter::~CsvLogWriter() = default;

void CsvLogWriter::Commit() {
  impl_->Drain(0);
  impl_->file.Commit();
}

void CsvLogWriter::Write(const LogRow& r) {
  // The flight-log reader refuses a time that does not increase: so does the writer, where
  // the row comes from.
  if (impl_->last_t_s && !(r.t_s > *impl_->last_t_s)) {
    throw std::runtime_error(Format("%s: a row at t_s %.9g after one at %.9g (a log's time must increase; after a "
                                    "crash the run has ended)", impl_->path.c_str(), r.t_s, *impl_->last_t_s));
  }
  impl_->last_t_s = r.t_s;
  impl_->Drain(1 << 16);
  auto& o = impl_->text;
  o << r.t_s << ',' << formats::ToString(r.mode);
  auto put = [&o](const auto& v) {
    for (int i = 0; i < v.size(); ++i) o << ',' << v[i];
  };
  put(r.gyro_B);
  put(r.accel_B);
  put(r.q_WB);
  put(r.p_W);
  put(r.v_W);
  put(r.motor_cmd);
  put(r.thrust_n);
  put(r.servo_cmd_rad);
  put(r.servo_rad);
  put(r.servo_rate_rad_s);
  put(r.wheel_cmd_rad_s);
  o << ',' << r.battery_v << ',' << r.battery_a << ',' << r.power_w << '\n';
}

}  // namespace capsule::control
