// A scalar PID with a clamped integral (anti-windup) and the derivative taken from a
// measured rate where one exists (no derivative kick on setpoint steps).
//
//   u = kp e + ki I + kd e_dot,   I = clamp(I + e dt, -I_max, I_max)
#pragma once

#include <algorithm>
#include <limits>

namespace capsule::control {

struct PidGains {
  double kp = 0, ki = 0, kd = 0;
  double integral_limit = std::numeric_limits<double>::infinity();  // on I (not on ki I)
};

class Pid {
 public:
  explicit Pid(const PidGains& gains) : gains_(gains) {}

  // One step with error e and its rate e_dot (from the measurement), period dt.
  double Update(double error, double error_rate, double dt) {
    integral_ = std::clamp(integral_ + error * dt, -gains_.integral_limit, gains_.integral_limit);
    return gains_.kp * error + gains_.ki * integral_ + gains_.kd * error_rate;
  }

  void Reset(double integral = 0) { integral_ = integral; }
  double integral() const { return integral_; }

 private:
  PidGains gains_;
  double integral_ = 0;
};

}  // namespace capsule::control
