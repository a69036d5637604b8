// The plan.json and trajectory.json readers refuse a file or a text larger than their
// cap before it is parsed, with an InputError that names the file, its size and the
// cap; a file of exactly the cap is read (and then parsed).
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <string>

#include "capsule/formats/plan.h"
#include "capsule/formats/trajectory.h"

namespace capsule::formats {
namespace {

// A file of `bytes` spaces (valid as no JSON at all: the parser, not the cap, refuses it).
std::string SpacesFile(const std::string& name, std::size_t bytes) {
  const std::string path = std::string(CAPSULE_BINARY_DIR) + "/" + name;
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  const std::string chunk(1 << 16, ' ');
  for (std::size_t left = bytes; left > 0;) {
    const std::size_t n = std::min(left, chunk.size());
    out.write(chunk.data(), static_cast<std::streamsize>(n));
    left -= n;
  }
  return path;
}

template <class Read>
std::string InputErrorOf(Read read) {
  try {
    read();
  } catch (const InputError& e) {
    return e.what();
  }
  return "no error";
}

// One reader's cap: a file of cap + 1 bytes is refused naming the file, its size and the
// cap; one of exactly the cap is parsed (and refused as `not_json`); a text of cap + 1
// bytes is refused the same way, with the reader's own FileError.
template <class FileError, class ReadFile, class ReadText>
void ExpectCap(const std::string& name, std::size_t cap, const std::string& kind, const std::string& not_json,
               ReadFile read_file, ReadText read_text) {
  const std::string too_large = std::to_string(cap + 1) + " bytes, larger than " + kind + " can be (" +
                                std::to_string(cap) + " bytes)";
  const std::string over = SpacesFile(name + "_over.json", cap + 1);
  const std::string msg = InputErrorOf([&] { read_file(over); });
  EXPECT_NE(msg.find(over), std::string::npos) << msg;
  EXPECT_NE(msg.find(too_large), std::string::npos) << msg;
  std::remove(over.c_str());

  const std::string at = SpacesFile(name + "_at.json", cap);
  const std::string parsed = InputErrorOf([&] { read_file(at); });
  EXPECT_NE(parsed.find(not_json), std::string::npos) << parsed;
  std::remove(at.c_str());

  const std::string text(cap + 1, ' ');
  const std::string text_msg = InputErrorOf([&] { read_text(text, "text.json"); });
  EXPECT_NE(text_msg.find("text.json"), std::string::npos) << text_msg;
  EXPECT_NE(text_msg.find(too_large), std::string::npos) << text_msg;
  EXPECT_THROW(read_text(text, "text.json"), FileError);
}

TEST(FileSize, PlanFilesOverTheCapAreRefusedBeforeParsing) {
  EXPECT_EQ(kMaxPlanFileBytes, 16u << 20);
  ExpectCap<PlanFileError>("file_size_plan", kMaxPlanFileBytes, "a plan.json", "not JSON", ReadPlanFile,
                           PlanFromJsonText);
}

TEST(FileSize, TrajectoryFilesOverTheCapAreRefusedBeforeParsing) {
  EXPECT_EQ(kMaxTrajectoryFileBytes, 64u << 20);
  ExpectCap<TrajectoryFileError>("file_size_trajectory", kMaxTrajectoryFileBytes, "a trajectory.json",
                                 "not valid JSON", ReadTrajectoryFile, TrajectoryFromJsonText);
}

}  // namespace
}  // namespace capsule::formats
