#include "capsule/formats/plan.h"

#include <nlohmann/json.hpp>

#include <cmath>
#include <sstream>

#include "capsule/formats/enum_names.h"
#include "capsule/formats/output_file.h"
#include "capsule/formats/file_text.h"

namespace capsule::formats {
namespace {

constexpr EnumNames<PlanStatus, 2> kPlanStatusNames{{{PlanStatus::kSolved, "solved"}, {PlanStatus::kNoPath, "no_path"}}};

nlohmann::json Point(const Eigen::Vector3d& p) { return nlohmann::json::array({p.x(), p.y(), p.z()}); }

[[noreturn]] void Fail(const std::string& origin, const std::string& what) {
  throw PlanFileError("plan file '" + origin + "': " + what);
}

const nlohmann::json& Key(const nlohmann::json& j, const char* key, const std::string& where,
                          const std::string& origin) {
  if (!j.is_object() || !j.contains(key)) Fail(origin, where + "has no key '" + key + "'");
  return j.at(key);
}

double Number(const nlohmann::json& j, const char* key, const std::string& where, const std::string& origin) {
  const auto& v = Key(j, key, where, origin);
  if (!v.is_number() || !std::isfinite(v.get<double>())) Fail(origin, where + "'" + key + "' is not a finite number");
  return v.get<double>();
}

Eigen::Vector3d ReadPoint(const nlohmann::json& v, const std::string& where, const std::string& origin) {
  if (!v.is_array() || v.size() != 3) Fail(origin, where + "is not an [x, y, z] array");
  Eigen::Vector3d p;
  for (int i = 0; i < 3; ++i) {
    if (!v[i].is_number() || !std::isfinite(v[i].get<double>())) Fail(origin, where + "holds a non-number");
    p[i] = v[i].get<double>();
  }
  return p;
}

PlanTotal ReadTotal(const nlohmann::json& j, const std::string& where, const std::string& origin) {
  PlanTotal t;
  t.energy_j = Number(j, "energy_j", where, origin);
  t.duration_s = Number(j, "duration_s", where, origin);
  t.length_m = Number(j, "length_m", where, origin);
  return t;
}

PlanBattery ReadBattery(const nlohmann::json& j, const std::string& where, const std::string& origin) {
  if (!j.is_object()) Fail(origin, where + "is not an object");
  PlanBattery b;
  b.capacity_energy_j = Number(j, "capacity_energy_j", where, origin);
  b.usable_energy_j = Number(j, "usable_energy_j", where, origin);
  b.reserve_fraction = Number(j, "reserve_fraction", where, origin);
  b.state_of_charge_end = Number(j, "state_of_charge_end", where, origin);
  b.missing_energy_j = Number(j, "missing_energy_j", where, origin);
  return b;
}

PlanSegment ReadSegment(const nlohmann::json& s, const std::string& where, const std::string& origin) {
  PlanSegment seg;
  const auto& mode = Key(s, "mode", where, origin);
  const std::optional<Mode> m = mode.is_string() ? ModeFromString(mode.get<std::string>()) : std::nullopt;
  if (!m || *m == Mode::kTransition || *m == Mode::kHold) {
    Fail(origin, where + "'mode' is " + mode.dump() + ", not wheel, takeoff, air or landing");
  }
  seg.mode = *m;
  seg.energy_j = Number(s, "energy_j", where, origin);
  seg.duration_s = Number(s, "duration_s", where, origin);
  seg.length_m = Number(s, "length_m", where, origin);
  const auto& w = Key(s, "waypoints", where, origin);
  if (!w.is_array() || w.empty()) Fail(origin, where + "'waypoints' is not a non-empty array");
  for (std::size_t k = 0; k < w.size(); ++k) {
    seg.waypoints.push_back(ReadPoint(w[k], where + "waypoint " + std::to_string(k) + " ", origin));
  }
  if (s.contains("state_of_charge_end")) seg.state_of_charge_end = Number(s, "state_of_charge_end", where, origin);
  return seg;
}

std::string PointText(const Eigen::Vector3d& p) {
  std::ostringstream s;
  s << "[" << p.x() << ", " << p.y() << ", " << p.z() << "]";
  return s.str();
}

void CheckSegmentFigures(const PlanSegment& s, const std::string& where, const std::string& origin) {
  if (s.energy_j < 0 || s.duration_s < 0 || s.length_m < 0) {
    Fail(origin, where + "has a negative energy_j, duration_s or length_m");
  }
  for (std::size_t k = 0; k < s.waypoints.size(); ++k) {
    if (s.waypoints[k].cwiseAbs().maxCoeff() > kMaxCoordinate_m) {
      std::ostringstream limit;
      limit << kMaxCoordinate_m;
      Fail(origin, where + "waypoint " + std::to_string(k) + " " + PointText(s.waypoints[k]) +
                       " lies beyond " + limit.str() + " m");
    }
  }
}

}  // namespace

void CheckPlanSequence(const Plan& plan, const std::string& origin) {
  if (plan.status != PlanStatus::kSolved || plan.segments.empty()) return;
  const auto& segs = plan.segments;
  if (!SegmentModeMayStart(segs.front().mode)) {
    Fail(origin, std::string("segment 0 is ") + ToString(segs.front().mode) +
                     ": a plan starts on the ground (wheel, takeoff) or in flight (air)");
  }
  if (!SegmentModeMayEnd(segs.back().mode)) {
    Fail(origin, "segment " + std::to_string(segs.size() - 1) + " is " + ToString(segs.back().mode) +
                     ": a plan ends on the ground (wheel, landing) or in flight (air)");
  }
  for (std::size_t i = 0; i < segs.size(); ++i) {
    const std::string where = "segment " + std::to_string(i) + " (" + ToString(segs[i].mode) + ") ";
    CheckSegmentFigures(segs[i], where, origin);
    if (i == 0) continue;
    const PlanSegment& before = segs[i - 1];
    if (!SegmentModeMayFollow(before.mode, segs[i].mode)) {
      Fail(origin, where + "cannot follow " + ToString(before.mode) +
                       " (the order is wheel, takeoff, air, landing, wheel)");
    }
    const double gap_m = (segs[i].waypoints.front() - before.waypoints.back()).norm();
    if (!(gap_m <= kPlanJoinTolerance_m)) {
      std::ostringstream s;
      s << where << "starts at " << PointText(segs[i].waypoints.front()) << ", " << gap_m
        << " m from where segment " << i - 1 << " ends " << PointText(before.waypoints.back())
        << " (tolerance " << kPlanJoinTolerance_m << " m)";
      Fail(origin, s.str());
    }
  }
}

const char* ToString(PlanStatus status) { return NameOf(kPlanStatusNames, status, "no_path"); }

double PolylineLength(const std::vector<Eigen::Vector3d>& points) {
  double length = 0;
  for (std::size_t k = 1; k < points.size(); ++k) length += (points[k] - points[k - 1]).norm();
  return length;
}

double Plan::EnergyOf(Mode mode) const {
  double e = 0;
  for (const auto& s : segments) {
    if (s.mode == mode) e += s.energy_j;
  }
  return e;
}

std::string PlanToJsonText(const Plan& plan) {
  nlohmann::json segs = nlohmann::json::array();
  for (const auto& s : plan.segments) {
    nlohmann::json w = nlohmann::json::array();
    for (const auto& p : s.waypoints) w.push_back(Point(p));
    segs.push_back({{"mode", ToString(s.mode)},
                    {"energy_j", s.energy_j},
                    {"duration_s", s.duration_s},
                    {"length_m", s.length_m},
                    {"waypoints", w}});
    if (s.state_of_charge_end) segs.back()["state_of_charge_end"] = *s.state_of_charge_end;
  }
  nlohmann::json j = {{"status", ToString(plan.status)},
                      {"planner", plan.planner},
                      {"planning_time_s", plan.planning_time_s},
                      {"pure_flight_time_s", plan.pure_flight_time_s},
                      {"map", plan.map},
                      {"start", Point(plan.start_W)},
                      {"goal", Point(plan.goal_W)},
                      {"objective", plan.objective},
                      {"total",
                       {{"energy_j", plan.total.energy_j},
                        {"duration_s", plan.total.duration_s},
                        {"length_m", plan.total.length_m}}},
                      {"segments", segs}};
  if (plan.battery) {
    const PlanBattery& b = *plan.battery;
    j["battery"] = {{"capacity_energy_j", b.capacity_energy_j},   {"usable_energy_j", b.usable_energy_j},
                    {"reserve_fraction", b.reserve_fraction},     {"state_of_charge_end", b.state_of_charge_end},
                    {"missing_energy_j", b.missing_energy_j}};
  }
  return j.dump(1) + "\n";
}

Plan PlanFromJsonText(const std::string& text, const std::string& origin) {
  if (text.size() > kMaxPlanFileBytes) Fail(origin, TooLargeText(text.size(), kMaxPlanFileBytes, "a plan.json"));
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception& e) {  // parse_error, and out_of_range for a number too large
    Fail(origin, std::string("not JSON: ") + e.what());
  }
  if (!j.is_object()) Fail(origin, "the top level is not an object");
  Plan plan;
  const auto& status = Key(j, "status", "", origin);
  const std::optional<PlanStatus> known =
      status.is_string() ? ValueOf(kPlanStatusNames, status.get<std::string>()) : std::nullopt;
  if (!known) Fail(origin, "'status' is " + status.dump() + ", not " + NameList(kPlanStatusNames, "\"", " or "));
  plan.status = *known;
  if (j.contains("planner")) {
    if (!j["planner"].is_string()) Fail(origin, "'planner' is not a string");
    plan.planner = j["planner"].get<std::string>();
  }
  if (j.contains("planning_time_s")) plan.planning_time_s = Number(j, "planning_time_s", "", origin);
  if (j.contains("pure_flight_time_s")) plan.pure_flight_time_s = Number(j, "pure_flight_time_s", "", origin);
  if (j.contains("map") && j["map"].is_string()) plan.map = j["map"].get<std::string>();
  if (j.contains("start")) plan.start_W = ReadPoint(j["start"], "'start' ", origin);
  if (j.contains("goal")) plan.goal_W = ReadPoint(j["goal"], "'goal' ", origin);
  if (j.contains("objective")) plan.objective = Number(j, "objective", "", origin);
  if (j.contains("total")) plan.total = ReadTotal(j["total"], "'total' ", origin);
  if (j.contains("battery")) plan.battery = ReadBattery(j["battery"], "'battery' ", origin);
  const auto& segs = Key(j, "segments", "", origin);
  if (!segs.is_array()) Fail(origin, "'segments' is not an array");
  for (std::size_t i = 0; i < segs.size(); ++i) {
    plan.segments.push_back(ReadSegment(segs[i], "segment " + std::to_string(i) + " ", origin));
  }
  CheckPlanSequence(plan, origin);
  return plan;
}

void WritePlanFile(const Plan& plan, const std::string& path) { WriteFileAtomically(path, PlanToJsonText(plan)); }

Plan ReadPlanFile(const std::string& path) {
  const FileText f = ReadFileText(path, kMaxPlanFileBytes);
  if (!f.opened) Fail(path, "cannot be opened");
  if (f.too_large) Fail(path, TooLargeText(f.bytes, kMaxPlanFileBytes, "a plan.json"));
  return PlanFromJsonText(f.text, path);
}

}  // namespace capsule::formats
