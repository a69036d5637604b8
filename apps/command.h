// Wiring shared by the `capsule` subcommands: errors with exit codes, the robot
// options every command takes, JSON output, and self-registration of commands.
//
// Exit codes are decided in one place, RunCommandLine: a bad flag (CLI11) and every
// capsule::InputError a module throws (formats/input_error.h: a robot file, a map, a
// plan, a trajectory, a log, an endpoint) end with kExitBadInput and their message; a
// command's own outcome is a CommandError carrying its code; an output that cannot be
// written (formats::OutputError) and anything else is kExitFailed.
#pragma once

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <stdexcept>
#include <string>
#include <vector>

#include "capsule/maps/map_models.h"
#include "capsule/robot/robot.h"

namespace capsule::apps {

// Exit codes of every subcommand (docs/commands.md, "Exit codes").
enum ExitCode : int {
  kExitOk = 0,
  kExitFailed = 1,      // the job ran and did not succeed (solver, link, tracking)
  kExitBadInput = 2,    // a file, flag or value is wrong
  kExitNoSolution = 3,  // the input is valid and no solution exists (no path)
};

// Thrown by a command to end with `code` and the one-line `what()` (a bad flag value
// the command checks itself, a failed job, no solution).
class CommandError : public std::runtime_error {
 public:
  CommandError(ExitCode code, const std::string& what) : std::runtime_error(what), code_(code) {}
  ExitCode code() const { return code_; }

 private:
  ExitCode code_;
};

// A file a command reads or writes, with the flag that named it ("--plan", "FILE").
struct NamedPath {
  std::string flag;
  std::string path;
};

// --robot FILE and --set section.key=value, shared by every command that reads a robot.
struct RobotOptions {
  std::string path;
  std::vector<std::string> overrides;
  // --floor and --inflate: shorthands for --set maps.floor=... and maps.inflate_m=...
  std::string floor;
  std::string inflate_m;

  void AddTo(CLI::App* command);
  // Adds --floor and --inflate (commands that read a map).
  void AddMapConditioningTo(CLI::App* command);
  robot::Robot Load() const;  // throws robot::RobotFileError (an InputError) on a bad file
  NamedPath Input() const { return {"--robot", path}; }
};

// Prints `summary` as one JSON object on stdout (the --json contract).
void PrintJson(const nlohmann::json& summary);

// {energy_j, duration_s, length_m} of a plan segment or a plan total.
template <class Figures>
nlohmann::json CostJson(const Figures& c) {
  return {{"energy_j", c.energy_j}, {"duration_s", c.duration_s}, {"length_m", c.length_m}};
}

// What map conditioning did, as JSON (map info, plan --json).
nlohmann::json ConditioningJson(const maps::ConditioningReport& report);

// A flag's comma-separated numbers ("1,2.5,-3"); throws CommandError(kExitBadInput)
// naming the flag and the item that is not a finite number.
std::vector<double> ParseNumberList(const std::string& text, const std::string& flag);

// The number checks of every command's flags (CLI11 validators on the value as
// converted to double). A range check alone lets NaN through (every comparison with it
// is false), so each one also refuses non-finite values.
CLI::Validator FiniteNumber();                     // any finite number
CLI::Validator FiniteRange(double lo, double hi);  // finite, in [lo, hi]
CLI::Validator FinitePositive();                   // finite, > 0

// Adds FiniteNumber to every floating-point option of `app` and its subcommands, and
// refuses a negative value for every unsigned one (CLI11 wraps "-1" to 2^64 - 1 for a
// 64-bit unsigned): no numeric flag can pass NaN, inf or a wrapped count to a command.
void RequireFiniteNumbers(CLI::App& app);

// The map file at `path` and its models under the robot's ground rules
// (maps::LoadMapModels); throws maps::MapFileError (an InputError) when the file cannot
// be used.
maps::LoadedMapModels LoadMapModelsOrFail(const std::string& path, const robot::Robot& robot,
                                          const maps::MapModelOptions& options = {});

// Refuses a run whose output is one of its inputs, or another of its outputs: throws
// CommandError(kExitBadInput) naming both flags. Files are compared by identity
// (formats::SameFile: st_dev and st_ino), so another spelling, a symlink or a hard link
// is caught too; an output that does not exist yet is nobody's input. Empty paths are
// skipped.
void RefuseOutputsOverInputs(const std::vector<NamedPath>& outputs, const std::vector<NamedPath>& inputs);

// Each command file registers a function that adds its subcommand(s) to the app.
using CommandAdder = void (*)(CLI::App& app);
struct CommandRegistration {
  CommandRegistration(int order, CommandAdder adder);
};
void AddRegisteredCommands(CLI::App& app);

// Parses the command line into `app` and runs the chosen command; prints the message
// of an error ("capsule: ...") and returns the exit code (see above).
int RunCommandLine(CLI::App& app, int argc, char** argv);

}  // namespace capsule::apps

// In a command file: CAPSULE_REGISTER_COMMAND(AddSimulateCommand, 20);
// `order` sets the order of `capsule --help`.
#define CAPSULE_REGISTER_COMMAND(adder, order) \
  static const ::capsule::apps::CommandRegistration capsule_registration_##adder(order, adder)
