#include "facefit/render/plot.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <regex>

#include "facefit/render/canvas.h"
#include "facefit/render/text.h"
#include "facefit/render/ticks.h"
#include "facefit/util/errors.h"

namespace facefit {
namespace {

PlotSeries Decay() {
  PlotSeries series;
  series.label = "SICP";
  series.color = Rgb(1, 0, 0);
  for (int i = 0; i < 20; ++i) {
    series.x.push_back(i);
    series.y.push_back(5.0 * std::exp(-0.3 * i) + 0.5);
  }
  return series;
}

TEST(Ticks, AreNiceAndCoverTheRange) {
  double step = 0;
  EXPECT_EQ(NiceTicks(0.0, 10.0, 6, &step), std::vector<double>({0, 2, 4, 6, 8, 10}));
  EXPECT_EQ(step, 2.0);
  const std::vector<double> small = NiceTicks(0.013, 0.071, 5, &step);
  EXPECT_DOUBLE_EQ(step, 0.01);
  EXPECT_NEAR(small.front(), 0.02, 1e-12);
  EXPECT_NEAR(small.back(), 0.07, 1e-12);
  EXPECT_EQ(FormatTick(0.07, 0.01), "0.07");
  EXPECT_EQ(FormatTick(-1e-17, 0.5), "0.0");
  EXPECT_EQ(FormatTick(250, 50), "250");
}

TEST(Plot, SvgHasOnePolylineWithEveryPointAndTheLabels) {
  PlotOptions options;
  options.title = "RMS & <convergence>";
  options.x_label = "iteration";
  options.y_label = "RMS (mm)";
  const std::string svg = PlotSvg({Decay()}, options);
  EXPECT_EQ(svg.rfind("<svg", 0), 0u);
  EXPECT_NE(svg.find("</svg>"), std::string::npos);
  EXPECT_NE(svg.find("RMS &amp; &lt;convergence&gt;"), std::string::npos);
  EXPECT_NE(svg.find("iteration"), std::string::npos);
  EXPECT_NE(svg.find("#ff0000"), std::string::npos);
  const std::regex polyline("<polyline[^>]*points=\"([^\"]*)\"");
  std::smatch match;
  ASSERT_TRUE(std::regex_search(svg, match, polyline));
  const std::string points = match[1];
  EXPECT_EQ(std::count(points.begin(), points.end(), ','), 20);
}

TEST(Plot, PngDrawsTheCurveFallingFromLeftToRight) {
  PlotOptions options;
  options.width = 400;
  options.height = 300;
  const Image image = PlotImage({Decay()}, options);
  ASSERT_EQ(image.width, 400);
  // Rows of the red curve in the left and the right quarter: it starts high and ends low.
  auto red_row = [&](int x) {
    for (int y = 0; y < image.height; ++y) {
      const std::uint8_t* p = image.at(x, y);
      if (p[0] > 200 && p[1] < 80 && p[2] < 80) return y;
    }
    return -1;
  };
  const int left = red_row(100), right = red_row(330);
  ASSERT_GE(left, 0);
  ASSERT_GE(right, 0);
  EXPECT_LT(left, right);  // y grows downwards.
}

TEST(Plot, LogAxisSkipsNonPositiveValuesAndEmptyPlotsAreErrors) {
  PlotSeries series = Decay();
  series.y[3] = 0.0;
  series.y[4] = -1.0;
  PlotOptions options;
  options.log_y = true;
  const std::string svg = PlotSvg({series}, options);
  const std::regex polyline("<polyline[^>]*points=\"([^\"]*)\"");
  std::smatch match;
  ASSERT_TRUE(std::regex_search(svg, match, polyline));
  const std::string points = match[1];
  EXPECT_EQ(std::count(points.begin(), points.end(), ','), 18);
  PlotSeries empty;
  empty.x = {1.0};
  empty.y = {std::numeric_limits<double>::quiet_NaN()};
  EXPECT_THROW(PlotSvg({empty}, PlotOptions()), InputError);
  PlotSeries mismatched;
  mismatched.x = {1.0, 2.0};
  mismatched.y = {1.0};
  EXPECT_THROW(PlotImage({mismatched}, PlotOptions()), InputError);
}

TEST(Text, DrawsInsideItsMeasuredBox) {
  Image image = MakeImage(200, 60, Rgb(1, 1, 1));
  const std::string text = "RMS 0.25 mm";
  DrawText(&image, 10, 10, text, Rgb(0, 0, 0), 2);
  int min_x = image.width, max_x = -1, min_y = image.height, max_y = -1, dark = 0;
  for (int y = 0; y < image.height; ++y) {
    for (int x = 0; x < image.width; ++x) {
      if (image.at(x, y)[0] != 0) continue;
      ++dark;
      min_x = std::min(min_x, x);
      max_x = std::max(max_x, x);
      min_y = std::min(min_y, y);
      max_y = std::max(max_y, y);
    }
  }
  EXPECT_GT(dark, 100);
  EXPECT_GE(min_x, 10);
  EXPECT_LT(max_x, 10 + TextWidth(text, 2));
  EXPECT_GE(min_y, 10);
  EXPECT_LT(max_y, 10 + TextHeight(text, 2));
}

TEST(Canvas, CheckerboardAlternatesAndTileLaysOutCells) {
  const Image checker = MakeCheckerboard(8, 2, Rgb(0, 0, 0), Rgb(1, 1, 1));
  EXPECT_EQ(checker.at(0, 0)[0], 0);
  EXPECT_EQ(checker.at(4, 0)[0], 255);
  EXPECT_EQ(checker.at(0, 4)[0], 255);
  EXPECT_EQ(checker.at(7, 7)[0], 0);
  const Image tiled = Tile({checker, checker, checker}, 2, 1, Rgb(1, 0, 0));
  EXPECT_EQ(tiled.width, 2 * 8 + 3);
  EXPECT_EQ(tiled.height, 2 * 8 + 3);
  EXPECT_EQ(tiled.at(0, 0)[1], 0);    // Red gap.
  EXPECT_EQ(tiled.at(1, 1)[0], 0);    // First cell's black corner.
  EXPECT_EQ(tiled.at(12, 12)[1], 0);  // Empty fourth cell is background.
}

}  // namespace
}  // namespace facefit
