#include "facefit/util/atomic_file.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "facefit/util/errors.h"
#include "support/test_data.h"

namespace facefit {
namespace {
namespace fs = std::filesystem;

std::string ReadAll(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

TEST(AtomicOutputFile, CommitRenamesAndLeavesNoTemporary) {
  const std::string dir = testing::MakeTempDir("atomic");
  const std::string path = dir + "/out.txt";
  WriteFileAtomically(path, "hello");
  EXPECT_EQ(ReadAll(path), "hello");
  int entries = 0;
  for (const auto& entry : fs::directory_iterator(dir)) entries += entry.is_regular_file();
  EXPECT_EQ(entries, 1);
}

TEST(AtomicOutputFile, AbandonedWriteLeavesNothing) {
  const std::string dir = testing::MakeTempDir("atomic");
  const std::string path = dir + "/out.txt";
  {
    AtomicOutputFile out(path);
    out.stream() << "partial";
  }
  EXPECT_FALSE(fs::exists(path));
  EXPECT_TRUE(fs::is_empty(dir));
}

TEST(AtomicOutputFile, UnwritableDirectoryIsInputError) {
  EXPECT_THROW(WriteFileAtomically("/nonexistent-dir/x/out.txt", "x"), InputError);
}

TEST(CheckOutputIsNotInput, RefusesSamePathSpelledDifferently) {
  const std::string dir = testing::MakeTempDir("atomic");
  WriteFileAtomically(dir + "/in.obj", "v 0 0 0\n");
  EXPECT_THROW(CheckOutputIsNotInput(dir + "/./in.obj", {dir + "/in.obj"}), InputError);
  EXPECT_NO_THROW(CheckOutputIsNotInput(dir + "/out.obj", {dir + "/in.obj"}));
}

}  // namespace
}  // namespace facefit
