// The mission's configuration and its outcome, as values (mission.h runs it). Every
// position is the robot centre (axle midpoint) in the map frame W, z up, metres;
// energies are joules of the battery (simulation) or of the cost model (plan) or of the
// optimizer's power model.
//
// Comparisons, both priced by the planner's cost model on the same lattice, so that
// they are like for like with the plan:
//   pure flight    take off at the start, fly, land at the goal (MissionResult's
//                  pure_flight_total);
//   pure rolling   the same search with take-off edges removed (LatticeOptions::fly =
//                  false); none when the wheels alone cannot reach the goal.
// Mission efficiency, the paper's "comprehensive efficiency" carried from powers to a
// whole mission: the energy saved by rolling where possible against flying all the way,
//   eta_mission = 1 - E_hybrid / E_pure_flight
// with E_hybrid the plan's energy (like for like); the summary also gives it with the
// simulated energy in place of the plan's, and the paper's own power form
// 1 - P_wheel / P_air from the mean powers simulated in wheel and air mode.
//
// Outcomes are values: a status and a one-line message; the stages that ran keep their
// results so that a failed mission can still be reported.
#pragma once

#include <array>
#include <optional>
#include <string>
#include <vector>

#include "capsule/control/onboard.h"
#include "capsule/control/trajectory_follower.h"
#include "capsule/formats/arrival.h"
#include "capsule/formats/plan.h"
#include "capsule/formats/trajectory.h"
#include "capsule/ocp/refine.h"
#include "capsule/planner/mission.h"
#include "capsule/report/time_plot.h"

namespace capsule::mission {

struct MissionConfig {
  std::string map_path;
  std::vector<double> start, goal;    // 2 or 3 coordinates (planner/mission.h)
  std::string planner = "lattice";
  std::optional<double> planner_time_limit_s;
  std::string out_dir = "out/mission";
  double rate_hz = 50;                // setpoint stream of trajectory.json
  unsigned seed = 1;                  // sensor noise of the simulation
  bool compare_pure_rolling = true;
  bool write_report = true;
};

enum class MissionStatus {
  kCompleted,         // planned, refined, flown to the end without a crash, ending at the goal
  kBadInput,          // map, endpoints, planner name, output folder
  kNoPath,            // the planner found no path
  kBattery,           // the plan needs more than the battery's usable energy
  kPlanInfeasible,    // the optimizer says the plan cannot be flown (robot limits)
  kRefineFailed,      // a segment's solve failed
  kSimulationFailed,  // crashed or did not reach the end
  kStoppedShort,      // flown to the end of the clock, but the robot stopped away from the
                      // plan's goal (formats/arrival.h: farther than the tolerance)
  kReportFailed,      // gnuplot/cairo could not draw
  kWriteFailed,       // an output file could not be written (the old one is unchanged)
};
const char* ToString(MissionStatus status);

// Paths of what was written (empty when not written).
struct MissionFiles {
  std::string plan_json, plan_png, trajectory_json, log_csv, time_plots_png, tracking_png, report_html;
};

struct StageTime {
  std::string stage;   // "plan", "refine", "simulate", "report"
  double wall_s = 0;
};

struct MissionOutcome {
  MissionStatus status = MissionStatus::kBadInput;
  std::string message;                       // one line for people
  MissionConfig config;
  std::string robot_name;
  std::optional<planner::MissionResult> plan;
  std::optional<formats::PlanTotal> pure_rolling;   // empty: not possible (or not asked)
  bool pure_rolling_checked = false;
  std::optional<ocp::RefineResult> refine;
  std::optional<formats::Trajectory> trajectory;  // what trajectory.json holds (the simulation flew it)
  std::optional<control::TrajectoryRun> run;
  std::optional<formats::Arrival> arrival;        // the run's last position against the plan's goal
  std::array<control::ModeTotals, formats::kOnboardModeCount> sim_modes{};  // simulated, per onboard mode
  std::vector<double> plan_segment_energy_j;  // per plan segment (cost model)
  MissionFiles files;
  std::vector<StageTime> stages;
  std::optional<report::TimeFigure> time_figure;
  std::optional<report::TimeFigure> tracking_figure;   // error over time (TrackingRecorder)
  double tracking_max_m = 0;                             // largest error counted by the RMSEs

  double PlanEnergyJ() const;                 // 0 without a plan
  double SimulatedEnergyJ() const;            // 0 without a run
  // 1 - E / E_pure_flight; empty without a pure flight.
  std::optional<double> EfficiencyAgainstFlight(double energy_j) const;
  // 1 - P_wheel / P_air from the simulated mean powers; empty unless both modes ran.
  std::optional<double> PowerEfficiency() const;
  // The closing summary: energy by mode, duration, comparisons, efficiency, tracking,
  // files.
  std::string Summary() const;
};

}  // namespace capsule::mission
