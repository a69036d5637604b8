#include "capsule/sysid/px4_log_series.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

namespace capsule::sysid {
namespace {

// C = diag(1, -1, -1): NED -> north-west-up and FRD -> FLU (see the header).
constexpr double kFrameSign[3] = {1.0, -1.0, -1.0};

double Seconds(const Ulog& log, std::uint64_t t_us) {
  return (static_cast<double>(t_us) - static_cast<double>(log.start_time_us())) * 1e-6;
}

// Sample times of a topic from `time_field` (if present) or its timestamps.
std::vector<double> SampleTimes(const Ulog& log, const UlogTopic& t, const char* time_field) {
  std::vector<double> times(t.count());
  const UlogField* f = time_field != nullptr ? t.FindField(time_field) : nullptr;
  for (std::size_t i = 0; i < t.count(); ++i) {
    std::uint64_t us = t.timestamps_us()[i];
    if (f != nullptr) {
      const double v = t.Value(i, *f);
      if (v > 0.0) us = static_cast<std::uint64_t>(v);
    }
    times[i] = Seconds(log, us);
  }
  return times;
}

// Builds a series from rows that pass `keep`, values converted by `value(i, k)`.
template <typename Keep, typename Value>
TimeSeries Build(const std::vector<double>& times, std::size_t dims, Keep keep, Value value) {
  std::vector<std::size_t> rows;
  for (std::size_t i = 0; i < times.size(); ++i) {
    if (keep(i)) rows.push_back(i);
  }
  // Sample times must not go backwards (relative timestamps can reorder two samples).
  std::vector<std::size_t> kept;
  for (std::size_t i : rows) {
    if (kept.empty() || times[i] >= times[kept.back()]) kept.push_back(i);
  }
  TimeSeries s;
  s.t_s.reserve(kept.size());
  s.values.resize(static_cast<Eigen::Index>(kept.size()), static_cast<Eigen::Index>(dims));
  for (std::size_t r = 0; r < kept.size(); ++r) {
    s.t_s.push_back(times[kept[r]]);
    for (std::size_t k = 0; k < dims; ++k) {
      s.values(static_cast<Eigen::Index>(r), static_cast<Eigen::Index>(k)) = value(kept[r], k);
    }
  }
  return s;
}

std::vector<const UlogField*> Fields(const UlogTopic& t, const std::string& prefix, std::size_t n) {
  std::vector<const UlogField*> f;
  for (std::size_t i = 0; i < n; ++i) f.push_back(&t.Field(prefix + "[" + std::to_string(i) + "]"));
  return f;
}

bool AllFinite(const UlogTopic& t, std::size_t i, const std::vector<const UlogField*>& fields) {
  for (const UlogField* f : fields) {
    if (!std::isfinite(t.Value(i, *f))) return false;
  }
  return true;
}

// The topic `name`; nullptr, with a note that `signals` have no source, when the log
// lacks it.
const UlogTopic* TopicOrNote(const Ulog& log, const char* name, const char* signals, LogSeries& out) {
  const UlogTopic* t = log.FindTopic(name);
  if (t == nullptr) out.notes.push_back(std::string(signals) + ": no " + name + " topic");
  return t;
}

// Build's value of the 3-vector in fields f (NED or FRD), in W or B: C = diag(1, -1, -1).
template <class Fields>
auto FrameConverted(const UlogTopic& t, const Fields& f) {
  return [&t, &f](std::size_t i, std::size_t k) { return kFrameSign[k] * t.Value(i, *f[k]); };
}

void AddImu(const Ulog& log, LogSeries& out) {
  const UlogTopic* t = TopicOrNote(log, "sensor_combined", "gyro_rad_s, accel_mps2", out);
  if (t == nullptr) return;
  const auto gyro = Fields(*t, "gyro_rad", 3);
  const auto acc = Fields(*t, "accelerometer_m_s2", 3);
  const std::vector<double> times = SampleTimes(log, *t, nullptr);
  out.gyro_rad_s = Build(times, 3, [&](std::size_t i) { return AllFinite(*t, i, gyro); }, FrameConverted(*t, gyro));
  std::vector<double> acc_times = times;
  const UlogField* rel = t->FindField("accelerometer_timestamp_relative");
  std::vector<bool> acc_ok(t->count(), true);
  if (rel != nullptr) {
    for (std::size_t i = 0; i < t->count(); ++i) {
      const double r = t->Value(i, *rel);
      // PX4 marks a missing accelerometer sample with INT32_MAX.
      if (r == static_cast<double>(std::numeric_limits<std::int32_t>::max())) acc_ok[i] = false;
      acc_times[i] += r * 1e-6;
    }
  }
  out.accel_mps2 =
      Build(acc_times, 3, [&](std::size_t i) { return acc_ok[i] && AllFinite(*t, i, acc); }, FrameConverted(*t, acc));
  out.notes.push_back("gyro_rad_s, accel_mps2: sensor_combined, FRD -> FLU");
}

void AddAttitude(const Ulog& log, LogSeries& out) {
  const UlogTopic* t = TopicOrNote(log, "vehicle_attitude", "attitude_wxyz", out);
  if (t == nullptr) return;
  const auto q = Fields(*t, "q", 4);
  const std::vector<double> times = SampleTimes(log, *t, "timestamp_sample");
  constexpr double kSign[4] = {1.0, 1.0, -1.0, -1.0};  // (w, x, y, z) -> (w, x, -y, -z)
  out.attitude_wxyz = Build(
      times, 4,
      [&](std::size_t i) {
        if (!AllFinite(*t, i, q)) return false;
        double n = 0.0;
        for (const UlogField* f : q) n += t->Value(i, *f) * t->Value(i, *f);
        return std::abs(std::sqrt(n) - 1.0) < 1e-3;
      },
      [&](std::size_t i, std::size_t k) { return kSign[k] * t->Value(i, *q[k]); });
  out.notes.push_back("attitude_wxyz: vehicle_attitude.q, R_NED_FRD -> R_WB (W north-west-up, B FLU)");
}

void AddLocalPosition(const Ulog& log, LogSeries& out) {
  const UlogTopic* t = TopicOrNote(log, "vehicle_local_position", "position_m, velocity_mps", out);
  if (t == nullptr) return;
  const std::vector<double> times = SampleTimes(log, *t, "timestamp_sample");
  auto flag = [&](const char* name, std::size_t i) {
    const UlogField* f = t->FindField(name);
    return f == nullptr || t->Value(i, *f) != 0.0;
  };
  const UlogField* p[3] = {&t->Field("x"), &t->Field("y"), &t->Field("z")};
  const UlogField* v[3] = {&t->Field("vx"), &t->Field("vy"), &t->Field("vz")};
  auto finite3 = [&](const UlogField* const* f, std::size_t i) {
    return std::isfinite(t->Value(i, *f[0])) && std::isfinite(t->Value(i, *f[1])) && std::isfinite(t->Value(i, *f[2]));
  };
  out.position_m = Build(times, 3, [&](std::size_t i) { return flag("xy_valid", i) && flag("z_valid", i) && finite3(p, i); },
                         FrameConverted(*t, p));
  out.velocity_mps = Build(times, 3,
                           [&](std::size_t i) { return flag("v_xy_valid", i) && flag("v_z_valid", i) && finite3(v, i); },
                           FrameConverted(*t, v));
  out.notes.push_back("position_m, velocity_mps: vehicle_local_position (valid samples), NED -> north-west-up");
}

// out.motor_cmd from the fields array[0..n-1] of topic t (samples with every one finite),
// in `unit`, with its note naming them ("normalised", "PWM, us").
void SetMotorCommands(const Ulog& log, const UlogTopic& t, const std::string& array, std::size_t n,
                      robot::MotorCommandUnit unit, const std::string& unit_text, LogSeries& out) {
  const auto f = Fields(t, array, n);
  out.motor_cmd = Build(SampleTimes(log, t, nullptr), n, [&](std::size_t i) { return AllFinite(t, i, f); },
                        [&](std::size_t i, std::size_t k) { return t.Value(i, *f[k]); });
  out.motor_unit = unit;
  out.notes.push_back("motor_cmd: " + t.name() + "." + array + "[0.." + std::to_string(n - 1) + "] (" + unit_text + ")");
}

// actuator_motors.control[0..n-1], the leading controls that are not NaN in some sample
// (normalised commands); false when the log has none.
bool AddActuatorMotors(const Ulog& log, LogSeries& out) {
  const UlogTopic* t = log.FindTopic("actuator_motors");
  if (t == nullptr) return false;
  std::size_t n = 0;
  for (std::size_t k = 0; k < 16; ++k) {
    const UlogField* f = t->FindField("control[" + std::to_string(k) + "]");
    if (f == nullptr) break;
    bool any = false;
    for (std::size_t i = 0; i < t->count() && !any; ++i) any = std::isfinite(t->Value(i, *f));
    if (!any) break;
    n = k + 1;
  }
  if (n == 0) return false;
  SetMotorCommands(log, *t, "control", n, robot::MotorCommandUnit::kNormalised, "normalised", out);
  return true;
}

// actuator_outputs.output[0..noutputs-1] of instance 0 as logged (PWM, us); false when
// the log has none.
bool AddActuatorOutputs(const Ulog& log, LogSeries& out) {
  const UlogTopic* t = log.FindTopic("actuator_outputs");
  if (t == nullptr) return false;
  std::size_t n = 0;
  if (const UlogField* f = t->FindField("noutputs")) {
    for (std::size_t i = 0; i < t->count(); ++i) n = std::max(n, static_cast<std::size_t>(t->Value(i, *f)));
  }
  n = std::min<std::size_t>(n, 16);
  if (n == 0) {
    out.notes.push_back("motor_cmd: actuator_outputs has noutputs = 0");
    return false;
  }
  SetMotorCommands(log, *t, "output", n, robot::MotorCommandUnit::kPwmUs, "PWM, us", out);
  return true;
}

void AddMotors(const Ulog& log, const Px4LogOptions& options, LogSeries& out) {
  const bool pwm = options.motor_unit == robot::MotorCommandUnit::kPwmUs;
  if (pwm ? AddActuatorOutputs(log, out) : AddActuatorMotors(log, out)) return;
  if (pwm ? AddActuatorMotors(log, out) : AddActuatorOutputs(log, out)) {
    out.notes.push_back(std::string("motor_cmd: no ") + (pwm ? "actuator_outputs" : "actuator_motors") +
                        ", so the other topic");
    return;
  }
  out.notes.push_back("motor_cmd: neither actuator_motors nor actuator_outputs");
}

void AddBattery(const Ulog& log, LogSeries& out) {
  const UlogTopic* t = TopicOrNote(log, "battery_status", "battery_v, battery_a", out);
  if (t == nullptr) return;
  const std::vector<double> times = SampleTimes(log, *t, nullptr);
  const UlogField& v = t->Field("voltage_v");
  const UlogField& a = t->Field("current_a");
  out.battery_v = Build(times, 1, [&](std::size_t i) { return std::isfinite(t->Value(i, v)) && t->Value(i, v) > 0.0; },
                        [&](std::size_t i, std::size_t) { return t->Value(i, v); });
  out.battery_a = Build(
      times, 1,
      [&](std::size_t i) { return std::isfinite(t->Value(i, a)) && t->Value(i, v) > 0.0 && t->Value(i, a) != -1.0; },
      [&](std::size_t i, std::size_t) { return t->Value(i, a); });
  out.notes.push_back("battery_v, battery_a: battery_status.voltage_v, current_a");
}

void AddMode(const Ulog& log, LogSeries& out) {
  const UlogTopic* t = log.FindTopic("vehicle_land_detected");
  if (t == nullptr || t->FindField("landed") == nullptr) {
    out.notes.push_back("mode: no vehicle_land_detected.landed");
    return;
  }
  const UlogField& landed = t->Field("landed");
  out.mode = Build(SampleTimes(log, *t, nullptr), 1, [](std::size_t) { return true; },
                   [&](std::size_t i, std::size_t) {
                     return static_cast<double>(t->Value(i, landed) != 0.0 ? formats::Mode::kWheel : formats::Mode::kAir);
                   });
  out.notes.push_back("mode: vehicle_land_detected.landed (wheel = on the ground, air)");
}

}  // namespace

LogSeries LogSeriesFromUlog(const Ulog& log, const Px4LogOptions& options) {
  LogSeries out;
  out.source = log.source();
  // A topic without the fields this mapping reads (another PX4 version) leaves its signals
  // empty and says so in the notes.
  auto add = [&](auto&& adder) {
    try {
      adder();
    } catch (const std::invalid_argument& e) {
      out.notes.push_back(e.what());
    }
  };
  using Adder = void (*)(const Ulog&, LogSeries&);
  for (Adder a : {&AddImu, &AddAttitude, &AddLocalPosition}) add([&] { a(log, out); });
  add([&] { AddMotors(log, options, out); });
  for (Adder a : {&AddBattery, &AddMode}) add([&] { a(log, out); });
  return out;
}

}  // namespace capsule::sysid
