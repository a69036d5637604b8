#include "capsule/mission/outcome.h"

#include <iomanip>
#include <sstream>
#include <utility>

#include "capsule/formats/enum_names.h"
#include "text.h"

namespace capsule::mission {
namespace {

// The simulated energy by onboard mode, one row a mode that ran, and the total.
void SimulatedModesText(const MissionOutcome& o, std::ostream& os) {
  os << "  simulated energy by onboard mode:\n";
  os << "    mode         time_s  mean_power_w  energy_j\n";
  double t_total = 0, e_total = 0;
  for (int m = 0; m < formats::kOnboardModeCount; ++m) {
    const auto& t = o.sim_modes[m];
    if (t.time_s <= 0) continue;
    t_total += t.time_s;
    e_total += t.energy_j;
    os << "    " << std::left << std::setw(11) << formats::ToString(static_cast<formats::Mode>(m)) << std::right
       << std::setw(8) << std::setprecision(2) << t.time_s << std::setw(14) << t.energy_j / t.time_s
       << std::setw(10) << std::setprecision(1) << t.energy_j << "\n";
  }
  os << "    " << std::left << std::setw(11) << "total" << std::right << std::setw(8) << std::setprecision(2)
     << t_total << std::setw(14) << "" << std::setw(10) << std::setprecision(1) << e_total << "\n";
}

// Plan, optimizer and simulation energies, the pure flight and pure rolling beside the
// plan, and the efficiencies.
void EnergyText(const MissionOutcome& o, std::ostream& os) {
  const formats::Plan& p = o.plan->plan;
  os << "  energy and duration: plan " << std::setprecision(1) << p.total.energy_j << " J, " << p.total.duration_s << " s";
  if (o.refine && !o.refine->failure) {
    os << "; optimizer " << o.refine->trajectory.predicted_energy_j << " J, " << o.refine->trajectory.duration_s << " s";
  }
  if (o.run) os << "; simulated " << o.run->energy_j << " J, " << o.run->duration_s << " s";
  os << "\n";
  if (o.plan->pure_flight_total) {
    os << "  pure flight (take off at the start, fly, land at the goal): " << o.plan->pure_flight_total->energy_j
       << " J, " << o.plan->pure_flight_total->duration_s << " s (" << std::setprecision(2)
       << o.plan->pure_flight_total->energy_j / p.total.energy_j << " x the plan)\n";
  } else {
    os << "  pure flight: not possible\n";
  }
  if (o.pure_rolling_checked) {
    if (o.pure_rolling) {
      os << "  pure rolling: " << std::setprecision(1) << o.pure_rolling->energy_j << " J, " << o.pure_rolling->duration_s
         << " s (" << std::setprecision(2) << o.pure_rolling->energy_j / p.total.energy_j << " x the plan)\n";
    } else {
      os << "  pure rolling: not possible (no path on wheels alone)\n";
    }
  }
  if (const auto eta = o.EfficiencyAgainstFlight(p.total.energy_j)) {
    os << "  mission efficiency 1 - E_hybrid/E_pure_flight: " << std::setprecision(1) << 100 * *eta << " % (plan)";
    if (o.run) {
      if (const auto eta_sim = o.EfficiencyAgainstFlight(o.run->energy_j)) {
        os << ", " << 100 * *eta_sim << " % (simulated hybrid energy)";
      }
    }
    os << "\n";
  }
  if (const auto eta_p = o.PowerEfficiency()) {
    os << "  paper's comprehensive efficiency 1 - P_wheel/P_air (simulated mean powers): " << std::setprecision(2)
       << 100 * *eta_p << " %\n";
  }
}

// Signed relative difference a / b - 1 in per cent, "-" when b is not positive.
std::string PercentOf(double a, double b) { return b > 0 ? Fixed(100 * (a / b - 1), 1) + " %" : std::string("-"); }

// Each segment's energy as planned (cost model), predicted (optimizer) and simulated
// (battery), side by side.
void SegmentEnergyText(const MissionOutcome& o, std::ostream& os) {
  if (!o.refine || !o.run) return;
  const auto& traj = o.refine->trajectory.segments;
  os << "  energy per segment (J; plan against optimizer and simulated):\n";
  os << "    segment        plan  optimizer  simulated  plan/optimizer  plan/simulated\n";
  for (size_t i = 0; i < traj.size() && i < o.run->segments.size() && i < o.plan_segment_energy_j.size(); ++i) {
    const double plan_j = o.plan_segment_energy_j[i], pred_j = traj[i].predicted_energy_j, sim_j = o.run->segments[i].energy_j;
    os << "    " << std::left << std::setw(11) << (std::to_string(i) + " " + formats::ToString(traj[i].mode))
       << std::right << std::setprecision(1) << std::setw(8) << plan_j << std::setw(11) << pred_j << std::setw(11)
       << sim_j << std::setw(16) << PercentOf(plan_j, pred_j) << std::setw(16) << PercentOf(plan_j, sim_j) << "\n";
  }
}

// The plan against the battery: usable energy and the state of charge after each segment.
void BatteryText(const formats::Plan& p, std::ostream& os) {
  if (!p.battery) return;
  const formats::PlanBattery& b = *p.battery;
  os << "  battery: " << std::setprecision(1) << b.usable_energy_j / 1000 << " kJ usable of " << b.capacity_energy_j / 1000
     << " kJ (reserve " << std::setprecision(0) << 100 * b.reserve_fraction << " %); state of charge 100 %";
  for (const auto& s : p.segments) {
    if (s.state_of_charge_end) os << " -> " << std::setprecision(2) << 100 * *s.state_of_charge_end << " %";
  }
  os << " at the goal";
  if (b.missing_energy_j > 0) os << "; " << std::setprecision(1) << b.missing_energy_j << " J missing";
  os << "\n";
}

// The flight's position RMSEs (air only when a flight segment was sampled).
void TrackingText(const MissionOutcome& o, std::ostream& os) {
  long air_samples = 0;
  if (o.refine) {
    for (size_t i = 0; i < o.run->segments.size() && i < o.refine->trajectory.segments.size(); ++i) {
      if (formats::IsFlight(o.refine->trajectory.segments[i].mode)) air_samples += o.run->segments[i].samples;
    }
  }
  os << "  tracking: position RMSE air "
     << (air_samples > 0 ? Fixed(o.run->air_position_rmse_m, 3) + " m" : std::string("- (no flight)")) << ", wheel "
     << std::setprecision(3) << o.run->wheel_position_rmse_m << " m" << (o.run->crashed ? "; CRASHED" : "")
     << (o.run->completed ? "" : "; did not complete") << " (largest " << std::setprecision(3) << o.tracking_max_m
     << " m)\n";
  if (o.arrival) os << "  end: " << o.arrival->Text() << "\n";
}

// The files written, one a line.
void FilesText(const MissionFiles& files, std::ostream& os) {
  const std::pair<const char*, const std::string*> files_list[] = {
      {"plan", &files.plan_json},           {"plan picture", &files.plan_png},
      {"trajectory", &files.trajectory_json}, {"simulation log", &files.log_csv},
      {"time plots", &files.time_plots_png}, {"tracking error", &files.tracking_png},
      {"report", &files.report_html}};
  bool any_file = false;
  for (const auto& [name, path] : files_list) {
    if (path->empty()) continue;
    if (!any_file) os << "  files:\n";
    any_file = true;
    os << "    " << std::left << std::setw(15) << name << std::right << *path << "\n";
  }
}

}  // namespace

constexpr formats::EnumNames<MissionStatus, 10> kMissionStatusNames{{
    {MissionStatus::kCompleted, "completed"}, {MissionStatus::kBadInput, "bad_input"},
    {MissionStatus::kNoPath, "no_path"}, {MissionStatus::kBattery, "battery"},
    {MissionStatus::kPlanInfeasible, "plan_infeasible"}, {MissionStatus::kRefineFailed, "refine_failed"},
    {MissionStatus::kSimulationFailed, "simulation_failed"}, {MissionStatus::kStoppedShort, "stopped_short"},
    {MissionStatus::kReportFailed, "report_failed"}, {MissionStatus::kWriteFailed, "write_failed"}}};

const char* ToString(MissionStatus status) { return formats::NameOf(kMissionStatusNames, status, "unknown"); }

double MissionOutcome::PlanEnergyJ() const {
  return plan && plan->plan.status == formats::PlanStatus::kSolved ? plan->plan.total.energy_j : 0.0;
}

double MissionOutcome::SimulatedEnergyJ() const { return run ? run->energy_j : 0.0; }

std::optional<double> MissionOutcome::EfficiencyAgainstFlight(double energy_j) const {
  if (!plan || !plan->pure_flight_total || !(plan->pure_flight_total->energy_j > 0)) return std::nullopt;
  return 1 - energy_j / plan->pure_flight_total->energy_j;
}

std::optional<double> MissionOutcome::PowerEfficiency() const {
  const auto& w = sim_modes[static_cast<int>(formats::Mode::kWheel)];
  const auto& a = sim_modes[static_cast<int>(formats::Mode::kAir)];
  if (!(w.time_s > 0) || !(a.time_s > 0)) return std::nullopt;
  return 1 - (w.energy_j / w.time_s) / (a.energy_j / a.time_s);
}

std::string MissionOutcome::Summary() const {
  std::ostringstream os;
  os << std::fixed;
  os << "mission " << config.map_path << " " << Coords(config.start) << " -> " << Coords(config.goal) << ": "
     << ToString(status) << (message.empty() ? "" : " (" + message + ")") << "\n";
  if (run) SimulatedModesText(*this, os);
  if (plan && plan->plan.status == formats::PlanStatus::kSolved) {
    EnergyText(*this, os);
    BatteryText(plan->plan, os);
    SegmentEnergyText(*this, os);
  }
  if (run) TrackingText(*this, os);
  FilesText(files, os);
  return os.str();
}

}  // namespace capsule::mission
