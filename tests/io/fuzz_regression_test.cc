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
#include <utility>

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

// Inputs that Debian 12's stb mishandles (out-of-bounds write, uninitialised Huffman table, signed
// overflow, a gigabyte allocation, a 0-pixel image) are refused by ReadImage before stb decodes them. The replay above
// cannot see the first five outside the fuzz build (the prebuilt libstb is not instrumented),
// so the refusal itself is checked here.
TEST(FuzzRegression, ImagesStbMishandlesAreRefusedFirst) {
  const std::pair<const char*, const char*> cases[] = {
      {"jpeg_dht_over_256_codes.jpg", "a Huffman table of"},
      {"jpeg_fill_byte_before_soi_dht_over_256_codes.jpg", "a Huffman table of"},
      {"jpeg_scan_uses_undefined_ac_table.jpg", "undefined Huffman table"},
      {"ppm_width_60000160000.ppm", "PNM header numbers"},
      {"png_idat_claims_1616904192_bytes.png", "PNG chunks within the file"},
      {"ppm_nul_bytes_for_width.ppm", "at least 1 x 1 pixels"},
  };
  for (const auto& [name, message] : cases) {
    const fs::path path = RegressionsDir() / "image" / name;
    ASSERT_TRUE(fs::is_regular_file(path)) << path;
    try {
      ReadImage(path.string());
      ADD_FAILURE() << name << " was decoded";
    } catch (const InputError& error) {
      EXPECT_NE(std::string(error.what()).find(message), std::string::npos)
          << name << ": " << error.what();
    }
  }
}

}  // namespace
}  // namespace facefit
