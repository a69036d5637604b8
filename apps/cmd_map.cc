// capsule map info / map render / mapgen: wiring of capsule::maps.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <limits>
#include <memory>
#include <sstream>

#include "capsule/formats/output_file.h"
#include "capsule/maps/map_models.h"
#include "capsule/maps/render.h"
#include "capsule/maps/scenarios.h"
#include "capsule/maps/sensor_scan.h"
#include "command.h"

namespace capsule::apps {
namespace {

nlohmann::json GroundJson(const maps::GroundModel& g) {
  const auto& s = g.summary();
  nlohmann::json classes;
  for (int c = 0; c < maps::kCellClassCount; ++c) {
    classes[maps::ToString(static_cast<maps::CellClass>(c))] = s.per_class[c];
  }
  return {{"surfaces", s.surfaces},
          {"columns", s.columns},
          {"columns_with_ground", s.columns_with_ground},
          {"multi_level_columns", s.multi_level_columns},
          {"step_threshold_m", g.step_threshold_m()},
          {"surface_classes", classes}};
}

// Columns whose drawn surface conditioning made, per mark (the picture's colours).
nlohmann::json MarkedColumnsJson(const maps::MapModels& models) {
  std::size_t floor = 0, band = 0, hole = 0;
  for (std::uint8_t m : models.conditioning.column_marks) {
    floor += (m & maps::kMarkInferredFloor) != 0;
    band += (m & maps::kMarkBlindBand) != 0;
    hole += (m & maps::kMarkClosedHole) != 0;
  }
  return {{"inferred_floor", floor}, {"blind_band", band}, {"closed_hole", hole}};
}

nlohmann::json MapInfoJson(const maps::MapInfo& m, const maps::MapModels& models) {
  nlohmann::json conditioning = ConditioningJson(models.conditioning.report);
  conditioning["marked_columns"] = MarkedColumnsJson(models);
  return {{"file", m.origin},
          {"tree_type", m.tree_type},
          {"resolution_m", m.resolution_m},
          {"min_m", m.min_m},
          {"max_m", m.max_m},
          {"grid_size", m.grid_size},
          {"tree_nodes", m.tree_nodes},
          {"occupied_leaves", m.occupied_leaves},
          {"free_leaves", m.free_leaves},
          {"occupied_volume_m3", m.occupied_volume_m3},
          {"free_volume_m3", m.free_volume_m3},
          {"unknown_volume_m3", m.unknown_volume_m3},
          {"conditioning", conditioning},
          {"ground", GroundJson(models.ground)}};
}

void AddInfoCommand(CLI::App* map_cmd) {
  auto* info = map_cmd->add_subcommand("info", "Resolution, bounds, node counts, volumes and the ground model's summary");
  auto info_file = std::make_shared<std::string>();
  auto info_json = std::make_shared<bool>(false);
  auto info_opts = std::make_shared<RobotOptions>();
  info->add_option("FILE", *info_file, "OctoMap file (.bt or .ot)")->required();
  info->add_flag("--json", *info_json, "Print the summary as one JSON object");
  info_opts->AddTo(info);
  info_opts->AddMapConditioningTo(info);
  info->callback([info_file, info_json, info_opts] {
    const robot::Robot robot = info_opts->Load();
    const maps::LoadedMapModels map =
        LoadMapModelsOrFail(*info_file, robot, maps::MapModelOptions::GroundOnly());
    const maps::GroundModel& ground = map.models.ground;
    if (*info_json) {
      PrintJson(MapInfoJson(map.info, map.models));
    } else {
      std::cout << map.info.Summary() << map.models.conditioning.report.Report() << ground.summary().Report();
    }
  });
}

void AddRenderCommand(CLI::App* map_cmd) {
  auto* render = map_cmd->add_subcommand("render", "Draw the ground model top-down as a PNG");
  auto render_file = std::make_shared<std::string>();
  auto render_out = std::make_shared<std::string>();
  auto render_below = std::make_shared<double>(0.0);
  auto render_opts = std::make_shared<RobotOptions>();
  render->add_option("FILE", *render_file, "OctoMap file (.bt or .ot)")->required();
  render->add_option("--out", *render_out, "PNG file to write")->required();
  auto* below_opt = render->add_option("--below", *render_below,
                                       "Draw the highest surface at or below this height [m] (e.g. a ground floor)");
  render_opts->AddTo(render);
  render_opts->AddMapConditioningTo(render);
  render->callback([render_file, render_out, render_below, render_opts, below_opt] {
    RefuseOutputsOverInputs({{"--out", *render_out}}, {{"FILE", *render_file}, render_opts->Input()});
    const robot::Robot robot = render_opts->Load();
    const maps::LoadedMapModels map =
        LoadMapModelsOrFail(*render_file, robot, maps::MapModelOptions::GroundOnly());
    const maps::GroundModel& ground = map.models.ground;
    maps::RenderOptions opts;
    const std::size_t slash = render_file->find_last_of('/');
    opts.title = slash == std::string::npos ? *render_file : render_file->substr(slash + 1);
    if (below_opt->count() > 0) opts.below_m = *render_below;
    opts.column_marks = &map.models.conditioning.column_marks;
    maps::RenderGroundPng(ground, *render_out, opts);  // formats::OutputError (exit 1) when it cannot
    std::cerr << map.models.conditioning.report.Report() << ground.summary().Report() << "wrote " << *render_out
              << "\n";
  });
}

// --path "X,Y X,Y ..." (or ';' between points): one run of waypoints.
std::vector<Eigen::Vector3d> ParseRun(const std::string& text) {
  std::vector<Eigen::Vector3d> run;
  std::string spaced = text;
  std::replace(spaced.begin(), spaced.end(), ';', ' ');
  std::istringstream in(spaced);
  for (std::string item; in >> item;) {
    const std::vector<double> v = ParseNumberList(item, "--path");
    if (v.size() != 2 && v.size() != 3) {
      throw CommandError(kExitBadInput, "--path '" + text + "': '" + item + "' is not X,Y or X,Y,Z");
    }
    run.emplace_back(v[0], v[1], v.size() == 3 ? v[2] : std::numeric_limits<double>::quiet_NaN());
  }
  if (run.empty()) throw CommandError(kExitBadInput, "--path '" + text + "': no waypoint");
  return run;
}

struct ScanCli {
  std::string source, out, sensors = "lidar2d";
  std::vector<std::string> paths;
  maps::ScanOptions scan;
  bool json = false;
  RobotOptions robot;
};

void AddScanCommand(CLI::App* map_cmd) {
  auto* cmd = map_cmd->add_subcommand(
      "scan", "Make a real-style map: carry a simulated lidar, depth camera or point sampler through a map "
              "(docs/maps.md, \"Real-style maps\")");
  auto cli = std::make_shared<ScanCli>();
  cmd->add_option("SOURCE", cli->source, "The map to scan (.bt or .ot)")->required();
  cmd->add_option("--out", cli->out, "Map file to write (.bt)")->required();
  cmd->add_option("--sensor", cli->sensors,
                  "lidar2d (360 degree planar lidar), depth (forward depth camera), points (surface points only), "
                  "or several joined by commas (default lidar2d)");
  cmd->add_option("--path", cli->paths,
                  "A run of waypoints \"X,Y X,Y ...\" (on the ground; X,Y,Z: the sensor's position) [m]; "
                  "repeat for several runs");
  // A scan setting: its default is the one cli->scan starts with (ScanOptions').
  auto setting = [cmd](const std::string& name, auto& value, const std::string& help) {
    cmd->add_option(name, value, help)->capture_default_str();
  };
  setting("--mount-height", cli->scan.mount_height_m, "Lidar and camera height above the ground [m]");
  setting("--spacing", cli->scan.pose_spacing_m, "A scan every this far along the path [m]");
  setting("--lidar-range", cli->scan.lidar_max_range_m, "Lidar maximum range [m]");
  setting("--depth-range", cli->scan.depth_max_range_m, "Depth camera maximum range [m]");
  setting("--decimation", cli->scan.depth_decimation, "Depth camera: one ray every N pixels each way");
  setting("--point-spacing", cli->scan.point_spacing_m, "points: mean spacing of the surface points [m]");
  setting("--noise", cli->scan.range_noise_m,
          "Range noise sigma [m] (depth camera: times (depth / 1 m)^2; points: on each axis)");
  setting("--seed", cli->scan.seed, "Random seed (noise, point sampling)");
  cmd->add_flag("--json", cli->json, "Print the summary as one JSON object");
  cli->robot.AddTo(cmd);
  cmd->callback([cli] {
    maps::ScanOptions o = cli->scan;
    o.sensors.clear();
    std::istringstream names(cli->sensors);
    try {
      for (std::string name; std::getline(names, name, ',');) o.sensors.push_back(maps::SensorKindFromName(name));
    } catch (const std::invalid_argument& e) {
      throw CommandError(kExitBadInput, std::string("--sensor: ") + e.what());
    }
    for (const std::string& p : cli->paths) o.runs.push_back(ParseRun(p));
    RefuseOutputsOverInputs({{"--out", cli->out}}, {{"SOURCE", cli->source}, cli->robot.Input()});
    const robot::Robot robot = cli->robot.Load();
    const maps::LoadedMapModels map = LoadMapModelsOrFail(cli->source, robot, maps::MapModelOptions::GroundOnly());
    o.progress = [](std::size_t done, std::size_t all, double s) {
      std::cerr << "scan: " << done << " / " << all << " poses, " << s << " s\n";
    };
    maps::ScanResult result;
    try {
      result = maps::ScanMap(map.models.grid, map.models.ground, o);
    } catch (const std::invalid_argument& e) {
      throw CommandError(kExitBadInput, e.what());
    } catch (const maps::MapFileError& e) {
      throw CommandError(kExitFailed, std::string("the scan observed nothing: ") + e.what());
    }
    formats::WriteFileAtomically(cli->out, result.bt_bytes);
    const maps::LoadedMap back = maps::LoadMap(cli->out);
    if (cli->json) {
      PrintJson({{"source", cli->source},
                 {"file", cli->out},
                 {"sensors", cli->sensors},
                 {"poses", result.poses},
                 {"rays", result.rays},
                 {"points", result.points},
                 {"max_range_readings", result.max_range_rays},
                 {"scan_s", result.seconds},
                 {"occupied_leaves", back.info.occupied_leaves},
                 {"free_leaves", back.info.free_leaves},
                 {"unknown_volume_m3", back.info.unknown_volume_m3}});
    } else {
      std::cout << result.Summary() << "\nwrote " << cli->out << "\n" << back.info.Summary();
    }
  });
}

void AddMapgenCommand(CLI::App& app) {
  auto* gen = app.add_subcommand("mapgen", "Write a scenario map (.bt) with free space marked explicitly");
  auto scenario = std::make_shared<std::string>();
  auto gen_out = std::make_shared<std::string>();
  auto resolution = std::make_shared<double>(0.0);
  auto size = std::make_shared<double>(0.0);
  auto seed = std::make_shared<std::uint32_t>(1);
  auto gen_json = std::make_shared<bool>(false);
  std::string names;
  for (const auto& n : maps::ScenarioNames()) names += (names.empty() ? "" : ", ") + n;
  gen->add_option("SCENARIO", *scenario, "One of: " + names)->required();
  gen->add_option("--out", *gen_out, "Map file to write (.bt)")->required();
  auto* res_opt = gen->add_option("--resolution", *resolution, "Voxel size [m] (default: the scenario's own)");
  auto* size_opt = gen->add_option("--size", *size, "Side of the square [m] (hills only; default 50)");
  gen->add_option("--seed", *seed, "Random seed (rough, canyon, hills)");
  gen->add_flag("--json", *gen_json, "Print the summary as one JSON object");
  gen->callback([=] {
    maps::ScenarioOptions o;
    if (res_opt->count() > 0) o.resolution_m = *resolution;
    if (size_opt->count() > 0) o.size_m = *size;
    o.seed = *seed;
    const auto t0 = std::chrono::steady_clock::now();
    try {
      const maps::VoxelGrid grid = maps::MakeScenario(*scenario, o);
      maps::WriteMapBt(grid, *gen_out);  // formats::OutputError (exit 1) when the file cannot be written
    } catch (const maps::MapFileError& e) {  // a grid the .bt format cannot hold
      throw CommandError(kExitFailed, e.what());
    }
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const maps::LoadedMap back = maps::LoadMap(*gen_out);
    if (*gen_json) {
      PrintJson({{"scenario", *scenario},
                 {"file", *gen_out},
                 {"resolution_m", back.info.resolution_m},
                 {"min_m", back.info.min_m},
                 {"max_m", back.info.max_m},
                 {"tree_nodes", back.info.tree_nodes},
                 {"generate_s", seconds}});
    } else {
      std::cout << "wrote " << *gen_out << " in " << seconds << " s\n" << back.info.Summary();
    }
  });
}

void AddMapCommand(CLI::App& app) {
  auto* map_cmd = app.add_subcommand("map", "Inspect, draw and scan OctoMap files (.bt, .ot)");
  map_cmd->require_subcommand(1);
  AddInfoCommand(map_cmd);
  AddRenderCommand(map_cmd);
  AddScanCommand(map_cmd);
  AddMapgenCommand(app);
}

}  // namespace
CAPSULE_REGISTER_COMMAND(AddMapCommand, 30);
}  // namespace capsule::apps
