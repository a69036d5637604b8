#include "capsule/sysid/robot_fit.h"

#include "capsule/sysid/excitation.h"

#include <cmath>
#include <stdexcept>

#include "capsule/robot/robot_file.h"

namespace capsule::sysid {

namespace {

// Runs the three fits into r: the aerial one on the whole log, which detects its phases
// there and excludes what is outside the window (the ground before it sets the ground
// level); the wheel and servo fits on the window's samples. Returns the aerial fit's
// error for a log it cannot read ("" otherwise).
std::string RunFits(const LogSeries& log, const robot::Robot& prior, const RobotFitOptions& options,
                    RobotFitResult* r) {
  std::string aerial_error;
  try {
    r->aerial = FitAerial(log, prior, options.aerial);
    r->aerial_ran = r->aerial.status != FitStatus::kNotEnoughData;
  } catch (const std::invalid_argument& e) {
    aerial_error = e.what();
    r->aerial.summary = e.what();
  }
  const PhaseOptions& window = options.aerial.phases;
  const bool windowed = std::isfinite(window.window_begin_s) || std::isfinite(window.window_end_s);
  const LogSeries cropped = windowed ? CropLog(log, window.window_begin_s, window.window_end_s) : LogSeries{};
  const LogSeries& part = windowed ? cropped : log;
  try {
    r->wheel = FitWheel(part, prior, options.wheel);
    r->wheel_ran = r->wheel.status != FitStatus::kNotEnoughData;
  } catch (const std::invalid_argument& e) {
    r->wheel.summary = e.what();
  }
  r->servo = FitServo(part, prior, options.servo);
  r->servo_ran = r->servo.status != FitStatus::kNotEnoughData;
  return aerial_error;
}

// Adds the wheel fit's parameters to r->parameters and r->fitted: a key of its own as
// it is; a key the aerial fit has too, when identifiable, replaces an unidentifiable
// aerial estimate or joins an identifiable one in their inverse-variance mean.
void MergeWheelParameters(RobotFitResult* r) {
  for (const auto& w : r->wheel.parameters) {
    SourcedParameter* same = nullptr;
    for (auto& s : r->parameters) {
      if (s.parameter.key == w.key) same = &s;
    }
    if (same == nullptr) {
      r->parameters.push_back({w, "wheel"});
      if (w.identifiable) robot::SetParameter(r->fitted, w.key, w.estimate);
      continue;
    }
    FitParameter& a = same->parameter;
    if (!w.identifiable) continue;
    if (!a.identifiable) {
      a = w;
      same->source = "wheel";
    } else {
      const double wa = 1.0 / (a.sigma * a.sigma), ww = 1.0 / (w.sigma * w.sigma);
      a.estimate = (wa * a.estimate + ww * w.estimate) / (wa + ww);
      a.sigma = 1.0 / std::sqrt(wa + ww);
      same->source = "air+wheel";
    }
    robot::SetParameter(r->fitted, a.key, a.estimate);
  }
}

}  // namespace

RobotFitResult FitRobot(const LogSeries& log, const robot::Robot& prior, const RobotFitOptions& options) {
  RobotFitResult r;
  r.fitted = prior;
  const std::string aerial_error = RunFits(log, prior, options, &r);
  r.summary = "aerial: " + r.aerial.summary + "\nwheel: " + r.wheel.summary + "\nservo: " + r.servo.summary;
  if (!r.aerial_ran && !r.wheel_ran && !r.servo_ran) {
    // A log the aerial model cannot read at all is bad input, not a short log.
    if (!aerial_error.empty()) throw std::invalid_argument(aerial_error + " (wheel fit: " + r.wheel.summary + ")");
    r.status = FitStatus::kNotEnoughData;
    return r;
  }
  bool converged = true;
  if (r.aerial_ran) {
    converged = converged && r.aerial.status == FitStatus::kConverged;
    r.fitted = r.aerial.fitted;
    for (const auto& p : r.aerial.parameters) r.parameters.push_back({p, "air"});
  }
  if (r.wheel_ran) {
    converged = converged && r.wheel.status == FitStatus::kConverged;
    MergeWheelParameters(&r);
  }
  if (r.servo_ran) {
    r.parameters.push_back({r.servo.time_constant, "servo"});
    if (r.servo.time_constant.identifiable) {
      robot::SetParameter(r.fitted, r.servo.time_constant.key, r.servo.time_constant.estimate);
    }
  }
  // Each parameter the log does not identify: the part of capsule excite's flight that
  // would (excitation.h).
  for (SourcedParameter& sp : r.parameters) {
    FitParameter& p = sp.parameter;
    const std::string part = p.identifiable ? "" : ExcitingPart(p.key);
    if (!part.empty()) p.reason += (p.reason.empty() ? "" : "; ") + part + " would identify it";
  }
  r.status = converged ? FitStatus::kConverged : FitStatus::kNotConverged;
  if (r.aerial_ran && r.aerial.status == FitStatus::kFailed) {
    r.status = FitStatus::kFailed;
    r.failure = "aerial fit: " + r.aerial.failure;
    return r;
  }
  // What is written must pass the robot file's checks, the combination included.
  try {
    robot::Validate(r.fitted, "the fitted robot file");
  } catch (const robot::RobotFileError& e) {
    r.status = FitStatus::kFailed;
    r.failure = e.what();
  }
  return r;
}

}  // namespace capsule::sysid
