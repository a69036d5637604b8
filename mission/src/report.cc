#include "capsule/mission/report.h"

#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "capsule/formats/output_file.h"
#include "html.h"
#include "text.h"

namespace capsule::mission {
namespace {

using html::Escape;
using html::Figure;
using html::Table;

std::string Pct(double v) { return Fixed(100 * v, 1) + " %"; }

std::string Point(const Eigen::Vector3d& p) {
  return "(" + Fixed(p.x(), 2) + ", " + Fixed(p.y(), 2) + ", " + Fixed(p.z(), 2) + ")";
}

// The page up to its first section: title, status, what was run and the outcome's message.
void PageHead(const MissionOutcome& o, std::ostream& os) {
  const bool ok = o.status == MissionStatus::kCompleted;
  const std::string map_name = std::filesystem::path(o.config.map_path).filename().string();
  os << "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\n<title>capsule mission: "
     << Escape(map_name) << "</title>\n<style>" << html::kReportStyle << "</style></head><body>\n";
  os << "<h1>Mission on " << Escape(map_name) << " <span class=\"status " << (ok ? "ok" : "bad") << "\">"
     << ToString(o.status) << "</span></h1>\n";
  os << "<p class=\"sub\">capsule mission: map <code>" << Escape(o.config.map_path) << "</code>, start "
     << Coords(o.config.start) << " to goal " << Coords(o.config.goal) << " m (map frame, z up), robot "
     << Escape(o.robot_name) << ", planner " << Escape(o.config.planner) << ". Planned, refined into a dynamically "
     << "feasible trajectory (Ipopt), then flown by the onboard controllers in the closed-loop simulator.</p>\n";
  if (!o.message.empty()) os << "<p class=\"missing\">" << Escape(o.message) << "</p>\n";
}

// Headline figures: energies of plan, optimizer and simulation beside the pure flight and
// pure rolling, and the efficiencies.
void SummarySection(const MissionOutcome& o, std::ostream& os) {
  const bool planned = o.plan && o.plan->plan.status == formats::PlanStatus::kSolved;
  const bool refined = o.refine && !o.refine->failure;
  os << "<h2>Summary</h2>\n";
  std::vector<std::vector<std::string>> rows;
  auto dash = std::string("&ndash;");
  if (planned) {
    const auto& t = o.plan->plan.total;
    rows.push_back({"plan (cost model)", Fixed(t.energy_j, 1), Fixed(t.duration_s, 1), Fixed(t.length_m, 2), "1.00"});
    if (refined) {
      rows.push_back({"refined trajectory (optimizer's prediction)", Fixed(o.refine->trajectory.predicted_energy_j, 1),
                      Fixed(o.refine->trajectory.duration_s, 1), dash,
                      Fixed(o.refine->trajectory.predicted_energy_j / t.energy_j, 2)});
    }
    if (o.run) {
      rows.push_back({"closed-loop simulation (battery)", Fixed(o.run->energy_j, 1), Fixed(o.run->duration_s, 1), dash,
                      Fixed(o.run->energy_j / t.energy_j, 2)});
    }
    if (o.plan->pure_flight_total) {
      const auto& f = *o.plan->pure_flight_total;
      rows.push_back({"pure flight: take off at the start, fly, land at the goal (cost model)", Fixed(f.energy_j, 1),
                      Fixed(f.duration_s, 1), Fixed(f.length_m, 2), Fixed(f.energy_j / t.energy_j, 2)});
    } else {
      rows.push_back({"pure flight: no room to fly from start to goal", "not possible", dash, dash, dash});
    }
    if (o.pure_rolling_checked) {
      if (o.pure_rolling) {
        rows.push_back({"pure rolling: wheels all the way (cost model)", Fixed(o.pure_rolling->energy_j, 1),
                        Fixed(o.pure_rolling->duration_s, 1), Fixed(o.pure_rolling->length_m, 2),
                        Fixed(o.pure_rolling->energy_j / t.energy_j, 2)});
      } else {
        rows.push_back({"pure rolling: no path on wheels alone", "not possible", dash, dash, dash});
      }
    }
  }
  os << Table({"what", "energy (J)", "duration (s)", "length (m)", "energy / plan"}, rows);
  std::vector<std::vector<std::string>> eff;
  if (planned) {
    if (const auto e = o.EfficiencyAgainstFlight(o.PlanEnergyJ())) {
      eff.push_back({"mission efficiency 1 &minus; E<sub>hybrid</sub> / E<sub>pure flight</sub>, plan energy", Pct(*e)});
    }
    if (o.run) {
      if (const auto e = o.EfficiencyAgainstFlight(o.SimulatedEnergyJ())) {
        eff.push_back({"same, with the simulated hybrid energy", Pct(*e)});
      }
    }
  }
  if (planned && o.plan->plan.battery) {
    const formats::PlanBattery& b = *o.plan->plan.battery;
    eff.push_back({"battery: usable energy above the " + Fixed(100 * b.reserve_fraction, 0) + " % reserve (of " +
                       Fixed(b.capacity_energy_j / 1000, 1) + " kJ)",
                   Fixed(b.usable_energy_j / 1000, 1) + " kJ"});
    eff.push_back({"battery: state of charge at the goal (plan)", Pct(b.state_of_charge_end)});
    if (b.missing_energy_j > 0) eff.push_back({"battery: energy missing", Fixed(b.missing_energy_j, 1) + " J"});
  }
  if (const auto e = o.PowerEfficiency()) {
    eff.push_back({"paper's comprehensive efficiency 1 &minus; P<sub>wheel</sub> / P<sub>air</sub> (simulated mean powers)",
                   Pct(*e)});
  }
  if (o.run) {
    eff.push_back({"tracking: position RMSE in the air", Fixed(o.run->air_position_rmse_m, 3) + " m"});
    eff.push_back({"tracking: position RMSE on wheels (plane)", Fixed(o.run->wheel_position_rmse_m, 3) + " m"});
    eff.push_back({"flight completed / crashed", std::string(o.run->completed ? "yes" : "no") + " / " +
                                                     (o.run->crashed ? "yes" : "no")});
  }
  if (!eff.empty()) os << Table({"figure", "value"}, eff);
  os << "<p class=\"note\">The pure flight and pure rolling are priced by the planner's cost model on the same "
        "lattice as the plan, so the mission efficiency compares like with like; it is the paper's "
        "&ldquo;comprehensive efficiency&rdquo; (there 1 &minus; P<sub>ground</sub>/P<sub>air</sub> of mean powers) "
        "carried to a whole mission: the share of the all-flight energy that rolling where possible saves.</p>\n";
}

// The plan over the map and the time plots of the simulated flight.
void FigureSections(const MissionOutcome& o, std::ostream& os) {
  os << "<h2>The path</h2>\n";
  os << Figure(o.files.plan_png, "plan over the map",
               "Top: the map seen from above (green: ground the robot can roll on, red: too steep or a step, grey: "
               "no ground; brighter is higher) with the planned path: <b>blue</b> rolling, <b>orange</b> flying; "
               "take-off &#9650; and landing &#9660; in magenta, start &#9679;, goal &#9632;. Bottom: side view, the "
               "robot centre's height along the path with the ground under it.");
  os << "<h2>The simulated flight over time</h2>\n";
  os << Figure(o.files.time_plots_png, "time plots of the closed-loop flight",
               "The refined trajectory flown by the onboard controllers (400 Hz) in the closed-loop simulator. "
               "Panels, top to bottom: the onboard mode manager's state (0 wheel, 1 transition, 2 takeoff, 3 air, "
               "4 landing); speed of the centre of mass; its altitude; the two rotor thrusts; the rotor "
               "tilts (in the air only: on the ground the servos drive the wheels); body pitch; electrical power "
               "(log scale: about 5 W rolling, about 480 W flying); cumulative energy in each onboard mode.");
}

// Simulated energy by onboard mode.
void ModeSection(const MissionOutcome& o, std::ostream& os) {
  os << "<h2>Simulated energy by onboard mode</h2>\n";
  double t_total = 0, e_total = 0;
  for (const auto& t : o.sim_modes) {
    t_total += t.time_s;
    e_total += t.energy_j;
  }
  std::vector<std::vector<std::string>> rows;
  for (int m = 0; m < formats::kOnboardModeCount; ++m) {
    const auto& t = o.sim_modes[m];
    if (t.time_s <= 0) continue;
    rows.push_back({formats::ToString(static_cast<formats::Mode>(m)), Fixed(t.time_s, 2), Fixed(t.energy_j / t.time_s, 1),
                    Fixed(t.energy_j, 1), e_total > 0 ? Fixed(100 * t.energy_j / e_total, 1) + " %" : "&ndash;"});
  }
  rows.push_back({"<b>total</b>", Fixed(t_total, 2), "", Fixed(e_total, 1), "100.0 %"});
  os << Table({"onboard mode", "time (s)", "mean power (W)", "energy (J)", "share"}, rows);
  os << "<p class=\"note\">Onboard modes are the mode manager's states: <i>transition</i> brings the rotors "
        "vertical on the ground before take-off; <i>takeoff</i> ramps the thrust until lift-off.</p>\n";
}

// The plan's segments and the planner's statistics.
void PlanSection(const MissionOutcome& o, std::ostream& os) {
  const formats::Plan& p = o.plan->plan;
  os << "<h2>Plan and planner</h2>\n";
  std::vector<std::vector<std::string>> rows;
  for (size_t i = 0; i < p.segments.size(); ++i) {
    const auto& s = p.segments[i];
    rows.push_back({std::to_string(i) + " " + formats::ToString(s.mode), Fixed(s.energy_j, 1), Fixed(s.duration_s, 2),
                    Fixed(s.length_m, 2), Point(s.waypoints.front()), Point(s.waypoints.back()),
                    std::to_string(s.waypoints.size())});
  }
  os << Table({"segment", "energy (J)", "duration (s)", "length (m)", "from (m)", "to (m)", "waypoints"}, rows);
  std::vector<std::vector<std::string>> stats = {
      {"planner", Escape(p.planner)},
      {"planning time (wall)", Fixed(p.planning_time_s, 3) + " s"},
      {"objective J = energy + time weight &times; duration", Fixed(p.objective, 1)}};
  if (p.planner == "lattice") {
    stats.push_back({"lattice nodes expanded", std::to_string(o.plan->search.expanded)});
    stats.push_back({"lattice nodes reached", std::to_string(o.plan->search.reached)});
    stats.push_back({"search memory (estimate)", Fixed(o.plan->search.memory_bytes / 1048576.0, 1) + " MiB"});
  }
  std::vector<std::vector<std::string>> history;
  if (o.plan->sampling) {
    const planner::SamplingResult& r = *o.plan->sampling;
    const double limit = o.config.planner_time_limit_s.value_or(planner::SamplingOptions{}.time_limit_s);
    stats.push_back({"OMPL outcome", planner::ToString(r.status)});
    stats.push_back({"time limit (the mission and the pure-flight comparison together)",
                     Fixed(limit, 2) + " s" + (o.config.planner_time_limit_s ? "" : " (default)")});
    stats.push_back({"time used by the OMPL solve (search and refinement, wall)",
                     Fixed(r.time_s, 3) + " s, of which refinement " + Fixed(r.refine_s, 3) + " s"});
    stats.push_back({"first solution after",
                     r.first_solution_s ? Fixed(*r.first_solution_s, 3) + " s" : std::string("none")});
    if (r.search_cost) stats.push_back({"objective J of the search's path", Fixed(*r.search_cost, 1)});
    stats.push_back({"objective J after the refinement of wheel runs", Fixed(r.cost, 1)});
    stats.push_back({"iterations", std::to_string(r.iterations)});
    stats.push_back({"refinement: motions evaluated", std::to_string(r.refine_evaluations)});
    // Best cost over time, at most 10 of the improvements (the first and the last kept).
    const size_t n = r.history.size();
    for (size_t k = 0; k < n && k < 10; ++k) {
      const size_t i = n <= 10 ? k : (k * (n - 1)) / 9;
      history.push_back({Fixed(r.history[i].first, 3), Fixed(r.history[i].second, 1)});
    }
  }
  os << Table({"planner statistic", "value"}, stats);
  if (!history.empty()) {
    os << "<p>Best objective J over the OMPL search (" << o.plan->sampling->history.size() << " improvements):</p>"
       << Table({"time (s)", "best J"}, history);
  }
  os << "<p class=\"note\">J is the planner's objective: energy plus a time weight times duration (docs/planner.md). "
        "The plan's J above also counts the shortening of its segments after the search.</p>\n";
}

// The optimizer's statistics per segment.
void OptimizerSection(const MissionOutcome& o, std::ostream& os) {
  os << "<h2>Optimizer (Ipopt) per segment</h2>\n";
  std::vector<std::vector<std::string>> rows;
  for (const auto& s : o.refine->trajectory.segments) {
    rows.push_back({std::to_string(s.index) + " " + formats::ToString(s.mode), Fixed(s.t0_s, 2), Fixed(s.hold_s, 2),
                    Fixed(s.duration_s, 2), Fixed(s.predicted_energy_j, 1), ocp::ToString(s.status),
                    std::to_string(s.iterations), Fixed(s.solve_time_s, 2), std::to_string(s.variables),
                    std::to_string(s.constraints)});
  }
  os << Table({"segment", "start (s)", "hold (s)", "duration (s)", "predicted energy (J)", "status", "iterations",
               "solve time (s)", "variables", "constraints"},
              rows);
  os << "<p class=\"note\">Start is the segment's start on the trajectory clock; hold is the fixed transition and "
        "spin-up before a take-off (the onboard's own transitional state), included in its energy.</p>\n";
  if (o.refine->failure) os << "<p class=\"missing\">" << Escape(o.refine->failure->message) << "</p>\n";
}

// a / b - 1 in per cent, a dash when b is not positive.
std::string PercentOrDash(double a, double b) {
  return b > 0 ? Fixed(100 * (a / b - 1), 1) + " %" : std::string("&ndash;");
}

// The plan's state of charge at the end of segment i, a dash when it has none.
std::string SocAfter(const MissionOutcome& o, size_t i) {
  const auto& segs = o.plan->plan.segments;
  if (i >= segs.size() || !segs[i].state_of_charge_end) return "&ndash;";
  return Fixed(100 * *segs[i].state_of_charge_end, 1) + " %";
}

// Simulated tracking error and energy per segment.
void TrackingSection(const MissionOutcome& o, std::ostream& os) {
  os << "<h2>Simulated tracking and energy per segment</h2>\n";
  std::vector<std::vector<std::string>> rows;
  for (size_t i = 0; i < o.run->segments.size() && i < o.refine->trajectory.segments.size(); ++i) {
    const auto& r = o.run->segments[i];
    const auto& s = o.refine->trajectory.segments[i];
    const double planned_j = i < o.plan_segment_energy_j.size() ? o.plan_segment_energy_j[i] : 0;
    rows.push_back({std::to_string(i) + " " + formats::ToString(s.mode),
                    r.samples > 0 ? Fixed(r.position_rmse_m, 3) : std::string("&ndash;"), std::to_string(r.samples),
                    Fixed(planned_j, 1), Fixed(s.predicted_energy_j, 1), Fixed(r.energy_j, 1),
                    PercentOrDash(planned_j, s.predicted_energy_j), PercentOrDash(planned_j, r.energy_j),
                    PercentOrDash(r.energy_j, s.predicted_energy_j), SocAfter(o, i)});
  }
  os << Table({"segment", "position RMSE (m)", "samples", "planned (J)", "predicted (J)", "simulated (J)",
               "planned vs predicted", "planned vs simulated", "simulated vs predicted",
               "state of charge at the end (plan)"},
              rows);
  os << Figure(o.files.tracking_png, "tracking error over time",
               "Top: distance of the robot centre (axle midpoint, from the onboard's pose estimate in the log) from "
               "the setpoint in force, by what is being "
               "flown: <i>rolling</i>, wheel setpoints on the wheels (in the ground plane, as the RMSE counts it); "
               "<i>flying</i>, take-off and air setpoints in the air (3-D); <i>onboard's own</i>, the stretches "
               "the onboard flies by its own laws (transition, spin-up, landing descent: 3-D, not in the RMSE). "
               "Largest counted error: " +
                   Fixed(o.tracking_max_m, 3) +
                   " m. Bottom: how long the trajectory clock tau has waited so far, simulation time t minus tau: "
                   "it steps up while the clock waits for the onboard to lift off and to touch down, and after the "
                   "last setpoint (the flight goes on for 1 s).");
  os << "<p class=\"note\">Position error: the axle midpoint against the setpoint's, in the air over take-off and "
        "cruise setpoints while the onboard flies (the landing descent is the onboard's own law, so it has no "
        "samples), on wheels in the ground plane. Energy: the simulated battery's, per segment of the setpoint "
        "in effect.</p>\n";
}

// Stage wall times and the files written.
void RunSection(const MissionOutcome& o, std::ostream& os) {
  os << "<h2>Run</h2>\n";
  std::vector<std::vector<std::string>> rows;
  for (const auto& s : o.stages) rows.push_back({s.stage, Fixed(s.wall_s, 2)});
  os << Table({"stage", "wall time (s)"}, rows);
  const std::pair<const char*, const std::string*> files[] = {
      {"plan (plan.json, docs/planner.md)", &o.files.plan_json},
      {"plan picture", &o.files.plan_png},
      {"trajectory (trajectory.json, docs/ocp.md)", &o.files.trajectory_json},
      {"simulation log (flight-log CSV, docs/formats.md)", &o.files.log_csv},
      {"time plots", &o.files.time_plots_png},
      {"tracking error plot", &o.files.tracking_png}};
  std::vector<std::vector<std::string>> frows;
  for (const auto& [what, path] : files) {
    if (!path->empty()) frows.push_back({what, "<code>" + Escape(std::filesystem::path(*path).filename().string()) + "</code>"});
  }
  os << "<p>Written beside this page:</p>" << Table({"file", "name"}, frows);
}

}  // namespace

std::string ReportHtml(const MissionOutcome& o) {
  std::ostringstream os;
  PageHead(o, os);
  SummarySection(o, os);
  FigureSections(o, os);
  if (o.run) ModeSection(o, os);
  if (o.plan && o.plan->plan.status == formats::PlanStatus::kSolved) PlanSection(o, os);
  if (o.refine) OptimizerSection(o, os);
  if (o.run && o.refine) TrackingSection(o, os);
  RunSection(o, os);
  os << "</body></html>\n";
  return os.str();
}

void WriteReportHtml(const MissionOutcome& outcome, const std::string& path) {
  formats::WriteFileAtomically(path, ReportHtml(outcome));
}

}  // namespace capsule::mission
