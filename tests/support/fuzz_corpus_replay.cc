// Replays a libFuzzer corpus through its fuzz target in every regular build: each kept
// input must pass the target's checks (the target aborts or throws otherwise). The
// corpus folder, relative to the source tree, is CAPSULE_FUZZ_CORPUS; the target's .cc
// is compiled into the same test. CAPSULE_FUZZ_SUITE names the test suite: each
// replay's CTest test has a name of its own (CTest sets properties by name).
#include <gtest/gtest.h>

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <vector>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size);

namespace {

TEST(CAPSULE_FUZZ_SUITE, EveryKeptInputPassesTheFuzzTarget) {
  const std::filesystem::path dir = std::filesystem::path(CAPSULE_SOURCE_DIR) / CAPSULE_FUZZ_CORPUS;
  std::size_t files = 0;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    std::ifstream in(entry.path(), std::ios::binary);
    const std::vector<std::uint8_t> bytes((std::istreambuf_iterator<char>(in)), {});
    EXPECT_EQ(LLVMFuzzerTestOneInput(bytes.data(), bytes.size()), 0) << entry.path();
    ++files;
  }
  EXPECT_GT(files, 10u) << dir;
}

}  // namespace
