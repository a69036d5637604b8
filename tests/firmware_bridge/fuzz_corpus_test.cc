// Replays the libFuzzer corpus (tests/firmware_bridge/fuzz_corpus/) through the fuzz
// target's checks in every regular build, and feeds the parser random garbage.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <random>
#include <vector>

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size);

namespace {

TEST(FuzzCorpusTest, EveryCorpusInputPassesTheFuzzTargetChecks) {
  const std::filesystem::path dir =
      std::filesystem::path(CAPSULE_SOURCE_DIR) / "tests/firmware_bridge/fuzz_corpus";
  size_t files = 0;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    std::ifstream in(entry.path(), std::ios::binary);
    const std::vector<uint8_t> bytes((std::istreambuf_iterator<char>(in)), {});
    EXPECT_EQ(LLVMFuzzerTestOneInput(bytes.data(), bytes.size()), 0) << entry.path();
    ++files;
  }
  EXPECT_GT(files, 100u);
}

TEST(FuzzCorpusTest, RandomGarbageNeverBreaksTheParser) {
  std::mt19937 rng(11);
  std::uniform_int_distribution<int> byte(0, 255);
  for (int run = 0; run < 2000; ++run) {
    std::vector<uint8_t> data(1 + rng() % 600);
    for (auto& b : data) b = static_cast<uint8_t>(byte(rng));
    // Plant start markers so that the header paths are exercised too.
    for (size_t i = 1; i < data.size(); i += 1 + rng() % 40) data[i] = (rng() & 1) ? 0xFD : 0xFE;
    EXPECT_EQ(LLVMFuzzerTestOneInput(data.data(), data.size()), 0);
  }
}

}  // namespace
