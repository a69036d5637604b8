// capsule mission: map to flown mission in one command (wiring of capsule::mission,
// docs/mission.md); optionally uploads the trajectory to a vehicle and watches it fly
// (firmware_bridge).
#include <unistd.h>

#include <atomic>
#include <csignal>
#include <filesystem>
#include <iostream>
#include <memory>

#include "capsule/firmware_bridge/link.h"
#include "capsule/firmware_bridge/setpoints.h"
#include "capsule/firmware_bridge/transport.h"
#include "capsule/firmware_bridge/upload_and_fly.h"
#include "capsule/mission/mission.h"
#include "command.h"
#include "mode_totals_json.h"
#include "tracking_json.h"

namespace capsule::apps {
namespace {

namespace fb = capsule::firmware_bridge;

struct MissionCli {
  RobotOptions robot;
  std::string map, start, goal;
  std::string out = "out/mission";
  std::string planner = "lattice";
  double time_limit_s = 0;
  double rate_hz = 50;
  unsigned seed = 1;
  std::string upload;
  bool json = false;
};

std::atomic<bool> g_mission_interrupted{false};
extern "C" void OnMissionSignal(int) { g_mission_interrupted = true; }

// "X,Y" or "X,Y,Z" [m]; CommandError(kExitBadInput) for a bad item or count.
std::vector<double> ParseCoordinates(const std::string& text, const std::string& flag) {
  std::vector<double> v = ParseNumberList(text, flag);
  if (v.size() != 2 && v.size() != 3) throw CommandError(kExitBadInput, flag + " '" + text + "': give X,Y or X,Y,Z");
  return v;
}

// The shipped map: relative to the working folder (a clone's root), else in the
// installed data folder (CAPSULE_DATA_FROM_BINDIR, relative to an installed
// executable's folder), else relative to a folder above the executable (build/capsule
// in a clone).
std::string DefaultMap() {
  const std::filesystem::path rel(mission::kDefaultMapRelativePath);
  if (std::filesystem::exists(rel)) return rel.string();
  std::error_code ec;
  const std::filesystem::path exe = std::filesystem::read_symlink("/proc/self/exe", ec);
  std::string installed = "(the executable's path is unknown)";
  if (!ec) {
    const std::filesystem::path data = (exe.parent_path() / CAPSULE_DATA_FROM_BINDIR / rel).lexically_normal();
    if (std::filesystem::exists(data)) return data.string();
    installed = data.string();
    for (std::filesystem::path dir = exe.parent_path(); !dir.empty() && dir != dir.root_path(); dir = dir.parent_path()) {
      if (std::filesystem::exists(dir / rel)) return (dir / rel).string();
    }
  }
  throw CommandError(kExitBadInput, std::string("the default map ") + mission::kDefaultMapRelativePath +
                                        " is not here, at " + installed +
                                        " nor above the executable: give --map, --start and --goal");
}

nlohmann::json OutcomeJson(const mission::MissionOutcome& o) {
  nlohmann::json j = {{"status", mission::ToString(o.status)},
                      {"message", o.message},
                      {"map", o.config.map_path},
                      {"start_m", o.config.start},
                      {"goal_m", o.config.goal},
                      {"robot", o.robot_name}};
  if (o.plan && o.plan->plan.status == formats::PlanStatus::kSolved) {
    const formats::Plan& p = o.plan->plan;
    nlohmann::json segs = nlohmann::json::array();
    for (const auto& s : p.segments) {
      nlohmann::json sj = CostJson(s);
      sj["mode"] = formats::ToString(s.mode);
      if (s.state_of_charge_end) sj["state_of_charge_end"] = *s.state_of_charge_end;
      segs.push_back(sj);
    }
    j["plan"] = {{"planner", p.planner}, {"planning_time_s", p.planning_time_s}, {"total", CostJson(p.total)},
                 {"segments", segs}, {"expanded_nodes", o.plan->search.expanded}};
    if (p.battery) {
      j["plan"]["battery"] = {{"capacity_energy_j", p.battery->capacity_energy_j},
                              {"usable_energy_j", p.battery->usable_energy_j},
                              {"reserve_fraction", p.battery->reserve_fraction},
                              {"state_of_charge_end", p.battery->state_of_charge_end},
                              {"missing_energy_j", p.battery->missing_energy_j}};
    }
    j["pure_flight"] = o.plan->pure_flight_total ? CostJson(*o.plan->pure_flight_total) : nlohmann::json(nullptr);
    if (o.pure_rolling_checked) j["pure_rolling"] = o.pure_rolling ? CostJson(*o.pure_rolling) : nlohmann::json(nullptr);
    if (const auto e = o.EfficiencyAgainstFlight(o.PlanEnergyJ())) j["mission_efficiency_plan"] = *e;
    if (o.run) {
      if (const auto e = o.EfficiencyAgainstFlight(o.SimulatedEnergyJ())) j["mission_efficiency_simulated"] = *e;
    }
  }
  if (o.refine) {
    nlohmann::json segs = nlohmann::json::array();
    for (const auto& s : o.refine->trajectory.segments) {
      segs.push_back({{"index", s.index}, {"mode", formats::ToString(s.mode)}, {"duration_s", s.duration_s},
                      {"predicted_energy_j", s.predicted_energy_j}, {"status", ocp::ToString(s.status)},
                      {"iterations", s.iterations}, {"solve_time_s", s.solve_time_s}});
    }
    j["refine"] = {{"predicted_energy_j", o.refine->trajectory.predicted_energy_j},
                   {"duration_s", o.refine->trajectory.duration_s},
                   {"segments", segs}};
    if (o.refine->failure) j["refine"]["failure"] = o.refine->failure->message;
  }
  if (o.run) {
    nlohmann::json segs = nlohmann::json::array();
    for (size_t i = 0; i < o.run->segments.size(); ++i) {
      segs.push_back({{"index", i}, {"position_rmse_m", o.run->segments[i].position_rmse_m},
                      {"samples", o.run->segments[i].samples}, {"energy_j", o.run->segments[i].energy_j}});
    }
    j["simulation"] = {{"completed", o.run->completed},
                       {"crashed", o.run->crashed},
                       {"duration_s", o.run->duration_s},
                       {"energy_j", o.run->energy_j},
                       {"modes", ModeTotalsJson(o.sim_modes)},
                       {"position_rmse_m", {{"air", o.run->air_position_rmse_m}, {"wheel", o.run->wheel_position_rmse_m}}},
                       {"position_error_max_m", o.tracking_max_m},
                       {"segments", segs}};
    if (o.arrival) {
      j["simulation"]["end_m"] = {o.arrival->p_end.x(), o.arrival->p_end.y(), o.arrival->p_end.z()};
      j["simulation"]["distance_to_end_m"] = o.arrival->distance_m;
      j["simulation"]["arrival_tolerance_m"] = o.arrival->tolerance_m;
    }
    if (const auto e = o.PowerEfficiency()) j["comprehensive_efficiency"] = *e;
  }
  nlohmann::json stages = nlohmann::json::object();
  for (const auto& s : o.stages) stages[s.stage + "_s"] = s.wall_s;
  j["stage_wall_time"] = stages;
  j["files"] = {{"plan", o.files.plan_json},         {"plan_png", o.files.plan_png},
                {"trajectory", o.files.trajectory_json}, {"log", o.files.log_csv},
                {"time_plots_png", o.files.time_plots_png}, {"tracking_png", o.files.tracking_png},
                {"report", o.files.report_html}};
  return j;
}

ExitCode CodeOf(mission::MissionStatus s) {
  switch (s) {
    case mission::MissionStatus::kCompleted: return kExitOk;
    case mission::MissionStatus::kBadInput: return kExitBadInput;
    case mission::MissionStatus::kNoPath:
    case mission::MissionStatus::kBattery:
    case mission::MissionStatus::kPlanInfeasible: return kExitNoSolution;
    default: return kExitFailed;
  }
}

// --upload udp:HOST:PORT: uploads the mission's setpoints (those of trajectory.json at
// `trajectory_path`) as a mission (as `capsule upload` does), verifies it, starts it and
// watches the vehicle fly it.
nlohmann::json Upload(const robot::Robot& robot, const std::string& target, const formats::Trajectory& trajectory,
                      const std::string& trajectory_path, std::ostream& human) {
  const std::string prefix = "udp:";
  if (target.rfind(prefix, 0) != 0) throw CommandError(kExitBadInput, "--upload '" + target + "': give udp:HOST:PORT");
  std::pair<std::string, uint16_t> host_port;
  try {
    host_port = fb::ParseHostPort(target.substr(prefix.size()));
  } catch (const std::invalid_argument& e) {
    throw CommandError(kExitBadInput, "--upload '" + target + "': " + e.what());
  }
  const fb::SetpointSequence seq = fb::SequenceFrom(trajectory);
  const fb::StreamOptions options = fb::StreamOptionsFrom(robot);
  // The whole sequence as a mission, then started: the vehicle then knows the setpoints
  // to come, which its wheel balance loop needs (a stream gives it none; docs/mission.md).
  const fb::MissionOptions mission_options = fb::MissionOptionsFrom(robot);
  std::vector<fb::MissionItemInt> items;
  try {
    items = fb::MissionItemsWithin(seq, fb::LimitsFrom(robot, options.config), mission_options);
  } catch (const fb::SequenceRefused& e) {
    throw CommandError(kExitFailed, "upload: " + trajectory_path + ": " + e.what());
  }
  std::unique_ptr<fb::UdpTransport> transport;
  try {
    transport = fb::UdpTransport::Connect(host_port.first, host_port.second);
  } catch (const fb::TransportError& e) {
    throw CommandError(kExitBadInput, std::string("--upload: ") + e.what());
  }
  fb::Link link(*transport, 255, 190);
  human << "upload: " << seq.items.size() << " setpoints as " << items.size() << " mission items to " << target << "\n";
  g_mission_interrupted = false;
  std::signal(SIGINT, OnMissionSignal);
  std::signal(SIGTERM, OnMissionSignal);
  const fb::UploadFlight f =
      fb::UploadAndFly(link, seq, items, mission_options, options, fb::FlightStage::kWatch, g_mission_interrupted,
                       [&human](const std::string& line) { human << "upload: " << line << "\n"; });
  nlohmann::json j;
  j["items"] = f.upload.items;
  j["retransmissions"] = f.upload.retransmissions;
  j["mismatches"] = f.upload.mismatches;
  j["status"] = f.status();
  if (!f.watch) {
    j["message"] = f.start ? f.start->Summary() : f.upload.Summary();
    return j;
  }
  const fb::WatchResult& w = *f.watch;
  j["message"] = w.message;
  j["duration_s"] = w.duration_s;
  j["mode_wait_s"] = w.mode_wait_s;
  j["telemetry_samples"] = w.telemetry.size();
  AddTrackingJson(w.tracking, j);
  if (!w.telemetry.empty()) {
    const fb::Vec3& p = w.telemetry.back().p_WA;
    j["end_m"] = {p[0], p[1], p[2]};
  }
  return j;
}

void Run(const MissionCli& cli) {
  const robot::Robot robot = cli.robot.Load();
  mission::MissionConfig config;
  if (cli.map.empty()) {
    if (!cli.start.empty() || !cli.goal.empty()) {
      throw CommandError(kExitBadInput, "--start and --goal need --map (with none, the default incline_cliff mission runs)");
    }
    config.map_path = DefaultMap();
    config.start = mission::DefaultStart();
    config.goal = mission::DefaultGoal();
  } else {
    if (cli.start.empty() || cli.goal.empty()) throw CommandError(kExitBadInput, "--map needs --start and --goal");
    config.map_path = cli.map;
    config.start = ParseCoordinates(cli.start, "--start");
    config.goal = ParseCoordinates(cli.goal, "--goal");
  }
  std::vector<NamedPath> outputs;
  const std::string dir = cli.out.empty() ? "." : cli.out;
  for (const char* name : {"plan.json", "plan.png", "trajectory.json", "simulation.csv", "time_plots.png",
                           "tracking_error.png", "report.html"}) {
    outputs.push_back({"--out", dir + "/" + name});
  }
  RefuseOutputsOverInputs(outputs, {{"--map", config.map_path}, cli.robot.Input()});
  config.planner = cli.planner;
  if (cli.time_limit_s > 0) config.planner_time_limit_s = cli.time_limit_s;
  config.out_dir = cli.out;
  config.rate_hz = cli.rate_hz;
  config.seed = cli.seed;
  std::ostream& human = cli.json ? std::cerr : std::cout;
  const mission::MissionOutcome o =
      mission::RunMission(robot, config, [&human](const std::string& line) { human << line << std::endl; });
  nlohmann::json j = OutcomeJson(o);
  if (o.status != mission::MissionStatus::kBadInput) human << o.Summary();
  if (o.status == mission::MissionStatus::kCompleted && !cli.upload.empty()) {
    j["upload"] = Upload(robot, cli.upload, *o.trajectory, o.files.trajectory_json, human);
  }
  if (cli.json) PrintJson(j);
  if (o.status != mission::MissionStatus::kCompleted) throw CommandError(CodeOf(o.status), o.message);
  if (j.contains("upload") && j["upload"]["status"] != fb::ToString(fb::WatchStatus::kFlown)) {
    throw CommandError(kExitFailed, "upload: " + j["upload"]["status"].get<std::string>());
  }
}

void AddMissionCommand(CLI::App& app) {
  auto cli = std::make_shared<MissionCli>();
  auto* cmd = app.add_subcommand(
      "mission", "Plan, refine, fly in the closed-loop simulator and report (no arguments: the incline_cliff mission)");
  cmd->add_option("--map", cli->map, "OctoMap file (.bt or .ot); default maps/scenarios/incline_cliff.bt");
  cmd->add_option("--start", cli->start, "X,Y or X,Y,Z [m, map frame]; default 1,2 on the default map");
  cmd->add_option("--goal", cli->goal, "X,Y or X,Y,Z [m, map frame]; default 15,2 on the default map");
  cmd->add_option("--out", cli->out, "Folder for plan.json, trajectory.json, simulation.csv, report.html")
      ->capture_default_str();
  cmd->add_option("--planner", cli->planner, "lattice (the exact reference) or an OMPL planner (capsule plan --help)")
      ->capture_default_str();
  cmd->add_option("--time-limit", cli->time_limit_s, "Stop planning after this many seconds")->check(FinitePositive());
  cmd->add_option("--rate", cli->rate_hz, "Setpoint rate of trajectory.json, Hz")->check(FiniteRange(1.0, 1000.0))
      ->capture_default_str();
  cmd->add_option("--seed", cli->seed, "Seed of the simulated sensor noise");
  cmd->add_option("--upload", cli->upload, "udp:HOST:PORT: then upload the trajectory to a vehicle (capsule vehicle), start it and watch it fly");
  cmd->add_flag("--json", cli->json, "Print the summary as one JSON object (progress and summary text to stderr)");
  cli->robot.AddTo(cmd);
  cli->robot.AddMapConditioningTo(cmd);
  cmd->callback([cli] { Run(*cli); });
}

}  // namespace
CAPSULE_REGISTER_COMMAND(AddMissionCommand, 30);
}  // namespace capsule::apps
