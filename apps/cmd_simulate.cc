// capsule simulate: the closed-loop simulator on built-in scenarios and the paper's table.
#include <iomanip>
#include <iostream>
#include <cmath>
#include <memory>
#include <optional>
#include <sstream>
#include <stdexcept>

#include "capsule/control/scenarios.h"
#include "capsule/control/trajectory_follower.h"
#include "capsule/formats/arrival.h"
#include "capsule/formats/trajectory.h"
#include "capsule/maps/map_models.h"
#include "capsule/mission/sim_adapters.h"
#include "capsule/mission/sim_figures.h"
#include "command.h"
#include "mode_totals_json.h"

namespace capsule::apps {
namespace {

struct SimulateOptions {
  RobotOptions robot;
  std::string scenario;
  std::string log_path;
  std::string png_path;
  unsigned seed = 1;
  bool json = false;
  std::string trajectory_path;
  std::string map_path;
};

nlohmann::json EventsJson(const std::vector<std::pair<double, std::string>>& events);

// What a run writes: the CSV log (--log) and the time plots (--png). Both are written
// atomically and only by Finish(), so a run that fails on the way leaves the old files
// as they were; a file that cannot be written throws formats::OutputError (exit 1).
class RunOutputs {
 public:
  RunOutputs(const std::string& log_path, const std::string& png_path) : png_path_(png_path) {
    if (!log_path.empty()) writer_ = std::make_unique<control::CsvLogWriter>(log_path);
  }
  control::LogSink Sink() {
    return [this](const control::LogRow& row) {
      if (writer_) writer_->Write(row);
      if (!png_path_.empty()) figures_.Add(row);
    };
  }
  void Finish(const std::string& title) {
    if (writer_) writer_->Commit();
    if (png_path_.empty()) return;
    try {
      report::WriteTimeFigurePng(figures_.Figure(title), png_path_);
    } catch (const report::PlotError& e) {
      throw CommandError(kExitFailed, e.what());
    }
  }

 private:
  std::unique_ptr<control::CsvLogWriter> writer_;
  std::string png_path_;
  mission::SimFigureRecorder figures_;
};

// The lines naming the files a run wrote.
void PrintOutputs(const SimulateOptions& opts) {
  if (!opts.log_path.empty()) std::cout << "  log: " << opts.log_path << "\n";
  if (!opts.png_path.empty()) std::cout << "  plots: " << opts.png_path << "\n";
}

// A tracking figure in --json: null when the run's figures are undefined.
nlohmann::json TrackingFigure(const control::TrajectoryRun& run, double value) {
  return run.tracking_undefined_reason.empty() ? nlohmann::json(value) : nlohmann::json(nullptr);
}

nlohmann::json TrajectorySummaryJson(const std::string& path, const formats::Trajectory& tf,
                                     const control::TrajectoryRun& run, const formats::Arrival& arrival) {
  const auto& seg = run.segments;
  nlohmann::json segments = nlohmann::json::array();
  for (size_t i = 0; i < seg.size(); ++i) {
    segments.push_back({{"index", i},
                        {"mode", formats::ToString(tf.segments[i].mode)},
                        {"position_rmse_m", TrackingFigure(run, seg[i].position_rmse_m)},
                        {"energy_j", seg[i].energy_j},
                        {"predicted_energy_j", tf.segments[i].predicted_energy_j}});
  }
  nlohmann::json summary = {
      {"trajectory", path},
      {"completed", run.completed},
      {"crashed", run.crashed},
      {"crash_reason", run.crash_reason},
      {"events", EventsJson(run.events)},
      {"duration_s", run.duration_s},
      {"position_rmse_m",
       {{"air", TrackingFigure(run, run.air_position_rmse_m)}, {"wheel", TrackingFigure(run, run.wheel_position_rmse_m)}}},
      {"energy_j", run.energy_j},
      {"predicted_energy_j", tf.predicted_energy_j},
      {"segments", segments},
      {"reached_end", arrival.reached},
      {"end_m", {arrival.p_end.x(), arrival.p_end.y(), arrival.p_end.z()}},
      {"distance_to_end_m", arrival.distance_m},
      {"arrival_tolerance_m", arrival.tolerance_m}};
  if (!run.tracking_undefined_reason.empty()) summary["tracking_undefined"] = run.tracking_undefined_reason;
  return summary;
}

void PrintTrajectorySummary(const std::string& path, const formats::Trajectory& tf, const control::TrajectoryRun& run,
                            const formats::Arrival& arrival) {
  const bool defined = run.tracking_undefined_reason.empty();
  std::cout << std::fixed << "trajectory " << path << ": " << std::setprecision(1) << run.duration_s << " s simulated"
            << (run.completed ? "" : " (did not complete)") << (run.crashed ? ", CRASHED: " : "") << run.crash_reason
            << "\n";
  for (const auto& [t, what] : run.events) {  // the contact events; lift-offs and landings are the plan's
    if (what == "lift-off" || what.rfind("touch-down", 0) == 0) continue;
    std::cout << "  t = " << std::setprecision(2) << t << " s  " << what << "\n";
  }
  std::cout << "  segment  mode      position_rmse_m  energy_j  predicted_energy_j\n";
  const auto& seg = run.segments;
  for (size_t i = 0; i < seg.size(); ++i) {
    std::cout << "  " << std::setw(7) << i << "  " << std::left << std::setw(8) << formats::ToString(tf.segments[i].mode)
              << std::right << std::setprecision(3) << std::setw(17);
    if (defined) {
      std::cout << seg[i].position_rmse_m;
    } else {
      std::cout << "undefined";
    }
    std::cout << std::setprecision(1) << std::setw(10) << seg[i].energy_j << std::setw(20)
              << tf.segments[i].predicted_energy_j << "\n";
  }
  if (defined) {
    std::cout << "  position RMSE: air " << std::setprecision(3) << run.air_position_rmse_m << " m, wheel "
              << run.wheel_position_rmse_m << " m";
  } else {
    std::cout << "  position RMSE: undefined (" << run.tracking_undefined_reason << ")";
  }
  std::cout << "; energy " << std::setprecision(1) << run.energy_j << " J measured, " << tf.predicted_energy_j
            << " J predicted\n";
  std::cout << "  end: " << arrival.Text() << "\n";
}

// capsule simulate --trajectory: flies trajectory.json with the onboard controllers.
void RunTrajectory(const SimulateOptions& opts) {
  const robot::Robot robot = opts.robot.Load();
  const formats::Trajectory tf = formats::ReadTrajectoryFile(opts.trajectory_path);
  if (tf.segments.empty()) {
    throw CommandError(kExitBadInput, opts.trajectory_path + ": segments: none (a refined trajectory is needed)");
  }
  const std::string map_path = opts.map_path.empty() ? tf.map : opts.map_path;
  if (map_path.empty()) throw CommandError(kExitBadInput, "trajectory '" + opts.trajectory_path + "' names no map: give --map");
  RefuseOutputsOverInputs({{"--log", opts.log_path}, {"--png", opts.png_path}},
                          {{"--trajectory", opts.trajectory_path}, {"--map", map_path}, opts.robot.Input()});
  const maps::LoadedMapModels map = LoadMapModelsOrFail(map_path, robot, maps::MapModelOptions::GroundOnly());
  const mission::MapTerrain terrain(map.models.ground);
  const std::vector<formats::Setpoint>& sps = tf.setpoints;
  RunOutputs outputs(opts.log_path, opts.png_path);
  const control::TrajectoryRun run =
      control::FlyTrajectory(robot, terrain, sps, static_cast<int>(tf.segments.size()), opts.seed, outputs.Sink());
  outputs.Finish("capsule simulate --trajectory " + opts.trajectory_path + " (" + robot.name + ")");
  const formats::Arrival arrival =
      formats::ArrivalOf(run.final_p_WA, sps.back().p_WA, formats::ArrivalToleranceM(map.models.ground.resolution_m()));
  if (opts.json) {
    PrintJson(TrajectorySummaryJson(opts.trajectory_path, tf, run, arrival));
  } else {
    PrintTrajectorySummary(opts.trajectory_path, tf, run, arrival);
    PrintOutputs(opts);
  }
  if (run.crashed || !run.completed) {
    throw CommandError(kExitFailed,
                       std::string("trajectory ") + (run.crashed ? "crashed: " + run.crash_reason : "did not complete"));
  }
  if (!arrival.reached) throw CommandError(kExitFailed, "trajectory stopped short: the robot " + arrival.Text());
}

nlohmann::json EventsJson(const std::vector<std::pair<double, std::string>>& events) {
  nlohmann::json out = nlohmann::json::array();
  for (const auto& [t, what] : events) out.push_back({{"t_s", t}, {"event", what}});
  return out;
}

double MeanPower(const control::ScenarioResult& r, formats::Mode mode) {
  const auto& t = r.totals[static_cast<int>(mode)];
  return t.time_s > 0 ? t.energy_j / t.time_s : 0.0;
}

nlohmann::json SummaryJson(const control::ScenarioResult& r) {
  nlohmann::json j;
  j["scenario"] = r.name;
  j["completed"] = r.completed;
  j["crashed"] = r.crashed;
  j["crash_reason"] = r.crash_reason;
  j["duration_s"] = r.duration_s;
  j["modes"] = ModeTotalsJson(r.totals);
  double energy = 0;
  for (const auto& t : r.totals) energy += t.energy_j;
  j["energy_j"] = energy;
  const double p_wheel = MeanPower(r, formats::Mode::kWheel), p_air = MeanPower(r, formats::Mode::kAir);
  if (p_wheel > 0 && p_air > 0) j["comprehensive_efficiency"] = 1 - p_wheel / p_air;
  const bool defined = r.metrics_undefined_reason.empty();
  for (const auto& [key, value] : r.metrics) j[key] = defined ? nlohmann::json(value) : nlohmann::json(nullptr);
  if (!defined) j["metrics_undefined"] = r.metrics_undefined_reason;
  j["events"] = EventsJson(r.events);
  return j;
}

void PrintSummary(const control::ScenarioResult& r) {
  std::cout << "scenario " << r.name << ": " << std::fixed << std::setprecision(1) << r.duration_s << " s simulated"
            << (r.completed ? "" : " (did not complete)") << (r.crashed ? ", CRASHED: " : "") << r.crash_reason << "\n";
  std::cout << "  mode         time_s  mean_power_w  energy_j\n";
  for (int m = 0; m < formats::kOnboardModeCount; ++m) {
    const auto& t = r.totals[m];
    if (t.time_s <= 0) continue;
    std::cout << "  " << std::left << std::setw(11) << formats::ToString(static_cast<formats::Mode>(m)) << std::right
              << std::setw(8) << std::setprecision(2) << t.time_s << std::setw(14) << t.energy_j / t.time_s
              << std::setw(10) << std::setprecision(1) << t.energy_j << "\n";
  }
  const double p_wheel = MeanPower(r, formats::Mode::kWheel), p_air = MeanPower(r, formats::Mode::kAir);
  if (p_wheel > 0 && p_air > 0) {
    std::cout << "  comprehensive efficiency 1 - P_wheel/P_air = " << std::setprecision(2)
              << 100 * (1 - p_wheel / p_air) << " %\n";
  }
  for (const auto& [key, value] : r.metrics) {
    std::cout << "  " << key << " = ";
    if (r.metrics_undefined_reason.empty()) {
      std::cout << std::setprecision(4) << value << "\n";
    } else {
      std::cout << "undefined (" << r.metrics_undefined_reason << ")\n";
    }
  }
  for (const auto& [t, what] : r.events) {
    std::cout << "  t = " << std::setprecision(2) << std::setw(6) << t << " s  " << what << "\n";
  }
}

void PaperTable(const SimulateOptions& opts) {
  if (!opts.log_path.empty() || !opts.png_path.empty()) {
    throw CommandError(kExitBadInput, "paper-table runs two scenarios and writes no --log or --png");
  }
  const robot::Robot robot = opts.robot.Load();
  const control::ScenarioResult circle = control::RunScenario("circle", robot, opts.seed);
  const control::ScenarioResult fly = control::RunScenario("fly", robot, opts.seed);
  const double p_g = MeanPower(circle, formats::Mode::kWheel);
  const double p_a = MeanPower(fly, formats::Mode::kAir);
  const double mass_g = robot.body.mass_kg * 1000;
  const double eta = 1 - p_g / p_a;
  constexpr double kPaperPg = 5.2, kPaperPa = 480.6, kPaperEta = 0.989;
  if (opts.json) {
    PrintJson({{"wheel_power_w", p_g},
               {"air_power_w", p_a},
               {"comprehensive_efficiency", eta},
               {"ground_efficiency_g_per_w", mass_g / p_g},
               {"aerial_efficiency_g_per_w", mass_g / p_a},
               {"paper", {{"wheel_power_w", kPaperPg}, {"air_power_w", kPaperPa}, {"comprehensive_efficiency", kPaperEta}}}});
    return;
  }
  std::cout << std::fixed;
  std::cout << "The paper's power table (Sec. IV-A) against capsule's simulator (" << robot.name << ")\n";
  std::cout << "  wheel: 'circle' scenario, 0.5 m/s on a 1 m circle; air: 'fly' scenario, 0.5 m/s\n\n";
  std::cout << "  quantity                    paper   simulated   difference\n";
  auto row = [](const char* name, double paper, double sim, int digits) {
    std::cout << "  " << std::left << std::setw(26) << name << std::right << std::setprecision(digits) << std::setw(7)
              << paper << std::setw(12) << sim << std::setw(11) << std::setprecision(1)
              << 100 * (sim - paper) / paper << " %\n";
  };
  row("ground power (W)", kPaperPg, p_g, 1);
  row("ground efficiency (g/W)", 346.2, mass_g / p_g, 1);
  row("aerial power (W)", kPaperPa, p_a, 1);
  row("aerial efficiency (g/W)", 3.7, mass_g / p_a, 2);
  row("comprehensive efficiency", 98.9, 100 * eta, 1);
}

void AddSimulateCommand(CLI::App& app) {
  auto opts = std::make_shared<SimulateOptions>();
  auto* cmd = app.add_subcommand("simulate", "Run the closed-loop simulator on a built-in scenario");
  std::string names = "paper-table";
  std::ostringstream help;
  help << "Scenario:\n";
  for (const auto& s : control::Scenarios()) {
    names += "|" + s.name;
    help << "    " << std::left << std::setw(12) << s.name << s.description << "\n";
  }
  help << "    " << std::setw(12) << "paper-table" << "the paper's power table beside the simulated figures";
  cmd->footer(help.str());
  cmd->add_option("scenario", opts->scenario, "Scenario to run (" + names + ")");
  cmd->add_option("--trajectory", opts->trajectory_path, "Fly a trajectory.json from capsule refine instead of a scenario");
  cmd->add_option("--map", opts->map_path, "With --trajectory: the map (default: the one trajectory.json names)");
  cmd->add_option("--log", opts->log_path, "Write the time series as CSV (schema: docs/formats.md)");
  cmd->add_option("--png", opts->png_path, "Draw time plots (speed, altitude, thrust, tilt, pitch, power, energy by mode)");
  cmd->add_option("--seed", opts->seed, "Seed of the sensor noise (robot file sim: section)");
  cmd->add_flag("--json", opts->json, "Print the summary as one JSON object");
  opts->robot.AddTo(cmd);
  cmd->callback([opts] {
    if (!opts->trajectory_path.empty()) {
      if (!opts->scenario.empty()) throw CommandError(kExitBadInput, "give a scenario or --trajectory, not both");
      RunTrajectory(*opts);
      return;
    }
    if (opts->scenario.empty()) throw CommandError(kExitBadInput, "a scenario or --trajectory FILE is required (see --help)");
    if (opts->scenario == "paper-table") {
      PaperTable(*opts);
      return;
    }
    bool known = false;
    for (const auto& s : control::Scenarios()) known |= s.name == opts->scenario;
    if (!known) throw CommandError(kExitBadInput, "unknown scenario '" + opts->scenario + "' (see --help)");
    RefuseOutputsOverInputs({{"--log", opts->log_path}, {"--png", opts->png_path}}, {opts->robot.Input()});
    const robot::Robot robot = opts->robot.Load();
    RunOutputs outputs(opts->log_path, opts->png_path);
    const control::ScenarioResult r = control::RunScenario(opts->scenario, robot, opts->seed, outputs.Sink());
    outputs.Finish("capsule simulate " + r.name + " (" + robot.name + ")");
    if (opts->json) {
      PrintJson(SummaryJson(r));
    } else {
      PrintSummary(r);
      PrintOutputs(*opts);
    }
    if (r.crashed || !r.completed) {
      throw CommandError(kExitFailed,
                         "scenario " + r.name + (r.crashed ? " crashed: " + r.crash_reason : " did not complete"));
    }
  });
}

}  // namespace
CAPSULE_REGISTER_COMMAND(AddSimulateCommand, 40);
}  // namespace capsule::apps
