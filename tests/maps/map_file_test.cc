// Loading OctoMap files: round trips through .bt and .ot, the shared real map, and
// every way a file can be bad (missing, empty, not OctoMap, truncated, corrupt, wrong
// tree type, inconsistent header, no ground).
#include <gtest/gtest.h>
#include <octomap/ColorOcTree.h>
#include <octomap/OcTree.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>

#include "capsule/maps/map_file.h"
#include "support/error_text.h"
#include "support/shared_data.h"
#include "support/test_text.h"

namespace capsule::maps {
namespace {

// 12 x 10 x 8 voxels at 0.1 m: ground slab 2 voxels, a block, free air, a little unknown.
VoxelGrid SmallGrid() {
  VoxelGrid g(0.1, {-3, 2, -2}, {12, 10, 8});
  g.FillBox({0, 0, 0}, {12, 10, 2}, Voxel::kOccupied);
  g.FillBox({0, 0, 2}, {12, 10, 8}, Voxel::kFree);
  g.FillBox({4, 3, 2}, {7, 5, 5}, Voxel::kOccupied);
  g.FillBox({9, 8, 6}, {11, 10, 8}, Voxel::kUnknown);
  return g;
}

std::string ErrorOf(const std::string& bytes) {
  return test_support::ErrorText<MapFileError>([&] { LoadMapFromBytes(bytes, "test.bt"); });
}

void ExpectSameStates(const VoxelGrid& a, const VoxelGrid& b) {
  ASSERT_EQ(a.min_index(), b.min_index());
  ASSERT_EQ(a.size(), b.size());
  EXPECT_DOUBLE_EQ(a.resolution_m(), b.resolution_m());
  EXPECT_TRUE(a.voxels() == b.voxels());
}

TEST(MapFile, BinaryRoundTripKeepsEveryVoxel) {
  const VoxelGrid g = SmallGrid();
  const LoadedMap m = LoadMapFromBytes(MapToBtBytes(g), "small.bt");
  ExpectSameStates(g, m.grid);
  EXPECT_EQ(m.info.tree_type, "OcTree");
  EXPECT_NEAR(m.info.min_m[0], -0.3, 1e-12);
  EXPECT_NEAR(m.info.max_m[2], 0.6, 1e-12);
  // 12*10*2 + 3*2*3 occupied voxels; 2*2*2 unknown.
  EXPECT_NEAR(m.info.occupied_volume_m3, (240 + 18) * 1e-3, 1e-9);
  EXPECT_NEAR(m.info.unknown_volume_m3, 8e-3, 1e-9);
  EXPECT_NEAR(m.info.free_volume_m3, (960 - 258 - 8) * 1e-3, 1e-9);
}

TEST(MapFile, ReadsFullOcTreeAndColorOcTree) {
  const VoxelGrid g = SmallGrid();
  octomap::OcTree tree(0.1);
  std::istringstream bt(MapToBtBytes(g));
  ASSERT_TRUE(tree.readBinary(bt));
  std::ostringstream ot;
  ASSERT_TRUE(tree.write(ot));
  ExpectSameStates(g, LoadMapFromBytes(ot.str(), "small.ot").grid);

  octomap::ColorOcTree color(0.1);
  for (auto it = tree.begin_leafs(); it != tree.end_leafs(); ++it) {
    const double size = it.getSize();
    const int cells = static_cast<int>(std::lround(size / 0.1));
    for (int dx = 0; dx < cells; ++dx)
      for (int dy = 0; dy < cells; ++dy)
        for (int dz = 0; dz < cells; ++dz) {
          const octomap::point3d p(it.getX() - size / 2 + (dx + 0.5) * 0.1, it.getY() - size / 2 + (dy + 0.5) * 0.1,
                                   it.getZ() - size / 2 + (dz + 0.5) * 0.1);
          color.updateNode(p, tree.isNodeOccupied(*it));
        }
  }
  std::ostringstream cot;
  ASSERT_TRUE(color.write(cot));
  const LoadedMap m = LoadMapFromBytes(cot.str(), "small_color.ot");
  EXPECT_EQ(m.info.tree_type, "ColorOcTree");
  ExpectSameStates(g, m.grid);
}

TEST(MapFile, MissingEmptyAndForeignFilesAreNamed) {
  try {
    LoadMap("/nonexistent/dir/map.bt");
    FAIL() << "no error";
  } catch (const MapFileError& e) {
    EXPECT_NE(std::string(e.what()).find("'/nonexistent/dir/map.bt': does not exist"), std::string::npos) << e.what();
  }
  try {
    LoadMap("/tmp");
    FAIL() << "no error";
  } catch (const MapFileError& e) {
    EXPECT_NE(std::string(e.what()).find("is a directory"), std::string::npos) << e.what();
  }
  EXPECT_NE(ErrorOf("").find("the file is empty"), std::string::npos);
  EXPECT_NE(ErrorOf("ply\nformat ascii 1.0\n").find("not an OctoMap file"), std::string::npos);
}

TEST(MapFile, EveryTruncationIsRejected) {
  const std::string bytes = MapToBtBytes(SmallGrid());
  const std::size_t data = bytes.find("data\n") + 5;
  ASSERT_LT(data, bytes.size());
  for (std::size_t n = 0; n < bytes.size(); ++n) {
    const std::string e = ErrorOf(bytes.substr(0, n));
    ASSERT_FALSE(e.empty()) << "prefix of " << n << " bytes was accepted";
    if (n > data) {
      EXPECT_NE(e.find("truncated: tree data ends inside node"), std::string::npos) << e;
    }
  }
}

TEST(MapFile, CorruptBytesGiveAMapOrAnError) {
  const std::string bytes = MapToBtBytes(SmallGrid());
  const std::size_t data = bytes.find("data\n") + 5;
  std::mt19937 rng(7);
  int rejected = 0;
  for (std::size_t pos = data; pos < bytes.size(); ++pos) {
    for (int trial = 0; trial < 3; ++trial) {
      std::string bad = bytes;
      bad[pos] = static_cast<char>(rng() & 0xFF);
      try {
        LoadMapFromBytes(bad, "corrupt.bt");
      } catch (const MapFileError& e) {
        ++rejected;
        const std::string w = e.what();
        EXPECT_TRUE(w.find("corrupt") != std::string::npos || w.find("truncated") != std::string::npos ||
                    w.find("no occupied") != std::string::npos || w.find("no known") != std::string::npos)
            << w;
      }
    }
  }
  EXPECT_GT(rejected, 0);
  // An inner-node code where only leaves may be: the first data byte all ones on a
  // one-node tree goes below depth 16 eventually or runs out of bytes.
  std::string deep = bytes.substr(0, data) + std::string(40, '\xFF');
  const std::string e = ErrorOf(deep);
  EXPECT_TRUE(e.find("truncated") != std::string::npos || e.find("maximum depth") != std::string::npos) << e;
}

TEST(MapFile, HeaderProblemsAreNamed) {
  const std::string bytes = MapToBtBytes(SmallGrid());
  auto replace = [&](const std::string& from, const std::string& to) {
    return test_support::ReplacedOnce(bytes, from, to);
  };
  EXPECT_NE(ErrorOf(replace("id OcTree", "id ColorOcTree")).find("tree type 'ColorOcTree' cannot be used"),
            std::string::npos);
  EXPECT_NE(ErrorOf(replace("res 0.1", "res -1")).find("is not a resolution"), std::string::npos);
  const std::size_t size_pos = bytes.find("size ");
  const std::size_t eol = bytes.find('\n', size_pos);
  std::string wrong_size = bytes;
  wrong_size.replace(size_pos, eol - size_pos, "size 3");
  EXPECT_NE(ErrorOf(wrong_size).find("the header says 3 nodes"), std::string::npos) << ErrorOf(wrong_size);
  EXPECT_NE(ErrorOf(bytes + "xyz").find("3 bytes after the end of the tree data"), std::string::npos);
  const std::string stamped = "# Octomap OcTree file\nid OcTreeStamped\nsize 1\nres 0.1\ndata\n" + std::string(9, '\0');
  EXPECT_NE(ErrorOf(stamped).find("tree type 'OcTreeStamped' cannot be used"), std::string::npos);
}

TEST(MapFile, AMapWithoutOccupiedVoxelsHasNoGround) {
  VoxelGrid g(0.1, {0, 0, 0}, {4, 4, 4});
  g.FillBox({0, 0, 0}, {4, 4, 4}, Voxel::kFree);
  EXPECT_NE(ErrorOf(MapToBtBytes(g)).find("no occupied voxel, so no ground"), std::string::npos);
}

TEST(MapFile, SharedGeb079) {
  CAPSULE_SHARED_FILE_OR_SKIP(path, "maps/geb079.bt");
  const LoadedMap m = LoadMap(path);
  EXPECT_DOUBLE_EQ(m.info.resolution_m, 0.08);
  EXPECT_EQ(m.info.tree_nodes, 532566u);  // docs of the shared data: 532k nodes
  // About 39 x 15 x 3.1 m.
  EXPECT_NEAR(m.info.max_m[0] - m.info.min_m[0], 38.96, 0.01);
  EXPECT_NEAR(m.info.max_m[1] - m.info.min_m[1], 14.96, 0.01);
  EXPECT_NEAR(m.info.max_m[2] - m.info.min_m[2], 3.12, 0.01);
  EXPECT_GT(m.info.occupied_leaves, 100000u);
  EXPECT_GT(m.info.free_leaves, 200000u);
}

}  // namespace
}  // namespace capsule::maps

namespace capsule::maps {
namespace {

// Every input of the fuzz corpus (tests/maps/fuzz_corpus/, grown by maps_load_fuzzer)
// gives a map or a MapFileError.
TEST(MapFile, FuzzCorpusLoadsOrIsRejected) {
  const std::filesystem::path dir = std::filesystem::path(CAPSULE_SOURCE_DIR) / "tests/maps/fuzz_corpus";
  int files = 0, loaded = 0;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    std::ifstream in(entry.path(), std::ios::binary);
    const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    ++files;
    try {
      LoadMapFromBytes(bytes, entry.path().filename().string(), std::size_t{64} << 20);
      ++loaded;
    } catch (const MapFileError&) {
    }
  }
  EXPECT_GT(files, 100);
  EXPECT_GT(loaded, 0);
}

}  // namespace
}  // namespace capsule::maps
