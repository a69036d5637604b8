#include "capsule/robot/robot_file.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

#include "support/error_text.h"

namespace capsule::robot {
namespace {

std::string ErrorOf(const std::string& yaml) {
  return test_support::ErrorText<RobotFileError>([&] { ParseRobotYaml(yaml, "test.yaml"); });
}

std::string Replace(std::string text, const std::string& from, const std::string& to) {
  auto pos = text.find(from);
  EXPECT_NE(pos, std::string::npos) << from;
  return text.replace(pos, from.size(), to);
}

TEST(RobotFile, DefaultParsesWithThePapersNumbers) {
  const Robot r = LoadRobot("");
  EXPECT_EQ(r.name, "capsulebot");
  EXPECT_DOUBLE_EQ(r.body.mass_kg, 1.8);
  EXPECT_DOUBLE_EQ(r.geometry.rotor_spacing_m, 0.30);
  EXPECT_DOUBLE_EQ(r.planning.wheel_power_w, 5.25);
  EXPECT_DOUBLE_EQ(r.planning.air_power_factor, 1.0);
  EXPECT_EQ(r.maps.unknown_space_roll, UnknownSpace::kHeadRoom);
  EXPECT_EQ(r.maps.unknown_space_fly, UnknownSpace::kObstacle);
  EXPECT_EQ(r.maps.floor, "auto");
  EXPECT_DOUBLE_EQ(r.maps.sensor_blind_band_m, 0.2);
  EXPECT_EQ(r.sim.substeps, 1);
}

TEST(RobotFile, UnknownKeyIsNamed) {
  const std::string bad = Replace(DefaultRobotYaml(), "  mass_kg: 1.8", "  mass_kg: 1.8\n  colour: red");
  EXPECT_NE(ErrorOf(bad).find("'body.colour': unknown key"), std::string::npos) << ErrorOf(bad);
  EXPECT_NE(ErrorOf(bad).find("test.yaml"), std::string::npos);
}

TEST(RobotFile, MissingValueIsNamed) {
  const std::string bad = Replace(DefaultRobotYaml(), "  max_thrust_n: 27.0\n", "");
  EXPECT_NE(ErrorOf(bad).find("'rotors.max_thrust_n': missing value"), std::string::npos)
      << ErrorOf(bad);
}

// YAML's complex keys ("? key: value" at the start of a line makes the key a mapping)
// are refused as bad input, with the section they stand in.
TEST(RobotFile, KeysThatAreNotNamesAreRejected) {
  std::string text = DefaultRobotYaml();
  const std::string rolling = "  rolling_resistance:";
  text.insert(text.find(rolling), "? inertia_kg_m2: 0.0006\n");
  EXPECT_THROW(ParseRobotYaml(text, "complex.yaml"), RobotFileError);
  try {
    ParseRobotYaml(text, "complex.yaml");
  } catch (const RobotFileError& e) {
    EXPECT_NE(std::string(e.what()).find("'(top level)': a key that is not a name"), std::string::npos) << e.what();
  }
  try {
    ParseRobotYaml("body:\n  ? [a, b]\n  : 1\n", "nested.yaml");
    ADD_FAILURE() << "a list as a key was read";
  } catch (const RobotFileError& e) {
    EXPECT_NE(std::string(e.what()).find("nested.yaml: 'body': a key that is not a name"), std::string::npos) << e.what();
  }
}

TEST(RobotFile, NegativeMassIsRejected) {
  const std::string bad = Replace(DefaultRobotYaml(), "mass_kg: 1.8", "mass_kg: -1.8");
  EXPECT_NE(ErrorOf(bad).find("'body.mass_kg': value -1.8 is outside"), std::string::npos)
      << ErrorOf(bad);
}

TEST(RobotFile, InconsistentGeometryIsRejected) {
  const std::string bad = Replace(DefaultRobotYaml(), "rotor_spacing_m: 0.30", "rotor_spacing_m: 0.60");
  EXPECT_NE(ErrorOf(bad).find("'geometry.rotor_spacing_m': inconsistent"), std::string::npos)
      << ErrorOf(bad);
  const std::string light_body = Replace(DefaultRobotYaml(), "[0.0142, 0.0107, 0.0142]", "[0.0142, 0.0010, 0.0142]");
  EXPECT_NE(ErrorOf(light_body).find("'body.inertia_kg_m2': inconsistent"), std::string::npos)
      << ErrorOf(light_body);
  const std::string heavy = Replace(DefaultRobotYaml(), "mass_kg: 1.8", "mass_kg: 6.0");
  EXPECT_NE(ErrorOf(heavy).find("'rotors.max_thrust_n': inconsistent"), std::string::npos)
      << ErrorOf(heavy);
}

TEST(RobotFile, NotANumberIsRejected) {
  const std::string bad = Replace(DefaultRobotYaml(), "mass_kg: 1.8", "mass_kg: heavy");
  EXPECT_NE(ErrorOf(bad).find("'body.mass_kg': expected a number"), std::string::npos);
  EXPECT_NE(ErrorOf("{{{").find("not valid YAML"), std::string::npos);
  EXPECT_NE(ErrorOf("- a\n- b\n").find("expected a mapping"), std::string::npos);
}

TEST(RobotFile, OverridesApplyAndValidate) {
  Robot r = LoadRobot("", {"planning.air_power_factor=0.04", "body.inertia_kg_m2=[0.02, 0.02, 0.03]",
                           "maps.unknown_space_fly=free", "maps.floor=0.25"});
  EXPECT_DOUBLE_EQ(r.planning.air_power_factor, 0.04);
  EXPECT_DOUBLE_EQ(r.body.inertia_kg_m2[2], 0.03);
  EXPECT_EQ(r.maps.unknown_space_fly, UnknownSpace::kFree);
  EXPECT_EQ(r.maps.floor, "0.25");
  EXPECT_THROW(LoadRobot("", {"planning.air_power=20"}), RobotFileError);
  EXPECT_THROW(LoadRobot("", {"planning=20"}), RobotFileError);
  EXPECT_THROW(LoadRobot("", {"body.mass_kg=-2"}), RobotFileError);
  EXPECT_THROW(LoadRobot("", {"body.mass_kg"}), RobotFileError);
  EXPECT_THROW(LoadRobot("", {"maps.unknown_space_fly=maybe"}), RobotFileError);
  EXPECT_THROW(LoadRobot("", {"maps.unknown_space_fly=head_room"}), RobotFileError);
  EXPECT_THROW(LoadRobot("", {"maps.floor=low"}), RobotFileError);
  EXPECT_THROW(LoadRobot("", {"maps.floor=0.2m"}), RobotFileError);
  try {
    LoadRobot("", {"planning.air_power=20"});
  } catch (const RobotFileError& e) {
    EXPECT_NE(std::string(e.what()).find("--set planning.air_power=20"), std::string::npos);
  }
}

TEST(RobotFile, MissingFileIsNamed) {
  try {
    LoadRobot("/nonexistent/robot.yaml");
    FAIL();
  } catch (const RobotFileError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/robot.yaml: cannot open"), std::string::npos);
  }
}

TEST(RobotFile, EmitRoundTrips) {
  Robot r = LoadRobot("", {"rotors.max_thrust_n=25.5", "geometry.rotor_height_m=-0.021"});
  const std::string text = EmitRobotYaml(r, {{"rotors.max_thrust_n", "fitted"}});
  EXPECT_NE(text.find("max_thrust_n: 25.5  # fitted"), std::string::npos);
  const Robot back = ParseRobotYaml(text, "emitted");
  for (const auto& key : RobotKeys()) {
    if (key == "name" || key == "maps.unknown_space_roll" || key == "maps.unknown_space_fly" ||
        key == "maps.floor" || key == "sim.substeps" || key == "sim.estimator_in_loop") {
      continue;
    }
    if (key == "maps.transform_rpy_deg" || key == "maps.transform_translation_m") continue;  // arrays
    if (key.rfind("airframe.", 0) == 0) continue;  // not numbers; tests/sysid/multirotor_test.cc
    if (key.find("inertia_kg_m2") != std::string::npos && key.rfind("body.", 0) == 0) continue;
    if (key.find("_1_s") != std::string::npos || key.find("rate_") != std::string::npos ||
        key == "geometry.size_m" || key == "control.aerial.rate_integral_limit_n_m") {
      continue;  // arrays: checked below
    }
    EXPECT_DOUBLE_EQ(GetParameter(back, key), GetParameter(r, key)) << key;
  }
  EXPECT_EQ(back.body.inertia_kg_m2, r.body.inertia_kg_m2);
  EXPECT_EQ(back.control.aerial.rate_p, r.control.aerial.rate_p);
  EXPECT_EQ(back.name, r.name);
  EXPECT_EQ(back.sim.substeps, r.sim.substeps);
  EXPECT_EQ(back.sim.estimator_in_loop, r.sim.estimator_in_loop);
  EXPECT_EQ(back.control.estimator.accel_gain_1_s, r.control.estimator.accel_gain_1_s);
  EXPECT_EQ(back.control.estimator.gyro_bias_gain_1_s2, r.control.estimator.gyro_bias_gain_1_s2);
}

TEST(RobotFile, ParameterAccessByKey) {
  Robot r = LoadRobot("");
  EXPECT_DOUBLE_EQ(GetParameter(r, "body.inertia_kg_m2[1]"), r.body.inertia_kg_m2[1]);
  SetParameter(r, "body.inertia_kg_m2[1]", 0.02);
  EXPECT_DOUBLE_EQ(r.body.inertia_kg_m2[1], 0.02);
  EXPECT_THROW(GetParameter(r, "body.inertia_kg_m2"), RobotFileError);
  EXPECT_THROW(GetParameter(r, "body.nothing"), RobotFileError);
  EXPECT_THROW(GetParameter(r, "name"), RobotFileError);
}

// The fuzz corpus (tests/robot/fuzz/corpus/, replayed by robot_file_fuzz_corpus_test)
// is seeded from the robot files as they are (scripts/robot_fuzz_seeds.py): inputs that
// read as a valid robot, the shipped one's every key among them. A corpus that predates
// a key the reader now needs holds none, and reaches nothing past the missing key.
TEST(RobotFileFuzzCorpus, HoldsValidRobotFilesOfTheCurrentKeys) {
  const std::filesystem::path dir = std::filesystem::path(CAPSULE_SOURCE_DIR) / "tests/robot/fuzz/corpus";
  int valid = 0, shipped_keys = 0;
  const std::string shipped = EmitRobotYaml(LoadRobot(""));
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    std::ifstream in(entry.path(), std::ios::binary);
    const std::string text((std::istreambuf_iterator<char>(in)), {});
    try {
      const Robot r = ParseRobotYaml(text, entry.path().string());
      ++valid;
      if (r.name == "capsulebot" && EmitRobotYaml(r) == shipped) ++shipped_keys;
    } catch (const RobotFileError&) {
    }
  }
  EXPECT_GE(valid, 2) << "valid robot files in " << dir << ": regenerate the seeds (docs/building.md)";
  EXPECT_GE(shipped_keys, 1) << "no input in " << dir << " reads as the shipped robot";
}

}  // namespace
}  // namespace capsule::robot
