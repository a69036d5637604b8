#include "capsule/formats/setpoint_clock.h"

#include <algorithm>
#include <stdexcept>

#include "capsule/formats/enum_names.h"

namespace capsule::formats {
namespace {

constexpr EnumNames<ClockGate, 3> kClockGateNames{
    {{ClockGate::kNone, "none"}, {ClockGate::kLiftOff, "lift off"}, {ClockGate::kTouchDown, "touch down"}}};

ClockGate GateAt(const std::vector<Setpoint>& sp, size_t i) {
  if (i > 0 && sp[i - 1].mode == Mode::kTransition && sp[i].mode == Mode::kTakeoff) return ClockGate::kLiftOff;
  if (i + 1 < sp.size() && sp[i].mode == Mode::kLanding && sp[i + 1].mode == Mode::kWheel) return ClockGate::kTouchDown;
  return ClockGate::kNone;
}

bool Reached(ClockGate gate, Mode reported) {
  switch (gate) {
    case ClockGate::kNone: return true;
    case ClockGate::kLiftOff: return reported == Mode::kAir;
    case ClockGate::kTouchDown: return reported == Mode::kWheel;
  }
  return true;
}

}  // namespace

const char* ToString(ClockGate gate) { return NameOf(kClockGateNames, gate, "unknown"); }

SetpointClock::SetpointClock(const std::vector<Setpoint>& setpoints, double start_s) : t_s_(start_s) {
  if (setpoints.empty()) throw std::invalid_argument("setpoint clock: no setpoints");
  times_s_.reserve(setpoints.size());
  gates_.reserve(setpoints.size());
  for (size_t i = 0; i < setpoints.size(); ++i) {
    times_s_.push_back(setpoints[i].t_s);
    gates_.push_back(GateAt(setpoints, i));
  }
}

size_t SetpointClock::IndexAt(double t_s) const {
  const auto it = std::upper_bound(times_s_.begin(), times_s_.end(), t_s);
  return it == times_s_.begin() ? 0 : static_cast<size_t>(it - times_s_.begin()) - 1;
}

bool SetpointClock::Advance(double dt_s, Mode reported) {
  const ClockGate gate = gates_[index()];
  if (!Reached(gate, reported)) {
    holding_ = gate;
    current_wait_s_ += dt_s;
    waited_s_ += dt_s;
    return false;
  }
  holding_ = ClockGate::kNone;
  current_wait_s_ = 0;
  // A long step (a late caller) must not carry the clock past a gate it has not held
  // at: it ends at the gate's setpoint, where the next step holds.
  const double t_next_s = std::min(t_s_ + dt_s, times_s_.back());
  const size_t last = IndexAt(t_next_s);
  for (size_t g = index() + 1; g < last; ++g) {
    if (!Reached(gates_[g], reported)) {
      t_s_ = times_s_[g];
      return true;
    }
  }
  t_s_ = t_next_s;
  return true;
}

}  // namespace capsule::formats
