#include "command.h"

#include <algorithm>
#include <cmath>
#include <iostream>
#include <optional>
#include <sstream>
#include <utility>

#include "capsule/formats/input_error.h"
#include "capsule/formats/output_file.h"
#include "capsule/robot/robot_file.h"

namespace capsule::apps {
namespace {

std::vector<std::pair<int, CommandAdder>>& Registry() {
  static std::vector<std::pair<int, CommandAdder>> registry;
  return registry;
}

}  // namespace

void RobotOptions::AddTo(CLI::App* command) {
  command->add_option("--robot", path, "Robot file (YAML); default: the shipped capsulebot.yaml")
      ->check(CLI::ExistingFile);
  command->add_option("--set", overrides,
                      "Override a robot-file value, e.g. --set planning.air_power_factor=0.04 (repeatable)");
}

void RobotOptions::AddMapConditioningTo(CLI::App* command) {
  command->add_option("--floor", floor,
                      "Floor under observed free space that has no support: auto (default), none or a height Z [m] "
                      "(sets maps.floor)");
  command->add_option("--inflate", inflate_m,
                      "Grow each occupied voxel into a ball of radius R [m], for point maps (sets maps.inflate_m)");
}

maps::LoadedMapModels LoadMapModelsOrFail(const std::string& path, const robot::Robot& robot,
                                          const maps::MapModelOptions& options) {
  return maps::LoadMapModels(path, maps::FromRobot(robot), options);
}

robot::Robot RobotOptions::Load() const {
  std::vector<std::string> all = overrides;
  if (!floor.empty()) all.push_back("maps.floor=" + floor);
  if (!inflate_m.empty()) all.push_back("maps.inflate_m=" + inflate_m);
  return robot::LoadRobot(path, all);
}

void PrintJson(const nlohmann::json& summary) { std::cout << summary.dump(2) << std::endl; }

nlohmann::json ConditioningJson(const maps::ConditioningReport& c) {
  nlohmann::json regions = nlohmann::json::array();
  for (const maps::FloorRegion& g : c.regions) {
    nlohmann::json r = {{"columns", g.columns},
                        {"min_xy_m", g.min_xy_m},
                        {"max_xy_m", g.max_xy_m},
                        {"min_height_m", g.min_height_m},
                        {"max_height_m", g.max_height_m},
                        {"below_lowest_free_m", g.offset_m},
                        {"observed_floors_beside", g.floor_samples},
                        {"planar", g.planar},
                        {"plane", {{"dz_dx", g.plane[0]}, {"dz_dy", g.plane[1]}, {"z0_m", g.plane[2]}}},
                        {"slope_deg", g.slope_deg},
                        {"plane_rms_m", g.plane_rms_m}};
    regions.push_back(r);
  }
  nlohmann::json j = {
      {"floor", maps::ToString(c.rules.floor)},
      {"blind_band_m", c.rules.blind_band_m},
      {"max_hole_m", c.rules.max_hole_m},
      {"unknown_space_roll", maps::ToString(c.unknown_roll)},
      {"unknown_space_fly", maps::ToString(c.unknown_fly)},
      {"transformed", c.transformed},
      {"grid_size", c.grid_size},
      {"point_map", c.point_map},
      {"inflate_m", c.rules.inflate_m},
      {"inflated_voxels", c.inflated_voxels},
      {"point_map_free_voxels", c.point_map_free_voxels},
      {"free_columns", c.free_columns},
      {"observed_floor_columns", c.observed_floor_columns},
      {"unsupported_columns", c.unsupported_columns},
      {"slab_layers", c.slab_layers},
      {"slab_bottoms", c.slab_bottoms},
      {"capped_bottoms", c.capped_bottoms},
      {"inferred_floor_columns", c.floor_columns},
      {"inferred_floor_free_voxels", c.floor_voxels_free},
      {"floor_layers_added", c.floor_layers_added},
      {"floor_regions", regions},
      {"blind_band_columns", c.blind_band_columns},
      {"blind_band_voxels", c.blind_band_voxels},
      {"holes_closed", c.holes_closed},
      {"hole_voxels", c.hole_voxels},
      {"holes_too_large", c.holes_too_large},
      {"hole_tube_voxels", c.tube_voxels},
      {"conditioning_s", c.seconds}};
  if (c.rules.floor == maps::FloorMode::kHeight) j["floor_height_m"] = c.rules.floor_height_m;
  return j;
}

CommandRegistration::CommandRegistration(int order, CommandAdder adder) {
  Registry().emplace_back(order, adder);
}

std::vector<double> ParseNumberList(const std::string& text, const std::string& flag) {
  std::vector<double> v;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    std::size_t used = 0;
    double x = 0;
    try {
      x = std::stod(item, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used == 0 || used != item.size() || !std::isfinite(x)) {
      throw CommandError(kExitBadInput, flag + " '" + text + "': '" + item + "' is not a number");
    }
    v.push_back(x);
  }
  return v;
}

namespace {

// The flag's text as a double; nullopt when it is not a number (CLI11's own conversion
// then reports it).
std::optional<double> AsDouble(const std::string& text) {
  double value = 0;
  if (!CLI::detail::lexical_cast(text, value)) return std::nullopt;
  return value;
}

std::string NumberText(double value) {
  std::ostringstream s;
  s << value;
  return s.str();
}

}  // namespace

CLI::Validator FiniteNumber() {
  return CLI::Validator(
      [](std::string& text) -> std::string {
        const std::optional<double> value = AsDouble(text);
        if (value && !std::isfinite(*value)) return "value " + text + " is not a finite number";
        return {};
      },
      "", "FINITE");
}

CLI::Validator FiniteRange(double lo, double hi) {
  return CLI::Validator(
      [lo, hi](std::string& text) -> std::string {
        const std::optional<double> value = AsDouble(text);
        if (!value) return {};
        if (!std::isfinite(*value)) return "value " + text + " is not a finite number";
        if (*value < lo || *value > hi) {
          return "value " + text + " is outside [" + NumberText(lo) + ", " + NumberText(hi) + "]";
        }
        return {};
      },
      "in [" + NumberText(lo) + ", " + NumberText(hi) + "]", "FINITE_RANGE");
}

CLI::Validator FinitePositive() {
  return CLI::Validator(
      [](std::string& text) -> std::string {
        const std::optional<double> value = AsDouble(text);
        if (!value) return {};
        if (!std::isfinite(*value)) return "value " + text + " is not a finite number";
        if (!(*value > 0)) return "value " + text + " is not > 0";
        return {};
      },
      "POSITIVE", "FINITE_POSITIVE");
}

void RequireFiniteNumbers(CLI::App& app) {
  const CLI::Validator not_negative(
      [](std::string& text) -> std::string {
        const std::size_t first = text.find_first_not_of(" \t");
        if (first != std::string::npos && text[first] == '-') return "value " + text + " is negative";
        return {};
      },
      "", "NOT_NEGATIVE");
  for (CLI::Option* option : app.get_options()) {
    const std::string type = option->get_type_name();
    if (type == "FLOAT") option->check(FiniteNumber());
    if (type == "UINT") option->check(not_negative);
  }
  for (CLI::App* command : app.get_subcommands([](CLI::App*) { return true; })) RequireFiniteNumbers(*command);
}

void RefuseOutputsOverInputs(const std::vector<NamedPath>& outputs, const std::vector<NamedPath>& inputs) {
  auto refuse = [](const NamedPath& out, const NamedPath& other, const char* what) {
    throw CommandError(kExitBadInput, out.flag + " '" + out.path + "' is the same file as the " + what + " " +
                                          other.flag + " '" + other.path + "': refusing to overwrite it");
  };
  for (std::size_t i = 0; i < outputs.size(); ++i) {
    for (const NamedPath& in : inputs) {
      if (formats::SameFile(outputs[i].path, in.path)) refuse(outputs[i], in, "input");
    }
    for (std::size_t k = i + 1; k < outputs.size(); ++k) {
      const bool same_name = !outputs[i].path.empty() && outputs[i].path == outputs[k].path;
      if (same_name || formats::SameFile(outputs[i].path, outputs[k].path)) refuse(outputs[k], outputs[i], "output");
    }
  }
}

void AddRegisteredCommands(CLI::App& app) {
  auto& registry = Registry();
  std::stable_sort(registry.begin(), registry.end(),
                   [](const auto& a, const auto& b) { return a.first < b.first; });
  for (const auto& entry : registry) entry.second(app);
  RequireFiniteNumbers(app);
}

int RunCommandLine(CLI::App& app, int argc, char** argv) {
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::cerr << "capsule: " << e.what() << " (see --help)" << std::endl;
    return kExitBadInput;
  } catch (const CommandError& e) {
    std::cerr << "capsule: " << e.what() << std::endl;
    return e.code();
  } catch (const InputError& e) {
    std::cerr << "capsule: " << e.what() << std::endl;
    return kExitBadInput;
  } catch (const formats::OutputError& e) {
    std::cerr << "capsule: " << e.what() << std::endl;
    return kExitFailed;
  } catch (const std::exception& e) {
    std::cerr << "capsule: error: " << e.what() << std::endl;
    return kExitFailed;
  }
  return kExitOk;
}

}  // namespace capsule::apps
