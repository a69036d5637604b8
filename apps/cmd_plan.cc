// capsule plan: wiring of capsule::planner (docs/planner.md).
#include <chrono>
#include <cmath>
#include <iostream>
#include <memory>
#include <sstream>
#include <string>

#include "capsule/maps/map_file.h"
#include "capsule/planner/mission.h"
#include "capsule/planner/plan.h"
#include "capsule/planner/plan_picture.h"
#include "command.h"

namespace capsule::apps {
namespace {

struct PlanOptions {
  std::string map;
  std::string start, goal;
  std::vector<std::string> quiet;
  std::string planner = planner::kDefaultSamplingPlanner;
  double time_limit_s = 0;
  std::uint32_t seed = 1;
  std::uint64_t iterations = 0;
  int air_stride = 0;
  std::string narrow_passages = planner::ToString(planner::LatticeOptions{}.narrow_passages);
  std::string out;
  std::string png;
  bool json = false;
  RobotOptions robot;
};


// The flags whose presence matters (their defaults differ from "given").
struct PlanFlags {
  CLI::Option* time_limit = nullptr;
  CLI::Option* iterations = nullptr;
  CLI::Option* air_stride = nullptr;
};

PlanFlags AddPlanOptions(CLI::App* cmd, PlanOptions* opts) {
  cmd->add_option("--map", opts->map, "OctoMap file (.bt or .ot)")->required();
  cmd->add_option("--start", opts->start, "X,Y (on the highest traversable surface) or X,Y,Z [m, map frame]")->required();
  cmd->add_option("--goal", opts->goal, "X,Y or X,Y,Z [m, map frame]")->required();
  cmd->add_option("--quiet", opts->quiet, "X,Y,Z,LIMIT_DB: an observer where the sound level must stay below the limit (repeatable)");
  std::string names;
  for (const auto& n : planner::SamplingPlannerNames()) names += ", " + n;
  cmd->add_option("--planner", opts->planner,
                  "lattice (the exact reference) or an OMPL planner" + names + " (default " +
                      planner::kDefaultSamplingPlanner + ")");
  const planner::MissionRequest defaults;
  PlanFlags flags;
  flags.time_limit = cmd->add_option(
      "--time-limit", opts->time_limit_s,
      "Stop planning after this many seconds in all (OMPL default: " +
          std::to_string(planner::SamplingOptions{}.time_limit_s).substr(0, 3) + " s, of which " +
          std::to_string(static_cast<int>(std::lround(100 * (1 - defaults.pure_flight_share)))) +
          " % for the mission (the last " +
          std::to_string(static_cast<int>(std::lround(100 * defaults.sampling.refine_share))) +
          " % of that bending its wheel runs) and the rest for the pure-flight comparison; lattice: none, "
          "else one deadline for both searches)");
  cmd->add_option("--seed", opts->seed, "OMPL planners: random seed (reproducible with --iterations)");
  flags.iterations = cmd->add_option("--iterations", opts->iterations,
                                     "OMPL planners: stop after this many planner iterations (deterministic with --seed)");
  flags.air_stride =
      cmd->add_option("--air-stride", opts->air_stride, "Lattice air spacing in voxels (default: about 0.2 m)");
  cmd->add_option("--narrow-passages", opts->narrow_passages,
                  "Lattice air voxels where only the robot fits (a door, a window), each edge swept: off, on, or "
                  "fallback (default: only when the wide air nodes hold no path)");
  cmd->add_option("--out", opts->out, "Write the plan as JSON (plan.json schema: docs/planner.md)");
  cmd->add_option("--png", opts->png, "Draw the plan over the map, with a side view, as a PNG");
  cmd->add_flag("--json", opts->json, "Print the summary as one JSON object");
  opts->robot.AddTo(cmd);
  opts->robot.AddMapConditioningTo(cmd);
  return flags;
}

// The request of the flags up to the map: endpoints, quiet zones, planner and budget.
planner::MissionRequest RequestOf(const PlanOptions& opts, const PlanFlags& flags) {
  planner::MissionRequest req;
  req.start = ParseNumberList(opts.start, "--start");
  req.goal = ParseNumberList(opts.goal, "--goal");
  for (const auto& q : opts.quiet) {
    const auto v = ParseNumberList(q, "--quiet");
    if (v.size() != 4) throw CommandError(kExitBadInput, "--quiet '" + q + "': give X,Y,Z,LIMIT_DB");
    req.quiet.push_back({Eigen::Vector3d(v[0], v[1], v[2]), v[3]});
  }
  req.planner = opts.planner;
  try {
    req.lattice.narrow_passages = planner::ParseNarrowPassages(opts.narrow_passages);
  } catch (const std::invalid_argument& e) {
    throw CommandError(kExitBadInput, std::string("--narrow-passages: ") + e.what());
  }
  if (flags.time_limit->count() > 0) {
    if (!(opts.time_limit_s > 0)) throw CommandError(kExitBadInput, "--time-limit must be > 0");
    req.time_limit_s = opts.time_limit_s;
  }
  req.sampling.seed = opts.seed;
  if (flags.iterations->count() > 0) {
    if (opts.iterations < 1) throw CommandError(kExitBadInput, "--iterations must be >= 1");
    req.sampling.iterations = opts.iterations;
    // An iteration budget without an explicit time limit: let the budget decide.
    if (flags.time_limit->count() == 0) req.time_limit_s = 1e9;
  }
  req.sampling.progress = [](const planner::SamplingProgress& p) {
    std::cerr << "planning: " << p.time_s << " s, " << p.iterations << " iterations, best cost "
              << (std::isfinite(p.best_cost) ? std::to_string(p.best_cost) + " J" : std::string("none yet")) << "\n";
  };
  return req;
}

// The --json summary.
nlohmann::json PlanJson(const planner::MissionResult& r, const maps::ConditioningReport& conditioning) {
  nlohmann::json segs = nlohmann::json::array();
  for (const auto& s : r.plan.segments) {
    nlohmann::json j = CostJson(s);
    j["mode"] = formats::ToString(s.mode);
    j["waypoints"] = s.waypoints.size();
    segs.push_back(j);
  }
  nlohmann::json j = {{"status", formats::ToString(r.plan.status)},
                      {"planner", r.plan.planner},
                      {"planning_time_s", r.plan.planning_time_s},
                      {"pure_flight_time_s", r.plan.pure_flight_time_s},
                      {"start_m", {r.plan.start_W.x(), r.plan.start_W.y(), r.plan.start_W.z()}},
                      {"goal_m", {r.plan.goal_W.x(), r.plan.goal_W.y(), r.plan.goal_W.z()}},
                      {"total", CostJson(r.plan.total)},
                      {"objective_j", r.plan.objective},
                      {"segments", segs},
                      {"expanded_nodes", r.search.expanded},
                      {"search_memory_bytes", r.search.memory_bytes}};
  if (r.sampling) {
    j["iterations"] = r.sampling->iterations;
    j["search_cost_j"] = r.sampling->cost;
    if (r.sampling->first_solution_s) j["first_solution_s"] = *r.sampling->first_solution_s;
    j["refine_time_s"] = r.sampling->refine_s;
    if (r.sampling->search_cost) j["search_cost_before_refine_j"] = *r.sampling->search_cost;
  }
  if (r.pure_flight_total) j["pure_flight"] = CostJson(*r.pure_flight_total);
  j["notes"] = r.notes;
  j["conditioning"] = ConditioningJson(conditioning);
  if (r.plan.status != formats::PlanStatus::kSolved) j["tried"] = r.tried;
  return j;
}

void RunPlan(const PlanOptions& opts, const PlanFlags& flags) {
  RefuseOutputsOverInputs({{"--out", opts.out}, {"--png", opts.png}}, {{"--map", opts.map}, opts.robot.Input()});
  const robot::Robot robot = opts.robot.Load();
  planner::MissionRequest req = RequestOf(opts, flags);
  const planner::MissionPlanner mission(LoadMapModelsOrFail(opts.map, robot).models, robot, opts.map);
  const maps::ConditioningReport& conditioning = mission.models().conditioning.report;
  if (conditioning.changed()) std::cerr << conditioning.Report();
  if (flags.air_stride->count() > 0) {
    if (opts.air_stride < 1) throw CommandError(kExitBadInput, "--air-stride must be >= 1");
    req.lattice.air_stride = opts.air_stride;
  } else {
    req.lattice.air_stride = planner::DefaultAirStride(mission.ground().resolution_m());
  }
  const auto t0 = std::chrono::steady_clock::now();
  auto progress = [t0](const planner::SearchProgress& p) {
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::cerr << "planning: " << s << " s, " << p.expanded << " nodes expanded, cost >= " << p.lower_bound << " J\n";
  };
  const planner::MissionResult r = mission.Run(req, progress);
  // A file that cannot be written ends the run with formats::OutputError (exit 1).
  if (!opts.out.empty()) formats::WritePlanFile(r.plan, opts.out);
  if (!opts.png.empty()) planner::RenderPlanPng(mission.ground(), r.plan, "capsule plan " + opts.map, opts.png);
  if (opts.json) {
    PrintJson(PlanJson(r, conditioning));
  } else if (r.plan.status == formats::PlanStatus::kSolved) {
    std::cout << r.Summary();
  } else {
    for (const std::string& n : r.notes) std::cerr << "note: " << n << "\n";
  }
  if (r.plan.status != formats::PlanStatus::kSolved) {
    throw CommandError(kExitNoSolution, "no path from start to goal: " + r.tried);
  }
}

void AddPlanCommand(CLI::App& app) {
  auto opts = std::make_shared<PlanOptions>();
  auto* cmd = app.add_subcommand("plan", "Plan where to roll and where to fly, minimising energy (docs/planner.md)");
  const PlanFlags flags = AddPlanOptions(cmd, opts.get());
  cmd->callback([opts, flags] { RunPlan(*opts, flags); });
}

}  // namespace
CAPSULE_REGISTER_COMMAND(AddPlanCommand, 40);
}  // namespace capsule::apps
