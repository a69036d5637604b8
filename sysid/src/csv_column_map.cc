#include "capsule/sysid/csv_column_map.h"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <fstream>
#include <sstream>

namespace capsule::sysid {
namespace {

enum class Dimension { kNone, kTime, kAngularRate, kAcceleration, kUnit, kLength, kSpeed, kCommand, kForce,
                       kAngle, kVoltage, kCurrent, kPower };
// Which frame names a signal takes: body vectors (FLU, FRD), world vectors (W, NED), the
// attitude (W/FLU, NED/FRD), or none.
enum class FrameKind { kNone, kBody, kWorld, kAttitude };

struct Signal {
  std::string name;
  std::vector<std::string> targets;  // empty: numbered, `prefix` 1..N `suffix`
  Dimension dimension;
  FrameKind frame;
  std::string prefix, suffix;
};

const std::vector<Signal>& Signals() {
  static const std::vector<Signal> kSignals = {
      {"time", {"t_s"}, Dimension::kTime, FrameKind::kNone, "", ""},
      {"mode", {"mode"}, Dimension::kNone, FrameKind::kNone, "", ""},
      {"gyro", {"gyro_x_rad_s", "gyro_y_rad_s", "gyro_z_rad_s"}, Dimension::kAngularRate, FrameKind::kBody, "", ""},
      {"accel", {"accel_x_mps2", "accel_y_mps2", "accel_z_mps2"}, Dimension::kAcceleration, FrameKind::kBody, "", ""},
      {"attitude", {"q_w", "q_x", "q_y", "q_z"}, Dimension::kUnit, FrameKind::kAttitude, "", ""},
      {"position", {"x_m", "y_m", "z_m"}, Dimension::kLength, FrameKind::kWorld, "", ""},
      {"velocity", {"vx_mps", "vy_mps", "vz_mps"}, Dimension::kSpeed, FrameKind::kWorld, "", ""},
      {"motors", {}, Dimension::kCommand, FrameKind::kNone, "motor", "_cmd"},
      {"thrust", {}, Dimension::kForce, FrameKind::kNone, "thrust", "_n"},
      {"servo_cmd", {"servo1_cmd_rad", "servo2_cmd_rad"}, Dimension::kAngle, FrameKind::kNone, "", ""},
      {"servo", {"servo1_rad", "servo2_rad"}, Dimension::kAngle, FrameKind::kNone, "", ""},
      {"servo_rate", {"servo1_rate_rad_s", "servo2_rate_rad_s"}, Dimension::kAngularRate, FrameKind::kNone, "", ""},
      {"wheel_cmd", {"wheel1_cmd_rad_s", "wheel2_cmd_rad_s"}, Dimension::kAngularRate, FrameKind::kNone, "", ""},
      {"battery_v", {"battery_v"}, Dimension::kVoltage, FrameKind::kNone, "", ""},
      {"battery_a", {"battery_a"}, Dimension::kCurrent, FrameKind::kNone, "", ""},
      {"power_w", {"power_w"}, Dimension::kPower, FrameKind::kNone, "", ""},
  };
  return kSignals;
}

struct Unit {
  Dimension dimension;
  const char* name;
  double factor;  // to SI
};

constexpr double kDeg = M_PI / 180.0;
constexpr double kStandardGravity = 9.80665;

// The units a column may be in; the first of each dimension is its SI unit, the default.
const std::vector<Unit>& Units() {
  static const std::vector<Unit> kUnits = {
      {Dimension::kTime, "s", 1.0},        {Dimension::kTime, "ms", 1e-3},
      {Dimension::kTime, "us", 1e-6},      {Dimension::kTime, "ns", 1e-9},
      {Dimension::kAngularRate, "rad/s", 1.0}, {Dimension::kAngularRate, "deg/s", kDeg},
      {Dimension::kAngularRate, "rpm", 2.0 * M_PI / 60.0},
      {Dimension::kAcceleration, "m/s^2", 1.0}, {Dimension::kAcceleration, "g", kStandardGravity},
      {Dimension::kUnit, "1", 1.0},
      {Dimension::kLength, "m", 1.0},      {Dimension::kLength, "cm", 1e-2},
      {Dimension::kLength, "mm", 1e-3},
      {Dimension::kSpeed, "m/s", 1.0},     {Dimension::kSpeed, "cm/s", 1e-2},
      {Dimension::kSpeed, "mm/s", 1e-3},
      {Dimension::kCommand, "1", 1.0},     {Dimension::kCommand, "%", 1e-2},
      {Dimension::kCommand, "us", 1.0},  // PWM pulse width: kept in us, motor_unit says so
      {Dimension::kForce, "N", 1.0},       {Dimension::kForce, "gf", 1e-3 * kStandardGravity},
      {Dimension::kForce, "kgf", kStandardGravity},
      {Dimension::kAngle, "rad", 1.0},     {Dimension::kAngle, "deg", kDeg},
      {Dimension::kVoltage, "V", 1.0},     {Dimension::kVoltage, "mV", 1e-3},
      {Dimension::kCurrent, "A", 1.0},     {Dimension::kCurrent, "mA", 1e-3},
      {Dimension::kCurrent, "cA", 1e-2},
      {Dimension::kPower, "W", 1.0},
  };
  return kUnits;
}

class MapParser {
 public:
  explicit MapParser(const std::string& source) : source_(source) {}

  CsvColumnMap Parse(const std::string& text) {
    out_.path = source_;
    YAML::Node root;
    try {
      root = YAML::Load(text);
    } catch (const YAML::Exception& e) {
      Fail(e.mark.line + 1, "not valid YAML: " + e.msg);
    }
    if (!root.IsMap()) Fail(Line(root), "expected a map of signals (time, gyro, accel, ...; docs/sysid.md)");
    for (const auto& item : root) {
      const std::string key = item.first.as<std::string>();
      const Signal* signal = nullptr;
      for (const Signal& s : Signals()) signal = s.name == key ? &s : signal;
      if (signal == nullptr) Fail(Line(item.first), "unknown signal '" + key + "' (" + SignalList() + ")");
      ReadSignal(*signal, item.second);
    }
    bool has_time = false;
    for (const MappedColumn& c : out_.columns) has_time = has_time || c.target == "t_s";
    if (!has_time) Fail(1, "no `time` entry: the mapping must name the time column");
    return std::move(out_);
  }

 private:
  [[noreturn]] void Fail(int line, const std::string& what) const {
    throw CsvColumnMapError(source_ + ": line " + std::to_string(line) + ": " + what);
  }
  static int Line(const YAML::Node& node) { return node.Mark().line + 1; }

  static std::string SignalList() {
    std::string list;
    for (const Signal& s : Signals()) list += (list.empty() ? "" : ", ") + s.name;
    return list;
  }

  double Number(const YAML::Node& node, const std::string& key) const {
    try {
      const double v = node.as<double>();
      if (std::isfinite(v)) return v;
    } catch (const YAML::Exception&) {
    }
    Fail(Line(node), "'" + key + "' must be a finite number");
  }

  std::vector<std::string> Columns(const Signal& signal, const YAML::Node& entry) const {
    const YAML::Node one = entry["column"], many = entry["columns"];
    if (one && many) Fail(Line(entry), signal.name + ": give `column` or `columns`, not both");
    std::vector<std::string> names;
    if (one) {
      if (!one.IsScalar()) Fail(Line(one), signal.name + ": `column` must be one column name");
      names.push_back(one.as<std::string>());
    } else if (many) {
      if (!many.IsSequence()) Fail(Line(many), signal.name + ": `columns` must be a list of column names");
      for (const auto& n : many) {
        if (!n.IsScalar()) Fail(Line(n), signal.name + ": `columns` must be a list of column names");
        names.push_back(n.as<std::string>());
      }
    } else {
      Fail(Line(entry), signal.name + ": missing `column` (or `columns`)");
    }
    const std::size_t want = signal.targets.size();
    if (want != 0 && names.size() != want) {
      Fail(Line(entry), signal.name + ": " + std::to_string(names.size()) + " columns, it has " +
                            std::to_string(want) + " (" + Joined(signal.targets) + ")");
    }
    if (want == 0 && names.empty()) Fail(Line(entry), signal.name + ": no columns listed");
    return names;
  }

  static std::string Joined(const std::vector<std::string>& v) {
    std::string s;
    for (const auto& x : v) s += (s.empty() ? "" : ", ") + x;
    return s;
  }

  double UnitFactor(const Signal& signal, const YAML::Node& node) {
    std::string accepted;
    const Unit* first = nullptr;
    for (const Unit& u : Units()) {
      if (u.dimension != signal.dimension) continue;
      if (first == nullptr) first = &u;
      accepted += (accepted.empty() ? "" : ", ") + std::string(u.name);
      if (node && node.IsScalar() && node.as<std::string>() == u.name) {
        if (signal.dimension == Dimension::kCommand) {
          out_.motor_unit = std::string(u.name) == "us" ? robot::MotorCommandUnit::kPwmUs
                                                        : robot::MotorCommandUnit::kNormalised;
        }
        return u.factor;
      }
    }
    if (!node) return first->factor;
    Fail(Line(node), signal.name + ": unknown unit '" + (node.IsScalar() ? node.as<std::string>() : "?") +
                         "' (" + accepted + ")");
  }

  // The sign of component k in the project's frame.
  double FrameSign(const Signal& signal, const YAML::Node& node, std::size_t k) const {
    if (!node) return 1.0;
    const std::string frame = node.IsScalar() ? node.as<std::string>() : "?";
    auto flip = [&](std::size_t first_flipped) { return k >= first_flipped ? -1.0 : 1.0; };
    switch (signal.frame) {
      case FrameKind::kBody:
        if (frame == "FLU") return 1.0;
        if (frame == "FRD") return flip(1);
        Fail(Line(node), signal.name + ": unknown frame '" + frame + "' (FLU, FRD)");
      case FrameKind::kWorld:
        if (frame == "W") return 1.0;
        if (frame == "NED") return flip(1);
        Fail(Line(node), signal.name + ": unknown frame '" + frame + "' (W: the project's z-up world, NED)");
      case FrameKind::kAttitude:
        if (frame == "W/FLU") return 1.0;
        if (frame == "NED/FRD") return flip(2);  // (w, x, y, z) -> (w, x, -y, -z)
        Fail(Line(node), signal.name + ": unknown frame '" + frame + "' (W/FLU, NED/FRD)");
      case FrameKind::kNone:
        break;
    }
    Fail(Line(node), signal.name + ": has no frame");
  }

  void ReadSignal(const Signal& signal, const YAML::Node& entry) {
    if (!entry.IsMap()) Fail(Line(entry), signal.name + ": expected {column: ..., unit: ...}");
    for (const auto& kv : entry) {
      const std::string k = kv.first.as<std::string>();
      if (k != "column" && k != "columns" && k != "unit" && k != "frame" && k != "scale" && k != "offset") {
        Fail(Line(kv.first), signal.name + ": unknown key '" + k + "' (column, columns, unit, frame, scale, offset)");
      }
    }
    const std::vector<std::string> names = Columns(signal, entry);
    if (signal.dimension == Dimension::kNone) {
      for (const char* k : {"unit", "frame", "scale", "offset"}) {
        if (entry[k]) Fail(Line(entry[k]), signal.name + ": text column, no `" + std::string(k) + "`");
      }
    }
    const double unit = signal.dimension == Dimension::kNone ? 1.0 : UnitFactor(signal, entry["unit"]);
    const double scale = entry["scale"] ? Number(entry["scale"], "scale") : 1.0;
    const double offset = entry["offset"] ? Number(entry["offset"], "offset") : 0.0;
    if (signal.frame == FrameKind::kNone && entry["frame"]) Fail(Line(entry["frame"]), signal.name + ": has no frame");
    const int line = Line(entry);
    for (std::size_t k = 0; k < names.size(); ++k) {
      for (const MappedColumn& c : out_.columns) {
        if (c.source == names[k]) {
          Fail(line, "column '" + names[k] + "' is mapped twice (also on line " + std::to_string(c.line) + ")");
        }
      }
      MappedColumn c;
      c.source = names[k];
      c.target = signal.targets.empty() ? signal.prefix + std::to_string(k + 1) + signal.suffix : signal.targets[k];
      const double sign = FrameSign(signal, entry["frame"], k);
      c.scale = scale;
      c.offset = offset;
      c.to_si = sign * unit;
      c.line = line;
      out_.columns.push_back(c);
    }
  }

  std::string source_;
  CsvColumnMap out_;
};

}  // namespace

const std::vector<std::string>& CsvColumnMapSignals() {
  static const std::vector<std::string> kNames = [] {
    std::vector<std::string> n;
    for (const Signal& s : Signals()) n.push_back(s.name);
    return n;
  }();
  return kNames;
}

CsvColumnMap ParseCsvColumnMap(const std::string& yaml_text, const std::string& source) {
  return MapParser(source).Parse(yaml_text);
}

CsvColumnMap LoadCsvColumnMap(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw CsvColumnMapError(path + ": cannot open the file");
  std::ostringstream ss;
  ss << in.rdbuf();
  return ParseCsvColumnMap(ss.str(), path);
}

}  // namespace capsule::sysid
