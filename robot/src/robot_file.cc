#include "capsule/robot/robot_file.h"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <set>
#include <sstream>
#include <type_traits>

#include "capsule/formats/enum_names.h"
#include "capsule/formats/file_text.h"

namespace capsule::robot {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

struct Range {
  double min = -kInf;
  double max = kInf;
};

// The one list of every key of the robot file: its place in Robot and its range.
// Loading, --set, validation, parameter access and writing all walk this list, in this
// order (the order of the written file). It is one table on purpose, longer than a
// function should be: each line is one key, read in one place. A data table instead
// (key, member, range) would need a type-erased member per row, since the fields are of
// seven types in nested sections; the visitor keeps each field's own type, which picks
// the reader, writer and range check at compile time.
template <class R, class V>
void VisitFields(R& r, V&& v) {
  v("name", r.name, Range{});
  v("body.mass_kg", r.body.mass_kg, Range{0.05, 100});
  v("body.inertia_kg_m2", r.body.inertia_kg_m2, Range{1e-6, 10});
  v("body.linear_drag_n_s_m", r.body.linear_drag_n_s_m, Range{0, 100});
  v("geometry.rotor_spacing_m", r.geometry.rotor_spacing_m, Range{0.02, 5});
  v("geometry.rotor_height_m", r.geometry.rotor_height_m, Range{-1, 1});
  v("geometry.com_offset_x_m", r.geometry.com_offset_x_m, Range{-0.5, 0.5});
  v("geometry.wheel_radius_m", r.geometry.wheel_radius_m, Range{0.01, 1});
  v("geometry.track_m", r.geometry.track_m, Range{0.02, 5});
  v("geometry.size_m", r.geometry.size_m, Range{0.01, 10});
  v("wheels.mass_kg", r.wheels.mass_kg, Range{0, 50});
  v("wheels.inertia_kg_m2", r.wheels.inertia_kg_m2, Range{1e-7, 10});
  v("wheels.rolling_resistance", r.wheels.rolling_resistance, Range{0, 1});
  v("wheels.yaw_damping_n_m_s", r.wheels.yaw_damping_n_m_s, Range{0, 100});
  v("wheels.friction_coefficient", r.wheels.friction_coefficient, Range{0.01, 5});
  v("rotors.max_thrust_n", r.rotors.max_thrust_n, Range{0.01, 1000});
  v("rotors.min_thrust_n", r.rotors.min_thrust_n, Range{0, 1000});
  v("rotors.thrust_curve_quadratic", r.rotors.thrust_curve_quadratic, Range{0, 1});
  v("rotors.thrust_voltage_exponent", r.rotors.thrust_voltage_exponent, Range{0, 4});
  v("rotors.time_constant_s", r.rotors.time_constant_s, Range{1e-4, 2});
  v("rotors.drag_torque_coeff_m", r.rotors.drag_torque_coeff_m, Range{0, 1});
  v("rotors.rotor_drag_n_s_m", r.rotors.rotor_drag_n_s_m, Range{0, 100});
  v("rotors.rotor_drag_moment_n_s", r.rotors.rotor_drag_moment_n_s, Range{0, 10});
  v("rotors.diameter_m", r.rotors.diameter_m, Range{0.01, 3});
  v("rotors.spin_inertia_kg_m2", r.rotors.spin_inertia_kg_m2, Range{0, 1});
  v("rotors.max_speed_rad_s", r.rotors.max_speed_rad_s, Range{1, 1e5});
  v("servos.tilt_limit_deg", r.servos.tilt_limit_deg, Range{0.1, 89});
  v("servos.rate_limit_deg_s", r.servos.rate_limit_deg_s, Range{0.1, 10000});
  v("servos.time_constant_s", r.servos.time_constant_s, Range{1e-4, 2});
  v("servos.torque_limit_n_m", r.servos.torque_limit_n_m, Range{1e-3, 1000});
  v("servos.speed_limit_rad_s", r.servos.speed_limit_rad_s, Range{0.01, 1000});
  v("servos.velocity_gain_n_m_s", r.servos.velocity_gain_n_m_s, Range{1e-4, 1000});
  v("power.air_density_kg_m3", r.power.air_density_kg_m3, Range{0.3, 2});
  v("power.figure_of_merit", r.power.figure_of_merit, Range{0.05, 1});
  v("power.motor_esc_efficiency", r.power.motor_esc_efficiency, Range{0.05, 1});
  v("power.avionics_w", r.power.avionics_w, Range{0, 1000});
  v("power.servo_idle_w", r.power.servo_idle_w, Range{0, 1000});
  v("power.servo_torque_constant_n_m_per_a", r.power.servo_torque_constant_n_m_per_a,
    Range{1e-4, 100});
  v("power.servo_resistance_ohm", r.power.servo_resistance_ohm, Range{0, 1000});
  v("power.servo_gear_efficiency", r.power.servo_gear_efficiency, Range{0.05, 1});
  v("battery.full_voltage_v", r.battery.full_voltage_v, Range{1, 200});
  v("battery.empty_voltage_v", r.battery.empty_voltage_v, Range{1, 200});
  v("battery.nominal_voltage_v", r.battery.nominal_voltage_v, Range{1, 200});
  v("battery.capacity_ah", r.battery.capacity_ah, Range{0.01, 1000});
  v("battery.internal_resistance_ohm", r.battery.internal_resistance_ohm, Range{0, 10});
  v("battery.reserve_fraction", r.battery.reserve_fraction, Range{0, 0.95});
  auto& a = r.control.aerial;
  v("control.aerial.position_p_1_s", a.position_p_1_s, Range{0, 1000});
  v("control.aerial.velocity_p_1_s", a.velocity_p_1_s, Range{0, 1000});
  v("control.aerial.velocity_i_1_s2", a.velocity_i_1_s2, Range{0, 1000});
  v("control.aerial.max_tilt_deg", a.max_tilt_deg, Range{1, 80});
  v("control.aerial.max_accel_mps2", a.max_accel_mps2, Range{0.1, 100});
  v("control.aerial.attitude_p_1_s", a.attitude_p_1_s, Range{0, 1000});
  v("control.aerial.rate_p", a.rate_p, Range{0, 1000});
  v("control.aerial.rate_i", a.rate_i, Range{0, 1000});
  v("control.aerial.rate_d", a.rate_d, Range{0, 1000});
  v("control.aerial.rate_integral_limit_n_m", a.rate_integral_limit_n_m, Range{0, 1000});
  v("control.aerial.max_rate_rad_s", a.max_rate_rad_s, Range{0.1, 100});
  auto& t = r.control.terrestrial;
  v("control.terrestrial.balance_natural_frequency_rad_s", t.balance_natural_frequency_rad_s, Range{0.1, 1000});
  v("control.terrestrial.balance_damping", t.balance_damping, Range{0.01, 10});
  v("control.terrestrial.balance_decay_rates_1_s", t.balance_decay_rates_1_s, Range{0.01, 1000});
  v("control.terrestrial.max_pitch_ref_deg", t.max_pitch_ref_deg, Range{0, 60});
  v("control.terrestrial.pitch_i", t.pitch_i, Range{-1000, 1000});
  v("control.terrestrial.yaw_rate_gain", t.yaw_rate_gain, Range{-1000, 1000});
  auto& x = r.control.transition;
  v("control.transition.position_p_1_s", x.position_p_1_s, Range{0, 100});
  v("control.transition.position_i_1_s2", x.position_i_1_s2, Range{0, 100});
  v("control.transition.max_speed_mps", x.max_speed_mps, Range{0.01, 5});
  v("control.transition.max_accel_mps2", x.max_accel_mps2, Range{0.01, 20});
  v("control.transition.differential_p_1_s", x.differential_p_1_s, Range{0, 100});
  v("control.transition.done_tolerance_deg", x.done_tolerance_deg, Range{0.01, 45});
  v("control.transition.done_hold_s", x.done_hold_s, Range{0, 10});
  auto& m = r.control.mode;
  v("control.mode.spinup_s", m.spinup_s, Range{0.01, 30});
  v("control.mode.landing_descent_mps", m.landing_descent_mps, Range{0.01, 20});
  v("control.mode.max_touchdown_speed_mps", m.max_touchdown_speed_mps, Range{0.01, 20});
  auto& e = r.control.estimator;
  v("control.estimator.accel_gain_1_s", e.accel_gain_1_s, Range{0, 100});
  v("control.estimator.gyro_bias_gain_1_s2", e.gyro_bias_gain_1_s2, Range{0, 100});
  v("control.estimator.heading_gain", e.heading_gain, Range{0, 1});
  v("control.estimator.heading_bias_gain_rad_s", e.heading_bias_gain_rad_s, Range{0, 1});
  v("control.estimator.jerk_noise_m2_s5", e.jerk_noise_m2_s5, Range{1e-6, 1e9});
  auto& p = r.planning;
  v("planning.wheel_power_w", p.wheel_power_w, Range{0, 1e5});
  v("planning.wheel_speed_mps", p.wheel_speed_mps, Range{1e-3, 100});
  v("planning.wheel_climb_efficiency", p.wheel_climb_efficiency, Range{1e-3, 1});
  v("planning.air_power_factor", p.air_power_factor, Range{1e-3, 1e3});
  v("planning.max_air_speed_mps", p.max_air_speed_mps, Range{1e-3, 100});
  v("planning.max_climb_mps", p.max_climb_mps, Range{1e-3, 100});
  v("planning.takeoff_climb_mps", p.takeoff_climb_mps, Range{1e-3, 100});
  v("planning.takeoff_align_s", p.takeoff_align_s, Range{0, 600});
  v("planning.takeoff_spinup_s", p.takeoff_spinup_s, Range{0, 600});
  v("planning.time_weight_j_per_s", p.time_weight_j_per_s, Range{0, 1e6});
  v("planning.air_noise_db_at_1m", p.air_noise_db_at_1m, Range{0, 200});
  v("planning.wheel_noise_db_at_1m", p.wheel_noise_db_at_1m, Range{0, 200});
  v("maps.unknown_space_roll", r.maps.unknown_space_roll, Range{});
  v("maps.unknown_space_fly", r.maps.unknown_space_fly, Range{});
  v("maps.max_slope_deg", r.maps.max_slope_deg, Range{0, 60});
  v("maps.max_step_m", r.maps.max_step_m, Range{0, 1});
  v("maps.clearance_margin_m", r.maps.clearance_margin_m, Range{0, 5});
  v("maps.floor", r.maps.floor, Range{});
  v("maps.sensor_blind_band_m", r.maps.sensor_blind_band_m, Range{0, 5});
  v("maps.max_hole_m", r.maps.max_hole_m, Range{0, 10});
  v("maps.inflate_m", r.maps.inflate_m, Range{0, 2});
  v("maps.transform_scale", r.maps.transform_scale, Range{1e-3, 1e3});
  v("maps.transform_rpy_deg", r.maps.transform_rpy_deg, Range{-360, 360});
  v("maps.transform_translation_m", r.maps.transform_translation_m, Range{-1e7, 1e7});
  v("sim.control_rate_hz", r.sim.control_rate_hz, Range{10, 100000});
  v("sim.substeps", r.sim.substeps, Range{1, 1000});
  v("sim.gyro_noise_rad_s", r.sim.gyro_noise_rad_s, Range{0, 10});
  v("sim.accel_noise_mps2", r.sim.accel_noise_mps2, Range{0, 100});
  v("sim.gyro_bias_rad_s", r.sim.gyro_bias_rad_s, Range{0, 10});
  v("sim.accel_bias_mps2", r.sim.accel_bias_mps2, Range{0, 100});
  v("sim.sensor_delay_s", r.sim.sensor_delay_s, Range{0, 1});
  v("sim.estimator_in_loop", r.sim.estimator_in_loop, Range{0, 1});
  v("sim.mocap_rate_hz", r.sim.mocap_rate_hz, Range{1, 10000});
  v("sim.mocap_noise_m", r.sim.mocap_noise_m, Range{0, 1});
  v("sim.mocap_yaw_noise_rad", r.sim.mocap_yaw_noise_rad, Range{0, 1});
  v("sim.mocap_delay_s", r.sim.mocap_delay_s, Range{0, 1});
  auto& b = r.bridge;
  v("bridge.max_air_speed_mps", b.max_air_speed_mps, Range{0.01, 100});
  v("bridge.max_setpoint_jump_m", b.max_setpoint_jump_m, Range{1e-3, 100});
  v("bridge.link_timeout_s", b.link_timeout_s, Range{0.1, 600});
  v("bridge.prestream_s", b.prestream_s, Range{0, 60});
  v("bridge.setpoint_timeout_s", b.setpoint_timeout_s, Range{0.05, 600});
  v("bridge.heartbeat_rate_hz", b.heartbeat_rate_hz, Range{0.1, 100});
  v("bridge.telemetry_rate_hz", b.telemetry_rate_hz, Range{0.1, 1000});
  v("bridge.heartbeat_wait_s", b.heartbeat_wait_s, Range{0.1, 3600});
  v("bridge.command_timeout_s", b.command_timeout_s, Range{0.01, 60});
  v("bridge.mission_timeout_s", b.mission_timeout_s, Range{0.01, 60});
  v("airframe.model", r.airframe.model, Range{});
  v("airframe.motor_outputs", r.airframe.motor_outputs, Range{0, 63});
  v("airframe.command_unit", r.airframe.command_unit, Range{});
  v("airframe.command_range", r.airframe.command_range, Range{0, 3000});
  v("airframe.rotors", r.airframe.rotors, Range{-10, 10});  // range of the positions
}

[[noreturn]] void Fail(const std::string& origin, const std::string& key,
                       const std::string& what) {
  throw RobotFileError(origin + ": " + (key.empty() ? "" : "'" + key + "': ") + what);
}

void CheckRange(double value, const Range& range, const std::string& origin,
                const std::string& key) {
  if (!std::isfinite(value)) Fail(origin, key, "value is not a finite number");
  if (value < range.min || value > range.max) {
    std::ostringstream s;
    s << "value " << value << " is outside [" << range.min << ", " << range.max << "]";
    Fail(origin, key, s.str());
  }
}

double ReadDouble(const YAML::Node& n, const std::string& origin, const std::string& key) {
  if (!n.IsScalar()) Fail(origin, key, "expected a number");
  try {
    return n.as<double>();
  } catch (const YAML::Exception&) {
    Fail(origin, key, "expected a number, got '" + n.Scalar() + "'");
  }
}

constexpr formats::EnumNames<MotorCommandUnit, 2> kMotorCommandUnitNames{
    {{MotorCommandUnit::kNormalised, "normalised"}, {MotorCommandUnit::kPwmUs, "pwm_us"}}};
constexpr formats::EnumNames<UnknownSpace, 3> kUnknownSpaceNames{
    {{UnknownSpace::kObstacle, "obstacle"}, {UnknownSpace::kHeadRoom, "head_room"}, {UnknownSpace::kFree, "free"}}};
constexpr formats::EnumNames<AirframeModel, 2> kAirframeModelNames{
    {{AirframeModel::kBicopter, "bicopter"}, {AirframeModel::kMultirotor, "multirotor"}}};

// Reads one YAML value into a field of the right type.
struct Reader {
  const std::string& origin;
  const std::string& key;
  const YAML::Node& node;
  // The field's own range: a whole number outside it is refused before the cast to int,
  // naming that range (and not int's).
  Range range{};

  void operator()(double& out) { out = ReadDouble(node, origin, key); }
  void operator()(int& out) {
    double d = ReadDouble(node, origin, key);
    if (d != std::floor(d)) Fail(origin, key, "expected a whole number");
    // The cast of a value outside int's range is undefined: refuse it first, as outside
    // the field's range when that is narrower.
    CheckRange(d, range, origin, key);
    if (!(d >= std::numeric_limits<int>::min() && d <= std::numeric_limits<int>::max())) {
      std::ostringstream s;
      s << "value " << d << " is outside the whole numbers a field can hold ["
        << std::numeric_limits<int>::min() << ", " << std::numeric_limits<int>::max() << "]";
      Fail(origin, key, s.str());
    }
    out = static_cast<int>(d);
  }
  void operator()(std::array<double, 3>& out) {
    if (!node.IsSequence() || node.size() != 3) Fail(origin, key, "expected a list of 3 numbers");
    for (int i = 0; i < 3; ++i) out[i] = ReadDouble(node[i], origin, key);
  }
  void operator()(std::array<double, 2>& out) {
    if (!node.IsSequence() || node.size() != 2) Fail(origin, key, "expected a list of 2 numbers");
    for (int i = 0; i < 2; ++i) out[i] = ReadDouble(node[i], origin, key);
  }
  void operator()(std::vector<int>& out) {
    if (!node.IsSequence()) Fail(origin, key, "expected a list of whole numbers");
    out.assign(node.size(), 0);
    for (std::size_t i = 0; i < node.size(); ++i) {
      const std::string item = key + "[" + std::to_string(i) + "]";
      Reader{origin, item, node[i], range}(out[i]);
    }
  }
  void operator()(MotorCommandUnit& out) { out = Named(kMotorCommandUnitNames); }
  void operator()(std::string& out) {
    if (!node.IsScalar()) Fail(origin, key, "expected a text value");
    out = node.Scalar();
  }
  void operator()(UnknownSpace& out) {
    const std::string expected = "expected " + formats::NameList(kUnknownSpaceNames, "'", " or ");
    if (!node.IsScalar()) Fail(origin, key, expected);
    const std::optional<UnknownSpace> named = formats::ValueOf(kUnknownSpaceNames, node.Scalar());
    if (!named) Fail(origin, key, expected + ", got '" + node.Scalar() + "'");
    out = *named;
  }
  void operator()(AirframeModel& out) { out = Named(kAirframeModelNames); }
  // The value a scalar from `names` stands for; any other node is refused, listing them.
  template <typename Enum, std::size_t N>
  Enum Named(const formats::EnumNames<Enum, N>& names) const {
    const std::optional<Enum> named = node.IsScalar() ? formats::ValueOf(names, node.Scalar()) : std::nullopt;
    if (!named) Fail(origin, key, "expected " + formats::NameList(names, "'", " or "));
    return *named;
  }
  // A list of {position_m, axis, spin[, tilt_axis, servo]} mappings.
  void operator()(std::vector<AirframeRotor>& out) {
    if (!node.IsSequence()) Fail(origin, key, "expected a list of rotors ([] for none)");
    out.clear();
    for (std::size_t i = 0; i < node.size(); ++i) {
      const std::string item = key + "[" + std::to_string(i) + "]";
      const YAML::Node& n = node[i];
      if (!n.IsMap()) Fail(origin, item, "expected a mapping {position_m, axis, spin, tilt_axis, servo}");
      AirframeRotor rotor;
      for (const auto& kv : n) {
        const std::string name = kv.first.as<std::string>();
        const std::string sub = item + "." + name;
        if (name == "position_m") {
          Reader{origin, sub, kv.second}(rotor.position_m);
        } else if (name == "axis") {
          Reader{origin, sub, kv.second}(rotor.axis);
        } else if (name == "spin") {
          Reader{origin, sub, kv.second}(rotor.spin);
        } else if (name == "tilt_axis") {
          Reader{origin, sub, kv.second}(rotor.tilt_axis);
        } else if (name == "servo") {
          int servo = 0;
          Reader{origin, sub, kv.second}(servo);
          rotor.servo = servo;
        } else {
          Fail(origin, sub, "unknown key (expected position_m, axis, spin, tilt_axis, servo)");
        }
      }
      if (!n["position_m"] || !n["axis"] || !n["spin"]) Fail(origin, item, "needs position_m, axis and spin");
      out.push_back(rotor);
    }
  }
};

void CheckFieldRange(double v, const Range& r, const std::string& o, const std::string& k) {
  CheckRange(v, r, o, k);
}
void CheckFieldRange(int v, const Range& r, const std::string& o, const std::string& k) {
  CheckRange(v, r, o, k);
}
void CheckFieldRange(const std::array<double, 3>& v, const Range& r, const std::string& o,
                     const std::string& k) {
  for (double x : v) CheckRange(x, r, o, k);
}
void CheckFieldRange(const std::array<double, 2>& v, const Range& r, const std::string& o,
                     const std::string& k) {
  for (double x : v) CheckRange(x, r, o, k);
}
void CheckFieldRange(const std::vector<int>& v, const Range& r, const std::string& o, const std::string& k) {
  for (std::size_t i = 0; i < v.size(); ++i) CheckRange(v[i], r, o, k + "[" + std::to_string(i) + "]");
}
void CheckFieldRange(MotorCommandUnit, const Range&, const std::string&, const std::string&) {}
void CheckFieldRange(const std::string&, const Range&, const std::string&, const std::string&) {}
void CheckFieldRange(UnknownSpace, const Range&, const std::string&, const std::string&) {}
void CheckFieldRange(AirframeModel, const Range&, const std::string&, const std::string&) {}
void CheckFieldRange(const std::vector<AirframeRotor>& rotors, const Range& r, const std::string& o,
                     const std::string& k) {
  auto norm = [](const std::array<double, 3>& a) { return std::sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]); };
  for (std::size_t i = 0; i < rotors.size(); ++i) {
    const std::string item = k + "[" + std::to_string(i) + "]";
    const AirframeRotor& rotor = rotors[i];
    CheckFieldRange(rotor.position_m, r, o, item + ".position_m");
    CheckFieldRange(rotor.axis, Range{-1.01, 1.01}, o, item + ".axis");
    CheckFieldRange(rotor.tilt_axis, Range{-1.01, 1.01}, o, item + ".tilt_axis");
    if (std::abs(norm(rotor.axis) - 1) > 0.01) Fail(o, item + ".axis", "must be a unit vector");
    if (rotor.spin != 1 && rotor.spin != -1) Fail(o, item + ".spin", "must be 1 (counter-clockwise) or -1");
    const double tilt = norm(rotor.tilt_axis);
    if (tilt != 0 && std::abs(tilt - 1) > 0.01) Fail(o, item + ".tilt_axis", "must be [0, 0, 0] or a unit vector");
    if (tilt != 0 && (!rotor.servo || *rotor.servo < 0 || *rotor.servo > 63)) {
      Fail(o, item + ".servo", "a tilting rotor needs its servo column, 0 to 63");
    }
    if (tilt == 0 && rotor.servo) Fail(o, item + ".servo", "only a tilting rotor (tilt_axis) has a servo");
  }
}

// Flattens nested mappings into dotted keys ("control.aerial.rate_p").
void Flatten(const YAML::Node& node, const std::string& prefix,
             std::map<std::string, YAML::Node>& out, const std::string& origin) {
  if (!node.IsMap()) Fail(origin, prefix, "expected a mapping of keys");
  for (const auto& kv : node) {
    // YAML allows any node as a key ("? [a, b]: 1"); a robot file's keys are names.
    if (!kv.first.IsScalar()) {
      Fail(origin, prefix.empty() ? "(top level)" : prefix, "a key that is not a name (a list or a mapping)");
    }
    const std::string key = (prefix.empty() ? "" : prefix + ".") + kv.first.as<std::string>();
    if (kv.second.IsMap()) {
      Flatten(kv.second, key, out, origin);
    } else {
      if (out.count(key)) Fail(origin, key, "key given twice");
      out[key] = kv.second;
    }
  }
}

bool IsKnownPrefix(const std::string& key) {
  bool known = false;
  Robot dummy;
  VisitFields(dummy, [&](const std::string& k, auto&, const Range&) {
    if (k.rfind(key + ".", 0) == 0) known = true;
  });
  return known;
}

std::string YamlOf(double v) {
  std::ostringstream s;
  s.precision(10);
  s << v;
  return s.str();
}

struct Writer {
  std::string operator()(double v) const { return YamlOf(v); }
  std::string operator()(int v) const { return std::to_string(v); }
  std::string operator()(const std::array<double, 3>& v) const {
    return "[" + YamlOf(v[0]) + ", " + YamlOf(v[1]) + ", " + YamlOf(v[2]) + "]";
  }
  std::string operator()(const std::array<double, 2>& v) const { return "[" + YamlOf(v[0]) + ", " + YamlOf(v[1]) + "]"; }
  std::string operator()(const std::vector<int>& v) const {
    std::string s = "[";
    for (std::size_t i = 0; i < v.size(); ++i) s += (i ? ", " : "") + std::to_string(v[i]);
    return s + "]";
  }
  std::string operator()(MotorCommandUnit v) const { return ToString(v); }
  std::string operator()(const std::string& v) const {
    YAML::Emitter e;
    e << v;
    return e.c_str();
  }
  std::string operator()(UnknownSpace v) const { return formats::NameOf(kUnknownSpaceNames, v, "free"); }
  std::string operator()(AirframeModel v) const { return formats::NameOf(kAirframeModelNames, v, "multirotor"); }
  // A block list below the key (airframe is a top-level section, so items sit at 4).
  std::string operator()(const std::vector<AirframeRotor>& rotors) const {
    if (rotors.empty()) return "[]";
    std::string s;
    for (const auto& r : rotors) {
      s += "\n    - {position_m: " + (*this)(r.position_m) + ", axis: " + (*this)(r.axis) + ", spin: " + YamlOf(r.spin);
      if (r.servo) s += ", tilt_axis: " + (*this)(r.tilt_axis) + ", servo: " + std::to_string(*r.servo);
      s += "}";
    }
    return s;
  }
};

// Splits "body.inertia_kg_m2[1]" into its key and index (-1 without index).
std::pair<std::string, int> SplitIndex(const std::string& key) {
  auto open = key.find('[');
  if (open == std::string::npos || key.back() != ']') return {key, -1};
  int index = -1;
  try {
    index = std::stoi(key.substr(open + 1, key.size() - open - 2));
  } catch (const std::exception&) {
    throw RobotFileError("parameter '" + key + "': bad index");
  }
  return {key.substr(0, open), index};
}

template <class R>
auto* ScalarPointer(R& robot, const std::string& full_key) {
  // Plain variables, not a structured binding: C++17 lets no lambda capture a binding.
  const auto split = SplitIndex(full_key);
  const std::string& key = split.first;
  const int index = split.second;
  using Ptr = std::conditional_t<std::is_const_v<R>, const double*, double*>;
  Ptr result = nullptr;
  bool found = false;
  VisitFields(robot, [&](const std::string& k, auto& field, const Range&) {
    if (k != key) return;
    found = true;
    using F = std::decay_t<decltype(field)>;
    if constexpr (std::is_same_v<F, double>) {
      if (index < 0) result = &field;
    } else if constexpr (std::is_same_v<F, std::array<double, 3>>) {
      if (index >= 0 && index < 3) result = &field[index];
    }
  });
  if (!found) throw RobotFileError("parameter '" + full_key + "': no such key in the robot file");
  if (!result) throw RobotFileError("parameter '" + full_key + "': not a number (arrays need [i])");
  return result;
}

}  // namespace

Robot ParseRobotYaml(const std::string& text, const std::string& origin) {
  YAML::Node root;
  if (text.size() > kMaxRobotFileBytes) {
    throw RobotFileError(origin + ": " + std::to_string(text.size()) + " bytes, larger than a robot file can be (" +
                         std::to_string(kMaxRobotFileBytes) + " bytes)");
  }
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw RobotFileError(origin + ": not valid YAML: " + e.what());
  }
  if (!root.IsMap()) throw RobotFileError(origin + ": expected a mapping of sections");
  std::map<std::string, YAML::Node> values;
  Flatten(root, "", values, origin);

  Robot robot;
  std::set<std::string> used;
  VisitFields(robot, [&](const std::string& key, auto& field, const Range& range) {
    auto it = values.find(key);
    if (it == values.end()) Fail(origin, key, "missing value");
    Reader{origin, key, it->second, range}(field);
    used.insert(key);
  });
  for (const auto& kv : values) {
    if (!used.count(kv.first)) Fail(origin, kv.first, "unknown key");
  }
  Validate(robot, origin);
  return robot;
}

Robot LoadRobot(const std::string& path, const std::vector<std::string>& overrides) {
  Robot robot;
  std::string origin = "robot file " + (path.empty() ? std::string("capsulebot.yaml (built in)") : path);
  if (path.empty()) {
    robot = ParseRobotYaml(DefaultRobotYaml(), origin);
  } else {
    const formats::FileText file = formats::ReadFileText(path, kMaxRobotFileBytes);
    if (!file.opened) throw RobotFileError(origin + ": cannot open the file");
    if (file.too_large) {
      throw RobotFileError(origin + ": " + formats::TooLargeText(file.bytes, kMaxRobotFileBytes, "a robot file"));
    }
    robot = ParseRobotYaml(file.text, origin);
  }
  for (const auto& assignment : overrides) ApplyOverride(robot, assignment);
  if (!overrides.empty()) Validate(robot, origin + " with --set overrides");
  return robot;
}

void ApplyOverride(Robot& robot, const std::string& assignment) {
  const std::string origin = "--set " + assignment;
  auto eq = assignment.find('=');
  if (eq == std::string::npos || eq == 0) {
    throw RobotFileError(origin + ": expected section.key=value");
  }
  const std::string key = assignment.substr(0, eq);
  YAML::Node node;
  try {
    node = YAML::Load(assignment.substr(eq + 1));
  } catch (const YAML::Exception& e) {
    throw RobotFileError(origin + ": value is not valid YAML: " + e.what());
  }
  bool found = false;
  VisitFields(robot, [&](const std::string& k, auto& field, const Range& range) {
    if (k != key) return;
    found = true;
    Reader{origin, key, node, range}(field);
    CheckFieldRange(field, range, origin, key);
  });
  if (!found) {
    Fail(origin, key, IsKnownPrefix(key) ? "is a section, not a value" : "unknown key");
  }
}

namespace {

// Rules every robot file keeps, whatever its airframe.
std::string Number(double x) {
  std::ostringstream s;
  s.precision(3);
  s << x;
  return s.str();
}

// Rates the simulated loops cannot be stable at (docs/control.md, "Stability bounds").
// A loop of bandwidth w [rad/s] closed by a controller sampled every T = 1 / rate acts on
// its error as e+ = (1 - w T) e: it diverges once w T > 2, whatever else is in the loop.
// RK4 on the stiffest lag x' = -x / tau diverges once its step h = T / substeps exceeds
// 2.785 tau (the real-axis edge of its stability region).
void ValidateSimulationRates(const Robot& r, const std::string& origin) {
  const double T = 1 / r.sim.control_rate_hz;
  const char* axis[] = {"roll", "pitch", "yaw"};
  std::string fastest;
  double w_max = 0;
  auto loop = [&](double w, const std::string& what) {
    if (w > w_max) w_max = w, fastest = what;
  };
  const AerialControl& a = r.control.aerial;
  for (int i = 0; i < 3; ++i) {
    loop(a.rate_p[i] / r.body.inertia_kg_m2[i],
         std::string("the aerial rate loop (") + axis[i] + ", control.aerial.rate_p / body.inertia_kg_m2)");
    loop(a.attitude_p_1_s[i], std::string("the attitude loop (") + axis[i] + ", control.aerial.attitude_p_1_s)");
    loop(a.velocity_p_1_s[i], "the velocity loop (control.aerial.velocity_p_1_s)");
    loop(a.position_p_1_s[i], "the position loop (control.aerial.position_p_1_s)");
  }
  loop(r.control.transition.position_p_1_s, "the transition's wheel-position loop (control.transition.position_p_1_s)");
  loop(r.control.transition.differential_p_1_s, "the transition's turn loop (control.transition.differential_p_1_s)");
  if (w_max * T > 2) {
    Fail(origin, "sim.control_rate_hz",
         Number(r.sim.control_rate_hz) + " Hz cannot be stable: " + fastest + " has a bandwidth of " +
             Number(w_max) + " rad/s and needs at least " + Number(w_max / 2) + " Hz (w T <= 2)");
  }
  const double tau = std::min(r.rotors.time_constant_s, r.servos.time_constant_s);
  const char* stiff = r.rotors.time_constant_s <= r.servos.time_constant_s ? "rotors.time_constant_s"
                                                                           : "servos.time_constant_s";
  constexpr double kRk4Edge = 2.785;
  const double h = T / r.sim.substeps;
  if (h > kRk4Edge * tau) {
    Fail(origin, "sim.substeps",
         std::to_string(r.sim.substeps) + " at " + Number(r.sim.control_rate_hz) + " Hz gives an integrator step of " +
             Number(h * 1e3) + " ms; RK4 needs at most " + Number(kRk4Edge * tau * 1e3) + " ms (2.785 x " + stiff +
             " " + Number(tau) + " s): at least " + std::to_string(static_cast<int>(std::ceil(T / (kRk4Edge * tau)))) +
             " substeps");
  }
}

void ValidateCommon(const Robot& r, const std::string& origin) {
  ValidateSimulationRates(r, origin);
  const auto& J = r.body.inertia_kg_m2;
  for (int i = 0; i < 3; ++i) {
    if (J[i] > J[(i + 1) % 3] + J[(i + 2) % 3] * (1 + 1e-9)) {
      Fail(origin, "body.inertia_kg_m2",
           "inconsistent: each principal moment must not exceed the sum of the other two");
    }
  }
  if (r.rotors.min_thrust_n >= r.rotors.max_thrust_n) {
    Fail(origin, "rotors.min_thrust_n", "inconsistent: not below rotors.max_thrust_n");
  }
  const auto& b = r.battery;
  if (!(b.empty_voltage_v < b.nominal_voltage_v && b.nominal_voltage_v <= b.full_voltage_v)) {
    Fail(origin, "battery.nominal_voltage_v", "inconsistent: need empty < nominal <= full voltage");
  }
  if (r.control.aerial.max_tilt_deg >= 89) {
    Fail(origin, "control.aerial.max_tilt_deg", "must be below 89 degrees");
  }
  if (r.maps.unknown_space_fly == UnknownSpace::kHeadRoom) {
    Fail(origin, "maps.unknown_space_fly", "head_room applies to rolling only; flying takes 'obstacle' or 'free'");
  }
  if (r.maps.floor != "auto" && r.maps.floor != "none") {
    std::size_t used = 0;
    double z = 0;
    try {
      z = std::stod(r.maps.floor, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used == 0 || used != r.maps.floor.size() || !std::isfinite(z)) {
      Fail(origin, "maps.floor", "expected 'auto', 'none' or a height in metres, got '" + r.maps.floor + "'");
    }
  }
}

// The bi-copter: two rotors inside two wheels on one axle (geometry, wheels).
constexpr double kMinComFromAxleM = 0.005;
void ValidateBicopter(const Robot& r, const std::string& origin) {
  const auto& g = r.geometry;
  const auto& J = r.body.inertia_kg_m2;
  if (!r.airframe.rotors.empty()) {
    Fail(origin, "airframe.rotors", "listed, but airframe.model is bicopter (its rotors come from geometry)");
  }
  // The body's own pitch inertia (the whole robot's less the wheels' about the COM).
  const double axle_offset2 = g.com_offset_x_m * g.com_offset_x_m + g.rotor_height_m * g.rotor_height_m;
  if (J[1] <= 2 * (r.wheels.inertia_kg_m2 + r.wheels.mass_kg * axle_offset2)) {
    Fail(origin, "body.inertia_kg_m2",
         "inconsistent: the pitch moment [1] leaves nothing for the body beyond the two wheels");
  }
  if (2 * r.wheels.mass_kg >= r.body.mass_kg) {
    Fail(origin, "wheels.mass_kg", "inconsistent: two wheels weigh as much as the whole robot");
  }
  if (g.rotor_spacing_m > g.size_m[1]) {
    Fail(origin, "geometry.rotor_spacing_m", "inconsistent: wider than the body (geometry.size_m[1])");
  }
  if (g.track_m > g.size_m[1]) {
    Fail(origin, "geometry.track_m", "inconsistent: wider than the body (geometry.size_m[1])");
  }
  if (2 * g.wheel_radius_m > g.size_m[2] * 1.001) {
    Fail(origin, "geometry.wheel_radius_m", "inconsistent: wheel taller than the body (geometry.size_m[2])");
  }
  // On the axle, the wheel mode's pitch and rolling are one motion: no balance loop holds both.
  if (std::sqrt(axle_offset2) < kMinComFromAxleM) {
    Fail(origin, "geometry.rotor_height_m",
         "inconsistent: the COM lies within 5 mm of the axle (with geometry.com_offset_x_m); the wheel mode cannot "
         "balance it");
  }
  if (std::abs(g.rotor_height_m) >= g.wheel_radius_m) {
    Fail(origin, "geometry.rotor_height_m", "inconsistent: the axle must lie inside the wheel radius of the COM");
  }
  if (r.rotors.diameter_m > 2 * g.wheel_radius_m) {
    Fail(origin, "rotors.diameter_m", "inconsistent: the propeller must fit inside its wheel");
  }
  if (r.servos.rate_limit_deg_s * M_PI / 180 > r.servos.speed_limit_rad_s * (1 + 1e-9)) {
    Fail(origin, "servos.rate_limit_deg_s", "inconsistent: faster than the servo's no-load speed servos.speed_limit_rad_s");
  }
  if (2 * r.rotors.max_thrust_n <= r.body.mass_kg * kGravity) {
    Fail(origin, "rotors.max_thrust_n", "inconsistent: two rotors cannot lift body.mass_kg");
  }
}

// Rank of a small matrix (rows of equal length) by Gaussian elimination with partial
// pivoting; entries below `tolerance` times the largest count as zero.
int Rank(std::vector<std::vector<double>> m, double tolerance) {
  double largest = 0;
  for (const auto& row : m) {
    for (double x : row) largest = std::max(largest, std::abs(x));
  }
  int rank = 0;
  const std::size_t cols = m.empty() ? 0 : m[0].size();
  for (std::size_t c = 0; c < cols && rank < static_cast<int>(m.size()); ++c) {
    std::size_t pivot = static_cast<std::size_t>(rank);
    for (std::size_t i = pivot + 1; i < m.size(); ++i) {
      if (std::abs(m[i][c]) > std::abs(m[pivot][c])) pivot = i;
    }
    if (!(std::abs(m[pivot][c]) > tolerance * largest)) continue;
    std::swap(m[pivot], m[static_cast<std::size_t>(rank)]);
    const auto& p = m[static_cast<std::size_t>(rank)];
    for (std::size_t i = static_cast<std::size_t>(rank) + 1; i < m.size(); ++i) {
      const double f = m[i][c] / p[c];
      for (std::size_t j = c; j < cols; ++j) m[i][j] -= f * p[j];
    }
    ++rank;
  }
  return rank;
}

// The listed multirotor: the rotors lift the robot and control the collective thrust
// and all three torques at zero tilt; a quadrotor or hexarotor also has as many rotors
// turning each way (else its yaw cannot be trimmed in a hover) and no two discs overlap.
void ValidateMultirotor(const Robot& r, const std::string& origin) {
  const auto& rotors = r.airframe.rotors;
  if (rotors.empty()) Fail(origin, "airframe.rotors", "the multirotor model needs its rotors listed");
  const std::size_t n = rotors.size();
  const std::string name = n == 4 ? "quadrotor" : n == 6 ? "hexarotor" : std::to_string(n) + "-rotor multirotor";
  if (static_cast<double>(n) * r.rotors.max_thrust_n <= r.body.mass_kg * kGravity) {
    Fail(origin, "rotors.max_thrust_n", "inconsistent: the " + name + "'s " + std::to_string(n) +
                                            " rotors cannot lift body.mass_kg");
  }
  // Columns (F_z, tau_x, tau_y, tau_z) of unit thrust on each rotor, about the COM.
  std::vector<std::vector<double>> allocation(4, std::vector<double>(n));
  const std::array<double, 3> com{r.geometry.com_offset_x_m, 0.0, -r.geometry.rotor_height_m};
  for (std::size_t i = 0; i < n; ++i) {
    const auto& a = rotors[i].axis;
    std::array<double, 3> p{};
    for (int c = 0; c < 3; ++c) p[static_cast<std::size_t>(c)] = rotors[i].position_m[static_cast<std::size_t>(c)] - com[static_cast<std::size_t>(c)];
    const std::array<double, 3> torque{p[1] * a[2] - p[2] * a[1] - rotors[i].spin * r.rotors.drag_torque_coeff_m * a[0],
                                       p[2] * a[0] - p[0] * a[2] - rotors[i].spin * r.rotors.drag_torque_coeff_m * a[1],
                                       p[0] * a[1] - p[1] * a[0] - rotors[i].spin * r.rotors.drag_torque_coeff_m * a[2]};
    allocation[0][i] = a[2];
    for (int c = 0; c < 3; ++c) allocation[static_cast<std::size_t>(c) + 1][i] = torque[static_cast<std::size_t>(c)];
  }
  if (Rank(allocation, 1e-9) < 4) {
    Fail(origin, "airframe.rotors",
         "the " + name + "'s rotors cannot control the thrust and all three torques (rotor layout, spins and "
         "rotors.drag_torque_coeff_m)");
  }
  if (n != 4 && n != 6) return;
  double spin_sum = 0;
  for (const auto& rotor : rotors) spin_sum += rotor.spin;
  if (spin_sum != 0) {
    Fail(origin, "airframe.rotors", "a " + name + " needs as many rotors turning each way (spin 1 and -1)");
  }
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t j = i + 1; j < n; ++j) {
      double d2 = 0;
      for (int c = 0; c < 2; ++c) {
        const double d = rotors[i].position_m[static_cast<std::size_t>(c)] - rotors[j].position_m[static_cast<std::size_t>(c)];
        d2 += d * d;
      }
      if (std::sqrt(d2) < r.rotors.diameter_m) {
        Fail(origin, "airframe.rotors", "rotors " + std::to_string(i) + " and " + std::to_string(j) +
                                            " of the " + name + " are closer than rotors.diameter_m: their discs overlap");
      }
    }
  }
}

// The motor outputs and their command range (either airframe).
void ValidateMotorOutputs(const Robot& r, const std::string& origin) {
  const Airframe& a = r.airframe;
  const std::size_t rotors = a.model == AirframeModel::kBicopter ? 2 : a.rotors.size();
  if (a.motor_outputs.size() != rotors) {
    Fail(origin, "airframe.motor_outputs", "needs one output a rotor: " + std::to_string(rotors) + " for this airframe, " +
                                               std::to_string(a.motor_outputs.size()) + " given");
  }
  for (std::size_t i = 0; i < rotors; ++i) {
    for (std::size_t j = i + 1; j < rotors; ++j) {
      if (a.motor_outputs[i] == a.motor_outputs[j]) {
        Fail(origin, "airframe.motor_outputs", "output " + std::to_string(a.motor_outputs[i]) + " given to two rotors");
      }
    }
  }
  const auto& range = a.command_range;
  const bool pwm = a.command_unit == MotorCommandUnit::kPwmUs;
  const double lo = pwm ? 500.0 : 0.0, hi = pwm ? 2500.0 : 1.0;
  if (!(range[0] < range[1]) || range[0] < lo || range[1] > hi) {
    std::ostringstream os;
    os << "needs zero thrust below full thrust, both in [" << lo << ", " << hi << "] "
       << (pwm ? "us (pwm_us)" : "(normalised)");
    Fail(origin, "airframe.command_range", os.str());
  }
}

}  // namespace

void Validate(const Robot& r, const std::string& origin) {
  VisitFields(r, [&](const std::string& key, const auto& field, const Range& range) {
    CheckFieldRange(field, range, origin, key);
  });
  ValidateCommon(r, origin);
  if (r.airframe.model == AirframeModel::kBicopter) {
    ValidateBicopter(r, origin);
  } else {
    ValidateMultirotor(r, origin);
  }
  ValidateMotorOutputs(r, origin);
}

const char* ToString(MotorCommandUnit unit) { return formats::NameOf(kMotorCommandUnitNames, unit, "pwm_us"); }

std::vector<std::string> RobotKeys() {
  std::vector<std::string> keys;
  Robot dummy;
  VisitFields(dummy, [&](const std::string& k, auto&, const Range&) { keys.push_back(k); });
  return keys;
}

double GetParameter(const Robot& robot, const std::string& key) {
  return *ScalarPointer(robot, key);
}

void SetParameter(Robot& robot, const std::string& key, double value) {
  *ScalarPointer(robot, key) = value;
}

std::string EmitRobotYaml(const Robot& robot, const std::map<std::string, std::string>& comments) {
  std::ostringstream out;
  out << "# capsule robot file (schema: README, \"The robot file\").\n";
  std::vector<std::string> open;  // the sections currently open
  VisitFields(robot, [&](const std::string& key, const auto& field, const Range&) {
    std::vector<std::string> parts;
    std::stringstream ss(key);
    for (std::string p; std::getline(ss, p, '.');) parts.push_back(p);
    const std::vector<std::string> sections(parts.begin(), parts.end() - 1);
    size_t common = 0;
    while (common < open.size() && common < sections.size() && open[common] == sections[common]) {
      ++common;
    }
    for (size_t i = common; i < sections.size(); ++i) {
      if (i == 0) out << "\n";
      out << std::string(2 * i, ' ') << sections[i] << ":\n";
    }
    open = sections;
    out << std::string(2 * sections.size(), ' ') << parts.back() << ": " << Writer{}(field);
    auto c = comments.find(key);
    if (c != comments.end()) out << "  # " << c->second;
    out << "\n";
  });
  return out.str();
}

}  // namespace capsule::robot
