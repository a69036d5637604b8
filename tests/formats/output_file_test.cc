// formats::OutputFile: the target changes only on Commit(), a dropped file leaves no
// temporary behind, permissions of a replaced file are kept, and SameFile sees file
// identity through other names.
#include "capsule/formats/output_file.h"

#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "support/test_text.h"

namespace capsule::formats {
namespace {

std::string Dir(const std::string& name) {
  const std::string dir = ::testing::TempDir() + "/capsule_output_file_" + name;
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

using test_support::ReadText;

std::size_t Entries(const std::string& dir) {
  std::size_t n = 0;
  for (const auto& e : std::filesystem::directory_iterator(dir)) n += e.exists();
  return n;
}

TEST(OutputFile, TargetChangesOnlyOnCommit) {
  const std::string dir = Dir("commit"), path = dir + "/a.txt";
  WriteFileAtomically(path, "old");
  {
    OutputFile out(path);
    out.Write(std::string(200000, 'x'));  // more than one buffer
    EXPECT_EQ(ReadText(path), "old");
    EXPECT_EQ(Entries(dir), 2u);  // the target and the temporary file beside it
    out.Commit();
  }
  EXPECT_EQ(ReadText(path), std::string(200000, 'x'));
  EXPECT_EQ(Entries(dir), 1u);
}

TEST(OutputFile, DroppedFileLeavesTheOldOneAndNoTemporary) {
  const std::string dir = Dir("drop"), path = dir + "/a.txt";
  WriteFileAtomically(path, "old");
  {
    OutputFile out(path);
    out.Write("new");
  }
  EXPECT_EQ(ReadText(path), "old");
  EXPECT_EQ(Entries(dir), 1u);
}

TEST(OutputFile, KeepsThePermissionsOfTheFileItReplaces) {
  const std::string dir = Dir("mode"), path = dir + "/a.txt";
  WriteFileAtomically(path, "old");
  ASSERT_EQ(chmod(path.c_str(), 0640), 0);
  WriteFileAtomically(path, "new");
  struct stat st {};
  ASSERT_EQ(stat(path.c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 0777, 0640u);
}

TEST(OutputFile, FolderThatDoesNotExistIsAnOutputError) {
  try {
    WriteFileAtomically(Dir("missing") + "/no/such/folder/a.txt", "x");
    FAIL() << "no error";
  } catch (const OutputError& e) {
    EXPECT_NE(std::string(e.what()).find("no/such/folder/a.txt"), std::string::npos) << e.what();
  }
}

TEST(SameFile, SeesHardLinksAndSymlinksNotNames) {
  const std::string dir = Dir("same");
  WriteFileAtomically(dir + "/a", "a");
  WriteFileAtomically(dir + "/b", "a");
  ASSERT_EQ(link((dir + "/a").c_str(), (dir + "/hard").c_str()), 0);
  ASSERT_EQ(symlink((dir + "/a").c_str(), (dir + "/soft").c_str()), 0);
  EXPECT_TRUE(SameFile(dir + "/a", dir + "/hard"));
  EXPECT_TRUE(SameFile(dir + "/a", dir + "/soft"));
  EXPECT_TRUE(SameFile(dir + "/a", dir + "/../" + std::filesystem::path(dir).filename().string() + "/a"));
  EXPECT_FALSE(SameFile(dir + "/a", dir + "/b"));  // same bytes, another file
  EXPECT_FALSE(SameFile(dir + "/a", dir + "/missing"));
  EXPECT_FALSE(SameFile("", ""));
}

}  // namespace
}  // namespace capsule::formats
