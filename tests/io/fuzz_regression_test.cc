// Replays every input the fuzz targets found (tests/fuzz/regressions/<parser>/, one folder per
// entry of fuzz::Parsers()) through the same entry points: each must parse into a sound result or
// throw InputError. A crash, a failed soundness CHECK or another exception fails the test.

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <set>
#include <string>
#include <typeinfo>

#include "fuzz/parse_input.h"

namespace facefit {
namespace {

namespace fs = std::filesystem;

// The folder beside this test's source (CMake compiles it by absolute path).
fs::path RegressionsDir() {
  return fs::path(__FILE__).parent_path().parent_path() / "fuzz" / "regressions";
}

std::string ReadBytes(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

class FuzzRegressionTest : public ::testing::TestWithParam<fuzz::Parser> {};

TEST_P(FuzzRegressionTest, EveryInputParsesOrThrowsInputError) {
  const fs::path dir = RegressionsDir() / GetParam().name;
  if (!fs::is_directory(dir)) GTEST_SKIP() << "no regression inputs for " << GetParam().name;
  int replayed = 0;
  for (const fs::directory_entry& entry : fs::directory_iterator(dir)) {
    if (!entry.is_regular_file()) continue;
    ++replayed;
    const std::string bytes = ReadBytes(entry.path());
    try {
      GetParam().parse(bytes);
    } catch (const InputError&) {
      // The expected answer to a bad file.
    } catch (const std::exception& error) {
      ADD_FAILURE() << entry.path().filename() << ": " << typeid(error).name()
                    << " instead of InputError: " << error.what();
    }
  }
  EXPECT_GT(replayed, 0) << dir << " holds no input files";
}

INSTANTIATE_TEST_SUITE_P(Parsers, FuzzRegressionTest, ::testing::ValuesIn(fuzz::Parsers()),
                         [](const ::testing::TestParamInfo<fuzz::Parser>& info) {
                           return std::string(info.param.name);
                         });

// Every folder of regressions belongs to a parser, so no input is silently left unreplayed.
TEST(FuzzRegression, EveryFolderNamesAParser) {
  ASSERT_TRUE(fs::is_directory(RegressionsDir())) << RegressionsDir();
  std::set<std::string> names;
  for (const fuzz::Parser& parser : fuzz::Parsers()) names.insert(parser.name);
  int folders = 0;
  for (const fs::directory_entry& entry : fs::directory_iterator(RegressionsDir())) {
    if (!entry.is_directory()) continue;
    ++folders;
    EXPECT_EQ(names.count(entry.path().filename().string()), 1u)
        << entry.path().filename() << " is not a parser of fuzz::Parsers()";
  }
  EXPECT_GT(folders, 0);
}

}  // namespace
}  // namespace facefit
