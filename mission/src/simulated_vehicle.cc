#include "capsule/mission/simulated_vehicle.h"

#include <algorithm>
#include <cmath>

namespace capsule::mission {
namespace {

namespace fb = capsule::firmware_bridge;
using V3 = control::Vec3<double>;

constexpr double kMinPeriodS = 0.005, kMaxPeriodS = 0.1, kDefaultPeriodS = 0.02;

}  // namespace

formats::Setpoint FollowerSetpointOf(const formats::Setpoint& s) {
  formats::Setpoint c;
  c.t_s = s.t_s;
  c.mode = s.mode;
  c.p_WA = s.p_WA;
  // Wheel messages carry no velocity: the forward speed along the heading.
  c.v_W = formats::OnWheels(s.mode) ? V3(s.forward_speed_mps * V3(std::cos(s.yaw_rad), std::sin(s.yaw_rad), 0)) : s.v_W;
  c.yaw_rad = s.yaw_rad;
  c.forward_speed_mps = s.forward_speed_mps;
  c.yaw_rate_rad_s = s.yaw_rate_rad_s;
  c.q_WB = s.mode == formats::Mode::kTransition
               ? control::Vec4<double>(std::cos(s.yaw_rad / 2), 0, 0, std::sin(s.yaw_rad / 2))
               : s.q_WB;
  c.thrust_n = s.thrust_n;
  c.w_WB_B = s.w_WB_B;
  return c;
}

std::vector<formats::Setpoint> StreamPrediction(const formats::Setpoint& now,
                                                          const std::optional<formats::Setpoint>& before,
                                                          double horizon_s, const std::deque<formats::Setpoint>& received) {
  double h = kDefaultPeriodS;
  bool rates = false;
  if (before && before->mode == now.mode && now.t_s > before->t_s) {
    h = std::clamp(now.t_s - before->t_s, kMinPeriodS, kMaxPeriodS);
    rates = true;
  }
  std::vector<formats::Setpoint> out;
  // Wheel: the setpoints of this run received before, at their times before now (the
  // follower takes the slope from the setpoints' heights).
  if (formats::OnWheels(now.mode)) {
    size_t first = received.size();
    double t_later = now.t_s;
    while (first > 0 && received[first - 1].mode == now.mode && received[first - 1].t_s < t_later) {
      t_later = received[--first].t_s;
    }
    for (size_t i = first; i < received.size(); ++i) {
      formats::Setpoint past = FollowerSetpointOf(received[i]);
      past.t_s = received[i].t_s - now.t_s;
      out.push_back(past);
    }
  }
  formats::Setpoint item = FollowerSetpointOf(now);
  item.t_s = 0;
  out.push_back(item);
  const V3 accel = rates ? V3((now.v_W - before->v_W) / h) : V3::Zero();
  const V3 p0 = item.p_WA, v0 = item.v_W;
  const int steps = static_cast<int>(std::ceil(horizon_s / h - 1e-9));
  for (int k = 1; k <= steps; ++k) {
    const formats::Setpoint last = out.back();
    const double t = k * h;
    item.t_s = t;
    if (formats::OnWheels(now.mode)) {
      item.p_WA = last.p_WA + last.forward_speed_mps * h *
                                              V3(std::cos(last.yaw_rad), std::sin(last.yaw_rad), 0);
      item.yaw_rad = now.yaw_rad + now.yaw_rate_rad_s * t;
      item.forward_speed_mps = now.forward_speed_mps + now.forward_accel_mps2 * t;
      item.v_W = item.forward_speed_mps * V3(std::cos(item.yaw_rad), std::sin(item.yaw_rad), 0);
    } else {
      item.v_W = v0 + accel * t;
      item.p_WA = p0 + v0 * t + 0.5 * accel * t * t;
    }
    out.push_back(item);
  }
  return out;
}

SimulatedVehicle::SimulatedVehicle(const robot::Robot& robot, const control::Terrain& terrain,
                                   const fb::Vec3& p0_WA, double yaw0_rad, unsigned seed)
    : robot_(robot),
      sim_(robot, terrain,
           [&] {
             control::InitialState init;
             init.mode = formats::Mode::kWheel;
             init.p_WA = p0_WA;
             init.yaw_rad = yaw0_rad;
             return init;
           }(),
           seed) {
  hold_ = sim_.ComPosition_W();
}

control::FollowerState SimulatedVehicle::FollowerStateNow() const {
  control::FollowerState st;
  st.onboard_mode = sim_.mode();
  st.centre_W = sim_.EstimatedCentre_W();  // what the onboard knows, not the truth
  st.yaw_rad = dynamics::YawPitchRollFromQuaternion(sim_.navigation().q_WB)[0];
  return st;
}

void SimulatedVehicle::EndSequence(fb::SequenceStatus status, const std::string& message) {
  sequence_.reset();
  flight_ = {status, message};
  mode_ = formats::Mode::kHold;
  hold_ = sim_.ComPosition_W();
  current_.reset();
  previous_.reset();
  received_.clear();
  stream_.reset();
}

control::Reference SimulatedVehicle::Reference() {
  const double dt = sim_.dt_s();
  if (sequence_) {
    const control::FollowerOutput out = sequence_->Update(dt, FollowerStateNow());
    if (!out.clock_running) sequence_wait_s_ += dt;
    if (out.finished) sequence_after_end_s_ += dt;
    control::Reference ref = out.reference;
    if (sequence_wait_s_ > kMaxModeWaitS) {
      EndSequence(fb::SequenceStatus::kFailed, "the onboard did not lift off or touch down within 30 s, holding");
    } else if (out.finished && sequence_after_end_s_ >= sequence_last_interval_s_) {
      // The last setpoint held for one interval, like every other, then the hold.
      EndSequence(fb::SequenceStatus::kFlown, "");
    } else {
      return ref;
    }
  }
  if (stream_ && mode_ != formats::Mode::kHold) return stream_->Update(dt, FollowerStateNow()).reference;
  control::Reference ref;
  switch (mode_) {
    case formats::Mode::kWheel:
    case formats::Mode::kLanding:
      ref.locomotion = control::Locomotion::kWheel;
      break;
    case formats::Mode::kTransition:
    case formats::Mode::kTakeoff:  // not a vehicle mode (fb::VehicleModeFor): as air
    case formats::Mode::kAir:
      ref.locomotion = control::Locomotion::kAir;
      ref.air.p_W = sim_.airborne() ? hold_ : V3(hold_[0], hold_[1], hold_[2] + kClimbM);
      break;
    case formats::Mode::kHold:
      ref.locomotion = sim_.airborne() ? control::Locomotion::kAir : control::Locomotion::kWheel;
      ref.air.p_W = hold_;
      break;
  }
  return ref;
}

void SimulatedVehicle::Step(double dt_s) {
  pending_s_ += dt_s;
  // A little slack so that rounding in the sum does not put a step off.
  while (pending_s_ >= sim_.dt_s() * (1 - 1e-6) && !sim_.crashed()) {
    sim_.Step(Reference());
    if (log_) log_(sim_.last_row());
    pending_s_ -= sim_.dt_s();
  }
}

void SimulatedVehicle::Track(const formats::Setpoint& s) {
  if (sequence_) EndSequence(fb::SequenceStatus::kIdle, "");
  if (mode_ == formats::Mode::kHold) return;
  // A setpoint comes as two or three messages with one time stamp: the one before is
  // the last setpoint of an earlier time stamp.
  if (current_ && s.t_s > current_->t_s) {
    previous_ = current_;
    Remember(*current_);
  }
  current_ = s;
  // The commanded mode says what the setpoint is for (the endpoint labels it with the
  // onboard's mode, which follows the command only after braking or spinning up).
  current_->mode = mode_;  // wheel, transition, air or landing
  stream_.emplace(robot_, StreamPrediction(*current_, previous_, kPredictionS, received_));
}

void SimulatedVehicle::Remember(const formats::Setpoint& s) {
  received_.push_back(s);
  while (received_.size() > kMaxReceived) received_.pop_front();
  // Keep the last kReceivedArcM of travel (and the setpoint just beyond it).
  double arc = 0;
  for (size_t i = received_.size() - 1; i > 0; --i) {
    arc += std::hypot(received_[i].p_WA[0] - received_[i - 1].p_WA[0], received_[i].p_WA[1] - received_[i - 1].p_WA[1]);
    if (arc > kReceivedArcM) {
      received_.erase(received_.begin(), received_.begin() + static_cast<std::ptrdiff_t>(i - 1));
      break;
    }
  }
}

bool SimulatedVehicle::SetMode(formats::Mode mode) {
  if (sim_.crashed()) return false;
  if (sequence_) EndSequence(fb::SequenceStatus::kIdle, "");
  mode_ = mode;
  hold_ = sim_.ComPosition_W();
  current_.reset();
  previous_.reset();
  received_.clear();
  stream_.reset();
  return true;
}

bool SimulatedVehicle::FlySequence(const fb::SetpointSequence& sequence) {
  if (sim_.crashed() || sequence.items.empty()) return false;
  std::vector<formats::Setpoint> items;
  items.reserve(sequence.items.size());
  for (const formats::Setpoint& s : sequence.items) items.push_back(FollowerSetpointOf(s));
  const size_t n = items.size();
  SetMode(fb::VehicleModeFor(sequence.items.front().mode));
  sequence_.emplace(robot_, std::move(items));
  sequence_wait_s_ = 0;
  sequence_after_end_s_ = 0;
  sequence_last_interval_s_ = n > 1 ? sequence.items[n - 1].t_s - sequence.items[n - 2].t_s : 0.0;
  flight_ = {fb::SequenceStatus::kFlying, ""};
  return true;
}

fb::VehicleState SimulatedVehicle::State() const {
  fb::VehicleState st;
  // The onboard's mode; its take-off (spin-up) is still on the wheels: transition.
  st.mode = sim_.mode() == formats::Mode::kTakeoff ? formats::Mode::kTransition : sim_.mode();
  // Hold is a reference, not an onboard mode: report what was asked.
  if (mode_ == formats::Mode::kHold && !sequence_) st.mode = formats::Mode::kHold;
  const auto p = sim_.CentrePosition_W(), v = sim_.ComVelocity_W(), w = sim_.BodyRate_B();
  const auto q = sim_.Attitude_WB();
  st.p_WA = p;
  st.v_WB_W = v;
  st.q_WB = q;
  st.w_WB_B = w;
  st.airborne = sim_.airborne();
  return st;
}

}  // namespace capsule::mission
