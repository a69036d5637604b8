// capsule robot: show, check and list the keys of robot files.
#include <iomanip>
#include <iostream>
#include <memory>
#include <sstream>

#include "capsule/planner/cost_model.h"
#include "capsule/robot/robot_file.h"
#include "command.h"

namespace capsule::apps {
namespace {

// The flight figures the planner derives from the file (planner/cost_model.h), as YAML
// comments so that the output stays a robot file.
std::string DerivedFigures(const robot::Robot& r) {
  const planner::FlightFigures f = planner::FlightFiguresOf(r);
  std::ostringstream o;
  o << std::fixed;
  auto line = [&](const char* key, double value, int digits, const char* what) {
    o << "#   " << std::left << std::setw(26) << (std::string(key) + ":") << std::setprecision(digits) << value << "  # "
      << what << "\n";
  };
  o << "\n# derived (planner/cost_model.h): the flight prices of this file's mass, drag and rotors,\n"
       "# not settings; planning.air_power_factor scales the powers\n";
  line("hover_power_w", f.hover_power_w, 1, "hover at body.mass_kg");
  line("cruise_speed_mps", f.cruise_speed_mps, 2, "energy-optimal within planning.max_air_speed_mps");
  line("cruise_power_w", f.cruise_power_w, 1, "level flight at the cruise speed");
  line("cruise_j_per_m", f.cruise_j_per_m, 1, "");
  line("air_climb_efficiency", f.climb_efficiency, 3, "m g v / extra power, climbing at planning.takeoff_climb_mps");
  line("landing_power_w", f.landing_power_w, 1, "descending at control.mode.landing_descent_mps");
  line("accel_mps2", f.accel_mps2, 2, "g tan(control.aerial.max_tilt_deg)");
  line("accel_power_w", f.accel_power_w, 1, "level acceleration at accel_mps2");
  line("rest_to_rest_s", f.rest_to_rest_s, 3, "a flight's start and stop, more than cruising");
  line("rest_to_rest_j", f.rest_to_rest_j, 1, "");
  return o.str();
}

void AddRobotCommand(CLI::App& app) {
  auto* robot_cmd = app.add_subcommand("robot", "Show, check or list the keys of a robot file");
  robot_cmd->require_subcommand(1);

  auto* show = robot_cmd->add_subcommand(
      "show", "Print the robot file in effect (the shipped default, or --robot with --set applied)");
  auto show_opts = std::make_shared<RobotOptions>();
  show_opts->AddTo(show);
  show->callback([show_opts] {
    const robot::Robot r = show_opts->Load();
    if (show_opts->path.empty() && show_opts->overrides.empty()) {
      std::cout << robot::DefaultRobotYaml();
    } else {
      std::cout << robot::EmitRobotYaml(r);
    }
    std::cout << DerivedFigures(r);
  });

  auto* check = robot_cmd->add_subcommand("check", "Validate a robot file and its overrides");
  auto check_opts = std::make_shared<RobotOptions>();
  auto json = std::make_shared<bool>(false);
  check_opts->AddTo(check);
  check->add_flag("--json", *json, "Print the result as JSON");
  check->callback([check_opts, json] {
    const robot::Robot r = check_opts->Load();
    if (*json) {
      PrintJson({{"valid", true}, {"name", r.name}, {"mass_kg", r.body.mass_kg}});
    } else {
      std::cout << "robot file OK: " << r.name << ", " << r.body.mass_kg << " kg\n";
    }
  });

  auto* keys = robot_cmd->add_subcommand("keys", "List every key a robot file holds (for --set)");
  keys->callback([] {
    for (const auto& k : robot::RobotKeys()) std::cout << k << "\n";
  });
}

}  // namespace
CAPSULE_REGISTER_COMMAND(AddRobotCommand, 90);
}  // namespace capsule::apps
