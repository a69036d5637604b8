// Unit factors for the tests' literals (tests only).
#pragma once

#include <cmath>

namespace capsule::test_support {

constexpr double kDeg = M_PI / 180;  // one degree [rad]

}  // namespace capsule::test_support
