// capsule: plan, refine, simulate and fly CapsuleBot missions (README).
#include <CLI/CLI.hpp>

#include <exception>
#include <iostream>

#include "command.h"

int main(int argc, char** argv) {
  CLI::App app{
      "capsule: trajectory optimisation and mode planning for CapsuleBot, the hybrid "
      "aerial-ground bi-copter. Run 'capsule <command> --help' for each command."};
  app.require_subcommand(1);
  app.set_version_flag("--version", "capsule 0.1.0");
  capsule::apps::AddRegisteredCommands(app);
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
    return capsule::apps::kExitBadInput;
  } catch (const capsule::apps::CommandError& e) {
    std::cerr << "capsule: " << e.what() << std::endl;
    return e.code();
  } catch (const std::exception& e) {
    std::cerr << "capsule: error: " << e.what() << std::endl;
    return capsule::apps::kExitFailed;
  }
  return capsule::apps::kExitOk;
}
