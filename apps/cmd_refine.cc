// capsule refine: Ipopt refinement of a plan into a trajectory (wiring of capsule::ocp).
#include <fstream>
#include <iomanip>
#include <iostream>
#include <memory>
#include <optional>

#include "capsule/maps/distance_field.h"
#include "capsule/maps/ground_model.h"
#include "capsule/maps/ground_rules.h"
#include "capsule/maps/map_file.h"
#include "capsule/ocp/refine.h"
#include "command.h"

namespace capsule::apps {
namespace {

struct RefineOptions {
  RobotOptions robot;
  std::string plan_path, map_path, out_path;
  double rate_hz = 50;
  bool json = false;
};

nlohmann::json SegmentJson(const ocp::RefinedSegment& s) {
  return {{"index", s.index},           {"mode", ocp::ToString(s.mode)},
          {"t0_s", s.t0_s},             {"hold_s", s.hold_s},
          {"duration_s", s.duration_s}, {"predicted_energy_j", s.predicted_energy_j},
          {"status", ocp::ToString(s.status)}, {"iterations", s.iterations},
          {"solve_time_s", s.solve_time_s}, {"variables", s.variables}, {"constraints", s.constraints}};
}

void Run(const RefineOptions& o) {
  if (!(o.rate_hz > 0 && o.rate_hz <= 1000)) throw CommandError(kExitBadInput, "--rate must be in (0, 1000] Hz");
  const robot::Robot robot = o.robot.Load();
  ocp::PlanInput plan;
  try {
    plan = ocp::ReadPlan(o.plan_path);
  } catch (const ocp::PlanReadError& e) {
    throw CommandError(kExitBadInput, e.what());
  }
  std::optional<maps::LoadedMap> map;
  try {
    map.emplace(maps::LoadMap(o.map_path));
  } catch (const maps::MapFileError& e) {
    throw CommandError(kExitBadInput, e.what());
  }
  const maps::GroundRules rules = maps::FromRobot(robot);
  const maps::DistanceField field(map->grid, rules.unknown);
  std::optional<maps::GroundModel> ground;
  try {
    ground.emplace(map->grid, rules);
  } catch (const maps::MapFileError& e) {
    throw CommandError(kExitBadInput, "map file '" + o.map_path + "': " + e.what());
  }
  const ocp::OcpSettings settings = ocp::SettingsFromRobot(robot);
  std::ostream& human = o.json ? std::cerr : std::cout;
  human << std::fixed;
  ocp::RefineResult r = ocp::RefinePlan(robot, plan, {&field, &*ground}, settings, [&human](const ocp::RefinedSegment& s) {
    human << "segment " << s.index << " " << std::left << std::setw(8) << ocp::ToString(s.mode) << std::right
          << std::setprecision(2) << " T " << std::setw(6) << s.duration_s << " s  E " << std::setw(8)
          << std::setprecision(1) << s.predicted_energy_j << " J  " << ocp::ToString(s.status) << ", " << s.iterations
          << " iterations, " << std::setprecision(2) << s.solve_time_s << " s (" << s.variables << " variables, "
          << s.constraints << " constraints)\n";
  });
  if (r.failure) {
    if (o.json) {
      nlohmann::json j = {{"status", ocp::ToString(r.failure->status)},
                          {"failed_segment", r.failure->segment},
                          {"failed_mode", ocp::ToString(r.failure->mode)},
                          {"binding_limit", r.failure->limit},
                          {"message", r.failure->message}};
      if (r.failure->t_s) j["failed_t_s"] = *r.failure->t_s;
      PrintJson(j);
    }
    throw CommandError(r.failure->status == ocp::SolveStatus::kInfeasible ? kExitNoSolution : kExitFailed,
                       "refinement failed: " + r.failure->message);
  }
  r.trajectory.map = o.map_path;
  if (!o.out_path.empty()) {
    std::ofstream out(o.out_path);
    if (!out) throw CommandError(kExitBadInput, "cannot write '" + o.out_path + "'");
    out << ocp::TrajectoryToJsonText(robot, r.trajectory, o.rate_hz) << "\n";
    if (!out) throw CommandError(kExitFailed, "writing '" + o.out_path + "' failed");
  }
  if (o.json) {
    nlohmann::json segs = nlohmann::json::array();
    for (const auto& s : r.trajectory.segments) segs.push_back(SegmentJson(s));
    PrintJson({{"status", "solved"},
               {"predicted_energy_j", r.trajectory.predicted_energy_j},
               {"duration_s", r.trajectory.duration_s},
               {"rate_hz", o.rate_hz},
               {"out", o.out_path},
               {"segments", segs}});
  } else {
    std::cout << "trajectory: " << std::setprecision(2) << r.trajectory.duration_s << " s, predicted energy "
              << std::setprecision(1) << r.trajectory.predicted_energy_j << " J";
    if (!o.out_path.empty()) std::cout << ", written to " << o.out_path << " (setpoints at " << o.rate_hz << " Hz)";
    std::cout << "\n";
  }
}

void AddRefineCommand(CLI::App& app) {
  auto o = std::make_shared<RefineOptions>();
  auto* cmd = app.add_subcommand("refine", "Refine a plan into a dynamically feasible trajectory (Ipopt)");
  cmd->add_option("--plan", o->plan_path, "plan.json from capsule plan")->required();
  cmd->add_option("--map", o->map_path, "The map the plan was made on (.bt or .ot)")->required();
  cmd->add_option("--out", o->out_path, "Write trajectory.json here (schema: docs/ocp.md)");
  cmd->add_option("--rate", o->rate_hz, "Setpoint stream rate, Hz (default 50)");
  cmd->add_flag("--json", o->json, "Print the summary as one JSON object");
  o->robot.AddTo(cmd);
  cmd->callback([o] { Run(*o); });
}

}  // namespace
CAPSULE_REGISTER_COMMAND(AddRefineCommand, 55);
}  // namespace capsule::apps
