// Natural name order (frames and scan ids), the file fingerprint and the clock format.

#include "facefit/util/natural_order.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <string>
#include <vector>

#include "facefit/util/hash.h"
#include "facefit/util/stopwatch.h"

namespace facefit {
namespace {

TEST(NaturalLess, NumbersCompareByValue) {
  std::vector<std::string> names = {"frame_10.ply", "frame_2.ply", "frame_1.ply",
                                    "frame_02.ply", "a",           "frame_",
                                    "b7",           "b07x",        "b10"};
  std::sort(names.begin(), names.end(), NaturalLess);
  const std::vector<std::string> expected = {"a",           "b7",           "b07x",
                                             "b10",         "frame_",       "frame_1.ply",
                                             "frame_2.ply", "frame_02.ply", "frame_10.ply"};
  EXPECT_EQ(names, expected);
  for (const std::string& name : names) EXPECT_FALSE(NaturalLess(name, name)) << name;
  EXPECT_TRUE(NaturalLess("seq/frame_00009/scan.ply", "seq/frame_00010/scan.ply"));
}

TEST(Fnv1a64Hex, MatchesTheReferenceValues) {
  // The FNV-1a 64-bit test vectors of its authors' reference code.
  EXPECT_EQ(Fnv1a64Hex(""), "cbf29ce484222325");
  EXPECT_EQ(Fnv1a64Hex("a"), "af63dc4c8601ec8c");
  EXPECT_EQ(Fnv1a64Hex("foobar"), "85944171f73967e8");
  EXPECT_NE(Fnv1a64Hex(std::string("a\0b", 3)), Fnv1a64Hex("ab"));
}

TEST(FormatClock, HoursMinutesSeconds) {
  EXPECT_EQ(FormatClock(0.4), "0:00:00");
  EXPECT_EQ(FormatClock(61.6), "0:01:02");
  EXPECT_EQ(FormatClock(3 * 3600 + 5), "3:00:05");
  EXPECT_EQ(FormatClock(-5), "0:00:00");
}

}  // namespace
}  // namespace facefit
