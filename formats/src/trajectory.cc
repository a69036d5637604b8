#include "capsule/formats/trajectory.h"

#include "capsule/formats/output_file.h"
#include "capsule/formats/plan.h"
#include "capsule/formats/file_text.h"

#include <nlohmann/json.hpp>

#include <cmath>
#include <optional>
#include <sstream>

namespace capsule::formats {
namespace {

using nlohmann::json;

// ---- writing -----------------------------------------------------------------------

template <class Vector>
json Vec(const Vector& v) {
  json a = json::array();
  for (int i = 0; i < v.size(); ++i) a.push_back(v[i]);
  return a;
}

json FlightKnotJson(const FlightKnot& k) {
  return {{"t_s", k.t_s},
          {"state", {{"com_position_m", Vec(k.p_WB)},
                     {"velocity_mps", Vec(k.v_WB_W)},
                     {"attitude_wxyz", Vec(k.q_WB)},
                     {"body_rates_rad_s", Vec(k.w_WB_B)},
                     {"thrust_n", Vec(k.thrust_n)},
                     {"tilt_rad", Vec(k.tilt_rad)}}},
          {"input", {{"motor_cmd", Vec(k.motor_cmd)}, {"tilt_cmd_rad", Vec(k.tilt_cmd_rad)}}}};
}

json WheelKnotJson(const WheelKnot& k) {
  return {{"t_s", k.t_s},
          {"state", {{"axle_xy_m", Vec(k.p_WA_xy)},
                     {"yaw_rad", k.yaw_rad},
                     {"pitch_rad", k.pitch_rad},
                     {"servo_rad", Vec(k.servo_rad)},
                     {"speed_mps", k.speed_mps},
                     {"yaw_rate_rad_s", k.yaw_rate_rad_s},
                     {"pitch_rate_rad_s", k.pitch_rate_rad_s},
                     {"slope_rad", k.slope_rad}}},
          {"input", {{"wheel_cmd_rad_s", Vec(k.wheel_cmd_rad_s)}}}};
}

json SegmentJson(const TrajectorySegment& seg) {
  json s;
  s["index"] = seg.index;
  s["mode"] = ToString(seg.mode);
  s["t0_s"] = seg.t0_s;
  s["hold_s"] = seg.hold_s;
  s["duration_s"] = seg.duration_s;
  s["predicted_energy_j"] = seg.predicted_energy_j;
  s["solver"] = {{"status", seg.solver.status},       {"iterations", seg.solver.iterations},
                 {"solve_time_s", seg.solver.solve_time_s}, {"variables", seg.solver.variables},
                 {"constraints", seg.solver.constraints}};
  json knots = json::array();
  if (IsFlight(seg.mode)) {
    for (const FlightKnot& k : seg.flight_knots) knots.push_back(FlightKnotJson(k));
  } else {
    for (const WheelKnot& k : seg.wheel_knots) knots.push_back(WheelKnotJson(k));
  }
  s["knots"] = knots;
  return s;
}

json SetpointJson(const Setpoint& sp) {
  json it = {{"t_s", sp.t_s}, {"mode", ToString(sp.mode)}, {"position_m", Vec(sp.p_WA)},
             {"velocity_mps", Vec(sp.v_W)}, {"yaw_rad", sp.yaw_rad}};
  if (OnWheels(sp.mode)) {
    it["forward_speed_mps"] = sp.forward_speed_mps;
    it["yaw_rate_rad_s"] = sp.yaw_rate_rad_s;
  }
  if (sp.mode != Mode::kWheel) {
    it["attitude_wxyz"] = Vec(sp.q_WB);
    it["thrust_n"] = sp.thrust_n;
    it["body_rates_rad_s"] = Vec(sp.w_WB_B);
  }
  return it;
}

// ---- reading -----------------------------------------------------------------------

// Errors read "<origin>: <key path>: <what>".
class Reader {
 public:
  explicit Reader(std::string origin) : origin_(std::move(origin)) {}

  [[noreturn]] void Fail(const std::string& key, const std::string& what) const {
    throw TrajectoryFileError(origin_ + ": " + key + ": " + what);
  }

  const json& Key(const json& j, const char* name, const std::string& prefix) const {
    if (!j.is_object() || !j.contains(name)) Fail(Path(prefix, name), "missing");
    return j.at(name);
  }

  double Number(const json& j, const std::string& key) const {
    if (!j.is_number()) Fail(key, "expected a number");
    const double v = j.get<double>();
    if (!std::isfinite(v)) Fail(key, "not a finite number");
    return v;
  }

  double Field(const json& j, const char* name, const std::string& prefix) const {
    return Number(Key(j, name, prefix), Path(prefix, name));
  }

  int Integer(const json& j, const char* name, const std::string& prefix) const {
    const json& v = Key(j, name, prefix);
    if (!v.is_number_integer()) Fail(Path(prefix, name), "expected an integer");
    return v.get<int>();
  }

  std::string Text(const json& j, const char* name, const std::string& prefix) const {
    const json& v = Key(j, name, prefix);
    if (!v.is_string()) Fail(Path(prefix, name), "expected a string");
    return v.get<std::string>();
  }

  template <int N>
  Eigen::Matrix<double, N, 1> Array(const json& j, const char* name, const std::string& prefix) const {
    const std::string key = Path(prefix, name);
    const json& a = Key(j, name, prefix);
    if (!a.is_array() || a.size() != N) Fail(key, "expected an array of " + std::to_string(N) + " numbers");
    Eigen::Matrix<double, N, 1> v;
    for (int i = 0; i < N; ++i) v[i] = Number(a[i], key + "[" + std::to_string(i) + "]");
    return v;
  }

  Eigen::Vector4d UnitQuaternion(const json& j, const char* name, const std::string& prefix) const {
    const Eigen::Vector4d q = Array<4>(j, name, prefix);
    if (std::abs(q.norm() - 1) > 1e-3) Fail(Path(prefix, name), "not a unit quaternion");
    return q;
  }

  // A mode name; `allowed` says which modes this key may hold.
  Mode ModeOf(const json& j, const char* name, const std::string& prefix, bool (*allowed)(Mode),
              const char* list) const {
    const std::string key = Path(prefix, name);
    const json& v = Key(j, name, prefix);
    if (!v.is_string()) Fail(key, "expected a mode name");
    const std::optional<Mode> m = ModeFromString(v.get<std::string>());
    if (!m || !allowed(*m)) Fail(key, "unknown mode '" + v.get<std::string>() + "' (" + list + ")");
    return *m;
  }

  static std::string Path(const std::string& prefix, const char* name) {
    return prefix.empty() ? std::string(name) : prefix + "." + name;
  }
  static std::string Item(const std::string& prefix, size_t i) { return prefix + "[" + std::to_string(i) + "]"; }

 private:
  std::string origin_;
};

bool IsSegmentMode(Mode m) { return m != Mode::kTransition && m != Mode::kHold; }
bool IsSetpointMode(Mode m) { return m != Mode::kHold; }
bool IsSwitchMode(Mode m) { return m != Mode::kHold; }

FlightKnot ReadFlightKnot(const Reader& r, const json& k, const std::string& at) {
  FlightKnot f;
  f.t_s = r.Field(k, "t_s", at);
  const json& x = r.Key(k, "state", at);
  const std::string xs = at + ".state";
  f.p_WB = r.Array<3>(x, "com_position_m", xs);
  f.v_WB_W = r.Array<3>(x, "velocity_mps", xs);
  f.q_WB = r.Array<4>(x, "attitude_wxyz", xs);
  f.w_WB_B = r.Array<3>(x, "body_rates_rad_s", xs);
  f.thrust_n = r.Array<2>(x, "thrust_n", xs);
  f.tilt_rad = r.Array<2>(x, "tilt_rad", xs);
  const json& u = r.Key(k, "input", at);
  f.motor_cmd = r.Array<2>(u, "motor_cmd", at + ".input");
  f.tilt_cmd_rad = r.Array<2>(u, "tilt_cmd_rad", at + ".input");
  return f;
}

WheelKnot ReadWheelKnot(const Reader& r, const json& k, const std::string& at) {
  WheelKnot w;
  w.t_s = r.Field(k, "t_s", at);
  const json& x = r.Key(k, "state", at);
  const std::string xs = at + ".state";
  w.p_WA_xy = r.Array<2>(x, "axle_xy_m", xs);
  w.yaw_rad = r.Field(x, "yaw_rad", xs);
  w.pitch_rad = r.Field(x, "pitch_rad", xs);
  w.servo_rad = r.Array<2>(x, "servo_rad", xs);
  w.speed_mps = r.Field(x, "speed_mps", xs);
  w.yaw_rate_rad_s = r.Field(x, "yaw_rate_rad_s", xs);
  w.pitch_rate_rad_s = r.Field(x, "pitch_rate_rad_s", xs);
  w.slope_rad = r.Field(x, "slope_rad", xs);
  w.wheel_cmd_rad_s = r.Array<2>(r.Key(k, "input", at), "wheel_cmd_rad_s", at + ".input");
  return w;
}

TrajectorySegment ReadSegment(const Reader& r, const json& s, size_t i) {
  const std::string at = Reader::Item("segments", i);
  if (!s.is_object()) r.Fail(at, "expected an object");
  TrajectorySegment seg;
  seg.index = s.contains("index") ? r.Integer(s, "index", at) : static_cast<int>(i);
  seg.mode = r.ModeOf(s, "mode", at, IsSegmentMode, "wheel, takeoff, air, landing");
  seg.t0_s = r.Field(s, "t0_s", at);
  seg.hold_s = r.Field(s, "hold_s", at);
  seg.duration_s = r.Field(s, "duration_s", at);
  seg.predicted_energy_j = r.Field(s, "predicted_energy_j", at);
  if (s.contains("solver")) {
    const json& v = s["solver"];
    const std::string vs = at + ".solver";
    seg.solver.status = r.Text(v, "status", vs);
    seg.solver.iterations = r.Integer(v, "iterations", vs);
    seg.solver.solve_time_s = r.Field(v, "solve_time_s", vs);
    seg.solver.variables = r.Integer(v, "variables", vs);
    seg.solver.constraints = r.Integer(v, "constraints", vs);
  }
  if (s.contains("knots")) {
    const json& knots = s["knots"];
    if (!knots.is_array()) r.Fail(at + ".knots", "expected an array");
    for (size_t k = 0; k < knots.size(); ++k) {
      const std::string ks = Reader::Item(at + ".knots", k);
      if (IsFlight(seg.mode)) {
        seg.flight_knots.push_back(ReadFlightKnot(r, knots[k], ks));
      } else {
        seg.wheel_knots.push_back(ReadWheelKnot(r, knots[k], ks));
      }
    }
  }
  return seg;
}

Setpoint ReadSetpoint(const Reader& r, const json& it, size_t i) {
  const std::string at = Reader::Item("setpoints.items", i);
  if (!it.is_object()) r.Fail(at, "expected an object");
  Setpoint sp;
  sp.t_s = r.Field(it, "t_s", at);
  sp.mode = r.ModeOf(it, "mode", at, IsSetpointMode, "wheel, transition, takeoff, air, landing");
  sp.p_WA = r.Array<3>(it, "position_m", at);
  sp.v_W = r.Array<3>(it, "velocity_mps", at);
  sp.yaw_rad = r.Field(it, "yaw_rad", at);
  if (OnWheels(sp.mode)) {
    sp.forward_speed_mps = r.Field(it, "forward_speed_mps", at);
    sp.yaw_rate_rad_s = r.Field(it, "yaw_rate_rad_s", at);
  }
  if (IsFlight(sp.mode) || it.contains("attitude_wxyz")) {
    sp.q_WB = r.UnitQuaternion(it, "attitude_wxyz", at);
    sp.thrust_n = r.Field(it, "thrust_n", at);
    sp.w_WB_B = r.Array<3>(it, "body_rates_rad_s", at);
  } else if (sp.mode == Mode::kTransition) {
    sp.q_WB = Eigen::Vector4d(std::cos(sp.yaw_rad / 2), 0, 0, std::sin(sp.yaw_rad / 2));
  }
  return sp;
}

}  // namespace

void CheckTrajectorySequence(const Trajectory& t, const std::string& origin) {
  auto fail = [&origin](const std::string& where, const std::string& what) {
    throw TrajectoryFileError(origin + ": " + where + ": " + what);
  };
  for (size_t k = 0; k < t.setpoints.size(); ++k) {
    if (t.setpoints[k].p_WA.cwiseAbs().maxCoeff() > kMaxCoordinate_m) {
      std::ostringstream s;
      s << "lies beyond " << kMaxCoordinate_m << " m";
      fail("setpoints.items[" + std::to_string(k) + "].position_m", s.str());
    }
  }
  const std::vector<TrajectorySegment>& segs = t.segments;
  if (segs.empty()) return;
  std::vector<int> setpoints_in(segs.size(), 0);
  for (const Setpoint& sp : t.setpoints) ++setpoints_in[static_cast<size_t>(sp.segment)];
  for (size_t i = 0; i < segs.size(); ++i) {
    const std::string where = "segments[" + std::to_string(i) + "] (" + ToString(segs[i].mode) + ")";
    // No rule for the first and the last mode: a trajectory may be a piece of a
    // mission (an air-first one starts in the air).
    if (segs[i].hold_s < 0 || segs[i].duration_s < 0) fail(where, "negative hold_s or duration_s");
    if (i > 0) {
      const TrajectorySegment& before = segs[i - 1];
      if (!SegmentModeMayFollow(before.mode, segs[i].mode)) {
        fail(where, std::string("cannot follow ") + ToString(before.mode) +
                        " (the order is wheel, takeoff, air, landing, wheel)");
      }
      const double gap_s = (segs[i].t0_s - segs[i].hold_s) - (before.t0_s + before.duration_s);
      if (!(std::abs(gap_s) <= kSegmentJoinTolerance_s)) {
        std::ostringstream s;
        s << "starts " << gap_s << " s after segments[" << i - 1 << "] ends (tolerance " << kSegmentJoinTolerance_s
          << " s)";
        fail(where, s.str());
      }
    }
    if (setpoints_in[i] == 0) {
      std::ostringstream s;
      s << "holds no setpoint: " << segs[i].hold_s + segs[i].duration_s << " s at " << t.rate_hz
        << " Hz (the setpoint rate must be at least 1 / the shortest segment's duration)";
      fail(where, s.str());
    }
  }
}

void LabelSetpointSegments(Trajectory* trajectory) {
  const std::vector<TrajectorySegment>& segs = trajectory->segments;
  size_t seg = 0;
  for (Setpoint& sp : trajectory->setpoints) {
    while (seg + 1 < segs.size() && sp.t_s >= segs[seg].t0_s + segs[seg].duration_s - 1e-9) ++seg;
    sp.segment = static_cast<int>(seg);
  }
}

std::string TrajectoryToJsonText(const Trajectory& t) {
  json j;
  j["format"] = "capsule-trajectory";
  j["version"] = 1;
  j["robot"] = t.robot;
  j["map"] = t.map;
  j["status"] = t.status;
  j["predicted_energy_j"] = t.predicted_energy_j;
  j["duration_s"] = t.duration_s;
  json segs = json::array();
  for (const TrajectorySegment& seg : t.segments) segs.push_back(SegmentJson(seg));
  j["segments"] = segs;
  json items = json::array();
  for (const Setpoint& sp : t.setpoints) items.push_back(SetpointJson(sp));
  j["setpoints"] = {{"rate_hz", t.rate_hz}, {"items", items}};
  json switches = json::array();
  for (const ModeSwitch& s : t.mode_switches) switches.push_back({{"t_s", s.t_s}, {"to", ToString(s.to)}});
  j["mode_switches"] = switches;
  return j.dump(1) + "\n";
}

Trajectory TrajectoryFromJsonText(const std::string& text, const std::string& origin) {
  if (text.size() > kMaxTrajectoryFileBytes) {
    throw TrajectoryFileError(origin + ": " + TooLargeText(text.size(), kMaxTrajectoryFileBytes, "a trajectory.json"));
  }
  const Reader r(origin);
  json j;
  try {
    j = json::parse(text);
  } catch (const json::exception& e) {  // parse_error, and out_of_range for a number too large
    throw TrajectoryFileError(origin + ": not valid JSON: " + e.what());
  }
  if (!j.is_object()) throw TrajectoryFileError(origin + ": expected a JSON object");
  if (!j.contains("format") || j["format"] != "capsule-trajectory") r.Fail("format", "expected \"capsule-trajectory\"");
  if (!j.contains("version") || j["version"] != 1) r.Fail("version", "expected 1");
  Trajectory t;
  if (j.contains("robot")) t.robot = r.Text(j, "robot", "");
  if (j.contains("map")) t.map = r.Text(j, "map", "");
  if (j.contains("status")) t.status = r.Text(j, "status", "");
  if (j.contains("segments")) {
    const json& segs = j["segments"];
    if (!segs.is_array()) r.Fail("segments", "expected an array");
    for (size_t i = 0; i < segs.size(); ++i) t.segments.push_back(ReadSegment(r, segs[i], i));
    t.predicted_energy_j = r.Field(j, "predicted_energy_j", "");
    t.duration_s = r.Field(j, "duration_s", "");
  }
  const json& sp = r.Key(j, "setpoints", "");
  if (!sp.is_object()) r.Fail("setpoints", "expected an object");
  t.rate_hz = r.Field(sp, "rate_hz", "setpoints");
  if (!(t.rate_hz > 0)) r.Fail("setpoints.rate_hz", "must be positive");
  const json& items = r.Key(sp, "items", "setpoints");
  if (!items.is_array()) r.Fail("setpoints.items", "expected an array");
  if (items.empty()) r.Fail("setpoints.items", "is empty");
  for (size_t i = 0; i < items.size(); ++i) {
    t.setpoints.push_back(ReadSetpoint(r, items[i], i));
    if (i > 0 && !(t.setpoints[i].t_s > t.setpoints[i - 1].t_s)) {
      r.Fail(Reader::Item("setpoints.items", i) + ".t_s", "not after the previous setpoint's");
    }
  }
  if (!j.contains("segments")) {
    if (j.contains("predicted_energy_j")) t.predicted_energy_j = r.Field(j, "predicted_energy_j", "");
    t.duration_s = j.contains("duration_s") ? r.Field(j, "duration_s", "") : t.setpoints.back().t_s;
  }
  if (j.contains("mode_switches")) {
    const json& sw = j["mode_switches"];
    if (!sw.is_array()) r.Fail("mode_switches", "expected an array");
    for (size_t i = 0; i < sw.size(); ++i) {
      const std::string at = Reader::Item("mode_switches", i);
      t.mode_switches.push_back({r.Field(sw[i], "t_s", at),
                                 r.ModeOf(sw[i], "to", at, IsSwitchMode, "wheel, transition, takeoff, air, landing")});
    }
  }
  LabelSetpointSegments(&t);
  CheckTrajectorySequence(t, origin);
  return t;
}

void WriteTrajectoryFile(const Trajectory& trajectory, const std::string& path) {
  WriteFileAtomically(path, TrajectoryToJsonText(trajectory));
}

Trajectory ReadTrajectoryFile(const std::string& path) {
  const FileText f = ReadFileText(path, kMaxTrajectoryFileBytes);
  if (!f.opened) throw TrajectoryFileError(path + ": cannot be read");
  if (f.too_large) throw TrajectoryFileError(path + ": " + TooLargeText(f.bytes, kMaxTrajectoryFileBytes, "a trajectory.json"));
  return TrajectoryFromJsonText(f.text, path);
}

}  // namespace capsule::formats
