// Reading, overriding, validating and writing robot files (YAML).
//
// A robot file has one mapping per section of robot.h (body, geometry, wheels,
// rotors, servos, power, battery, control.*, planning, maps, sim); every key is
// required, unknown keys are errors, and each value is range-checked. Dotted keys
// ("rotors.max_thrust_n") name a value everywhere: in --set, in error messages, in
// `capsule fit` output. The shipped default is robot/capsulebot.yaml, compiled in.
#pragma once

#include <map>
#include <stdexcept>
#include <string>
#include <vector>

#include "capsule/formats/input_error.h"
#include "capsule/robot/robot.h"

namespace capsule::robot {

// Bad robot file or override; what() names the origin (file or --set) and the key.
class RobotFileError : public InputError {
 public:
  using InputError::InputError;
};

// The text of the shipped capsulebot.yaml.
const std::string& DefaultRobotYaml();

// The largest robot file read (a complete one is about 10 kB); a larger file or text is
// refused before it is parsed, as yaml-cpp's tree of it would take about a hundred
// times its size.
constexpr std::size_t kMaxRobotFileBytes = 1 << 20;

// Parses and validates a robot file's text; `origin` names it in errors.
Robot ParseRobotYaml(const std::string& text, const std::string& origin);

// Reads `path` (the shipped default when empty), applies each "section.key=value"
// override in order, then validates the result as a whole.
Robot LoadRobot(const std::string& path, const std::vector<std::string>& overrides = {});

// Applies one "section.key=value" assignment (value in YAML syntax, e.g. "[1,2,3]").
void ApplyOverride(Robot& robot, const std::string& assignment);

// Checks ranges and cross-field consistency; throws RobotFileError naming `origin`.
void Validate(const Robot& robot, const std::string& origin);

// "normalised" or "pwm_us", as the robot file writes it.
const char* ToString(MotorCommandUnit unit);

// Every dotted key, in file order.
std::vector<std::string> RobotKeys();

// Scalar access by dotted key for tools that treat the robot as parameters
// (system identification). Array entries are addressed as "body.inertia_kg_m2[1]".
double GetParameter(const Robot& robot, const std::string& key);
void SetParameter(Robot& robot, const std::string& key, double value);

// Writes a complete robot file; `comments` maps a dotted key to a trailing comment
// (e.g. the source of a fitted value).
std::string EmitRobotYaml(const Robot& robot,
                          const std::map<std::string, std::string>& comments = {});

}  // namespace capsule::robot
