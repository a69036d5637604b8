// The shipped default robot file, loaded once per test program (tests only).
#pragma once

#include "capsule/robot/robot_file.h"

namespace capsule::test_support {

inline const robot::Robot& DefaultRobot() {
  static const robot::Robot r = robot::LoadRobot("");
  return r;
}

}  // namespace capsule::test_support
