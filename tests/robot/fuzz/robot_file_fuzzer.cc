// libFuzzer entry point of the robot-file reader (yaml-cpp's parser, then capsule's
// keys, ranges and consistency checks): any bytes give a validated robot or a
// RobotFileError (capsule::InputError), never a crash, a hang or a sanitizer report.
#include <cstddef>
#include <cstdint>
#include <string>

#include "capsule/robot/robot_file.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  try {
    const capsule::robot::Robot r =
        capsule::robot::ParseRobotYaml(std::string(reinterpret_cast<const char*>(data), size), "fuzz");
    (void)r;
  } catch (const capsule::robot::RobotFileError&) {
  }
  return 0;
}
