// A mission plan: the planner's path from start to goal as locomotion segments, with the
// cost model's figures. `capsule plan` writes it to plan.json, the trajectory optimiser
// (ocp) refines it; inside `capsule mission` the value is handed over.
//
// Frames and units: W is the map frame, z up (docs/formats.md). Every position is the
// robot centre A, the axle midpoint, in W [m]; on the ground it is wheel_radius_m above
// the surface. Energies J, durations s, lengths m.
//
// plan.json (one object, keys in SI units):
//   status              "solved" | "no_path"
//   planner             name of the planner that made it ("lattice", "rrtstar", ...)
//   planning_time_s     wall time of the planning itself
//   pure_flight_time_s  wall time of the pure-flight comparison (0 when not run)
//   map                 the map file it was planned on
//   start, goal         [x, y, z], p_WA at the start and the goal
//   objective           J = energy + time_weight x duration (the planner's cost model)
//   total               {energy_j, duration_s, length_m}: sums over the segments
//   segments            in order, each {mode: wheel | takeoff | air | landing,
//                       energy_j, duration_s, length_m, waypoints: [[x, y, z], ...],
//                       state_of_charge_end}: the battery's charge / capacity at the
//                       segment's end (planner/charge.h)
//   battery             {capacity_energy_j, usable_energy_j (above the reserve),
//                       reserve_fraction, state_of_charge_end (at the goal),
//                       missing_energy_j (> 0: the plan needs more than the usable)}
// Consecutive segments share their end and start waypoints.
//
// Reading needs `status` and `segments` (each with every key above, at least one
// waypoint); the other keys (state_of_charge_end, battery among them) are read when present and are 0 or empty otherwise (a plan
// written by hand may leave them out). Every number must be finite.
// A solved plan must also be one the robot can fly as written (CheckPlanSequence): the
// segments in mode order (mode.h, SegmentModeMayFollow), each starting where the one
// before ended (within kPlanJoinTolerance_m), no negative energy, duration or length,
// and every coordinate within kMaxCoordinate_m.
#pragma once

#include <Eigen/Core>

#include <cstddef>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "capsule/formats/input_error.h"
#include "capsule/formats/mode.h"

namespace capsule::formats {

enum class PlanStatus { kSolved, kNoPath };
const char* ToString(PlanStatus status);  // "solved", "no_path"

// One segment: a run of one locomotion mode.
struct PlanSegment {
  Mode mode = Mode::kWheel;  // wheel, takeoff, air or landing
  double energy_j = 0;
  double duration_s = 0;
  double length_m = 0;
  std::vector<Eigen::Vector3d> waypoints;  // p_WA [m], in order
  std::optional<double> state_of_charge_end;  // battery charge / capacity at the end
};

// The length of the polyline through `points` [m]: its straight pieces summed in order
// (0 for fewer than two points).
double PolylineLength(const std::vector<Eigen::Vector3d>& points);

// plan.json's `battery`: the plan against the robot file's battery (planner/charge.h).
struct PlanBattery {
  double capacity_energy_j = 0;    // full to empty at open circuit [J]
  double usable_energy_j = 0;      // full down to the reserve [J]
  double reserve_fraction = 0;     // of the capacity
  double state_of_charge_end = 1;  // at the goal
  double missing_energy_j = 0;     // what the plan needs beyond the usable energy [J]
};

// plan.json's `total`: the segments' figures summed.
struct PlanTotal {
  double energy_j = 0;
  double duration_s = 0;
  double length_m = 0;
};

struct Plan {
  PlanStatus status = PlanStatus::kNoPath;
  std::string planner;
  double planning_time_s = 0;
  double pure_flight_time_s = 0;
  std::string map;
  Eigen::Vector3d start_W = Eigen::Vector3d::Zero();  // p_WA at the start [m]
  Eigen::Vector3d goal_W = Eigen::Vector3d::Zero();   // p_WA at the goal [m]
  double objective = 0;
  PlanTotal total;
  std::vector<PlanSegment> segments;
  std::optional<PlanBattery> battery;

  // Energy of all segments of `mode` [J].
  double EnergyOf(Mode mode) const;
};

// A plan.json that cannot be read or written; what() names the file and the key.
class PlanFileError : public InputError {
 public:
  using InputError::InputError;
};

// How far a segment's first waypoint may lie from the one before's last [m]. The
// planner writes the shared point twice, exactly; a millimetre leaves room for a file
// written by hand and is far below any map's voxel.
constexpr double kPlanJoinTolerance_m = 1e-3;
// The largest |coordinate| of a plan's or a trajectory's point [m]: 1000 km, beyond any
// map, and small enough that every distance between two points stays finite.
constexpr double kMaxCoordinate_m = 1e6;

// The largest plan.json read: a plan across a large map is about 10 kB, each waypoint
// some 60 bytes. A larger file or text is refused (PlanFileError) before it is parsed,
// as the JSON tree of it takes several times its size.
constexpr std::size_t kMaxPlanFileBytes = std::size_t{16} << 20;

// Throws PlanFileError naming `origin`, the segment and the reason when `plan` (solved)
// breaks one of the rules above; a plan that is not solved passes.
void CheckPlanSequence(const Plan& plan, const std::string& origin);

// The text of plan.json: JSON indented by one space a level, then a newline.
std::string PlanToJsonText(const Plan& plan);
// Throws PlanFileError naming `origin` and the offending key.
Plan PlanFromJsonText(const std::string& text, const std::string& origin);
// Writes plan.json atomically (output_file.h); throws OutputError when it cannot.
void WritePlanFile(const Plan& plan, const std::string& path);
Plan ReadPlanFile(const std::string& path);

}  // namespace capsule::formats
