// capsule robot: show, check and list the keys of robot files.
#include <iostream>
#include <memory>

#include "capsule/robot/robot_file.h"
#include "command.h"

namespace capsule::apps {
namespace {

void AddRobotCommand(CLI::App& app) {
  auto* robot_cmd = app.add_subcommand("robot", "Show, check or list the keys of a robot file");
  robot_cmd->require_subcommand(1);

  auto* show = robot_cmd->add_subcommand(
      "show", "Print the robot file in effect (the shipped default, or --robot with --set applied)");
  auto show_opts = std::make_shared<RobotOptions>();
  show_opts->AddTo(show);
  show->callback([show_opts] {
    if (show_opts->path.empty() && show_opts->overrides.empty()) {
      std::cout << robot::DefaultRobotYaml();
    } else {
      std::cout << robot::EmitRobotYaml(show_opts->Load());
    }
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
