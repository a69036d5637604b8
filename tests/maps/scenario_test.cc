// The shipped scenario maps (maps/scenarios/) are what the generator writes today, and
// each scenario keeps the geometry docs/maps.md gives for it.
#include <gtest/gtest.h>

#include <fstream>
#include <sstream>
#include <string>

#include "capsule/maps/map_file.h"
#include "capsule/maps/scenarios.h"
#include "support/test_text.h"

namespace capsule::maps {
namespace {

using test_support::ReadText;

TEST(Scenarios, ShippedMapsAreRegenerable) {
  const std::string dir = std::string(CAPSULE_SOURCE_DIR) + "/maps/scenarios/";
  for (const std::string name : {"incline_cliff", "rough", "wall", "building", "canyon"}) {
    const std::string shipped = ReadText(dir + name + ".bt");
    ASSERT_FALSE(shipped.empty()) << dir + name + ".bt";
    EXPECT_TRUE(shipped == MapToBtBytes(MakeScenario(name, {}))) << name << ": run maps/scenarios/generate.sh";
  }
  ScenarioOptions hills;
  hills.size_m = 50;
  EXPECT_TRUE(ReadText(dir + "hills_50.bt") == MapToBtBytes(MakeScenario("hills", hills)));
}

TEST(Scenarios, BoundsResolutionAndExplicitFreeSpace) {
  const LoadedMap m = LoadMap(std::string(CAPSULE_SOURCE_DIR) + "/maps/scenarios/incline_cliff.bt");
  EXPECT_DOUBLE_EQ(m.info.resolution_m, 0.05);
  EXPECT_NEAR(m.info.min_m[0], 0.0, 1e-9);
  EXPECT_NEAR(m.info.max_m[0], 16.0, 1e-9);
  EXPECT_NEAR(m.info.max_m[1], 4.0, 1e-9);
  EXPECT_NEAR(m.info.min_m[2], -0.3, 1e-9);
  EXPECT_NEAR(m.info.max_m[2], 3.0, 1e-9);
  // Every voxel of the box is known: solid below the ground, free above it.
  EXPECT_NEAR(m.info.unknown_volume_m3, 0.0, 1e-6);
  EXPECT_NEAR(m.info.occupied_volume_m3 + m.info.free_volume_m3, 16.0 * 4.0 * 3.3, 1e-6);
}

TEST(Scenarios, BadOptionsAreRejected) {
  EXPECT_THROW(MakeScenario("moon", {}), ScenarioError);
  ScenarioOptions o;
  o.resolution_m = 0.0;
  EXPECT_THROW(MakeScenario("wall", o), ScenarioError);
  ScenarioOptions s;
  s.size_m = 100;
  EXPECT_THROW(MakeScenario("wall", s), ScenarioError);
  s.size_m = -1;
  EXPECT_THROW(MakeScenario("hills", s), ScenarioError);
  try {
    MakeScenario("moon", {});
  } catch (const ScenarioError& e) {
    EXPECT_NE(std::string(e.what()).find("unknown scenario 'moon' (known: incline_cliff, rough"), std::string::npos);
  }
}

}  // namespace
}  // namespace capsule::maps
