#include "facefit/render/colormap.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "facefit/util/errors.h"

namespace facefit {
namespace {

// Published end colours: matplotlib's viridis table and Google's turbo table.
const Rgb kViridis0(0.267004, 0.004874, 0.329415), kViridis1(0.993248, 0.906157, 0.143936);
const Rgb kTurbo0(0.18995, 0.07176, 0.23217), kTurbo1(0.47960, 0.01583, 0.01055);

TEST(Colormap, EndpointsMatchThePublishedTables) {
  // viridis is a degree-6 polynomial fit: ~1/255 inside, up to 0.013 at the ends.
  constexpr double kPolynomialFitTolerance = 0.015;
  EXPECT_LT((MapColor(Colormap::kViridis, 0.0) - kViridis0).cwiseAbs().maxCoeff(), kPolynomialFitTolerance);
  EXPECT_LT((MapColor(Colormap::kViridis, 1.0) - kViridis1).cwiseAbs().maxCoeff(), kPolynomialFitTolerance);
  // turbo interpolates table entries, which it hits exactly at the ends.
  constexpr double kTableTolerance = 1e-9;
  EXPECT_LT((MapColor(Colormap::kTurbo, 0.0) - kTurbo0).cwiseAbs().maxCoeff(), kTableTolerance);
  EXPECT_LT((MapColor(Colormap::kTurbo, 1.0) - kTurbo1).cwiseAbs().maxCoeff(), kTableTolerance);
  // Turbo's middle is a bright green-yellow (table entry 128 at t = 128/255).
  EXPECT_LT((MapColor(Colormap::kTurbo, 128.0 / 255.0) - Rgb(0.64362, 0.98999, 0.23356)).cwiseAbs().maxCoeff(), kTableTolerance);
}

TEST(Colormap, OutOfRangeValuesClampAndViridisBrightens) {
  for (Colormap c : {Colormap::kViridis, Colormap::kTurbo, Colormap::kCoolWarm}) {
    EXPECT_EQ(MapColor(c, -5.0), MapColor(c, 0.0)) << ColormapName(c);
    EXPECT_EQ(MapColor(c, 7.0), MapColor(c, 1.0)) << ColormapName(c);
  }
  // Viridis is perceptually ordered: its luminance grows monotonically.
  double previous = -1.0;
  for (int i = 0; i <= 100; ++i) {
    const Rgb c = MapColor(Colormap::kViridis, i / 100.0);
    const double luminance = 0.2126 * c[0] + 0.7152 * c[1] + 0.0722 * c[2];
    EXPECT_GT(luminance, previous) << i;
    previous = luminance;
  }
}

TEST(Colormap, MapValuesUsesTheRangeAndGreysMissingValues) {
  Eigen::VectorXd values(4);
  values << 2.0, 4.0, std::numeric_limits<double>::quiet_NaN(), 10.0;
  const Rgb missing(0.1, 0.2, 0.3);
  const Points colors = MapValues(values, 2.0, 6.0, Colormap::kTurbo, missing);
  EXPECT_EQ(Rgb(colors.row(0).transpose()), MapColor(Colormap::kTurbo, 0.0));
  EXPECT_EQ(Rgb(colors.row(1).transpose()), MapColor(Colormap::kTurbo, 0.5));
  EXPECT_EQ(Rgb(colors.row(2).transpose()), missing);
  EXPECT_EQ(Rgb(colors.row(3).transpose()), MapColor(Colormap::kTurbo, 1.0));
}

TEST(Colormap, NamesRoundTripAndBadNamesAreInputErrors) {
  for (Colormap c : {Colormap::kViridis, Colormap::kTurbo, Colormap::kCoolWarm}) {
    EXPECT_EQ(ParseColormap(ColormapName(c)), c);
  }
  EXPECT_THROW(ParseColormap("jet", "--report_colormap"), InputError);
}

TEST(ColorBar, GradientRunsFromLowAtTheBottomToHighAtTheTop) {
  ColorBarOptions options;
  options.label = "mm";
  const Image bar = ColorBar(Colormap::kViridis, 0.0, 5.0, options);
  // Find the gradient's column: the first column, scanning right from the left edge, whose
  // pixels are not white in the middle of the image.
  int column = -1;
  for (int x = 0; x < bar.width && column < 0; ++x) {
    const std::uint8_t* p = bar.at(x, bar.height / 2);
    if (p[0] != 255 || p[1] != 255 || p[2] != 255) column = x + 2;
  }
  ASSERT_GE(column, 0);
  // Walk up and down from the middle row while the pixels are not white: the gradient's extent.
  auto white = [&](int y) {
    const std::uint8_t* p = bar.at(column, y);
    return p[0] == 255 && p[1] == 255 && p[2] == 255;
  };
  int top = bar.height / 2, bottom = bar.height / 2;
  while (top > 0 && !white(top - 1)) --top;
  while (bottom + 1 < bar.height && !white(bottom + 1)) ++bottom;
  auto color = [&](int y) -> Rgb {
    const std::uint8_t* p = bar.at(column, y);
    return Rgb(p[0], p[1], p[2]) / 255.0;
  };
  constexpr double kQuantisation = 1.5 / 255.0;  // 8-bit pixels of a colour off the table.
  EXPECT_LT((color(top) - MapColor(Colormap::kViridis, 1.0)).cwiseAbs().maxCoeff(), 0.01 + kQuantisation);
  EXPECT_LT((color(bottom) - MapColor(Colormap::kViridis, 0.0)).cwiseAbs().maxCoeff(), 0.01 + kQuantisation);
  EXPECT_EQ(bottom - top + 1, options.length);
}

}  // namespace
}  // namespace facefit
