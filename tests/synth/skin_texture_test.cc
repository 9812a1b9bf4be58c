#include "facefit/synth/skin_texture.h"

#include <gtest/gtest.h>

#include <cmath>

#include "facefit/synth/face_surface.h"
#include "facefit/util/errors.h"

namespace facefit {
namespace {

double Brightness(const Eigen::Vector3d& color) { return color.sum() / 3.0; }
double Redness(const Eigen::Vector3d& color) { return color.x() - 0.5 * (color.y() + color.z()); }

TEST(SkinColor, LipsAreRedderAndBrowsDarkerThanCheeks) {
  const SkinParameters skin;
  const Eigen::Vector3d cheek = SkinColor(Eigen::Vector2d(40, -20), skin);
  const Eigen::Vector3d lower_lip = SkinColor(Eigen::Vector2d(0, -55), skin);
  const Eigen::Vector3d upper_lip = SkinColor(Eigen::Vector2d(0, -45), skin);
  const Eigen::Vector3d brow = SkinColor(Eigen::Vector2d(30, 40.5), skin);
  const Eigen::Vector3d forehead = SkinColor(Eigen::Vector2d(10, 65), skin);
  EXPECT_GT(Redness(lower_lip), Redness(cheek) + 0.05);
  EXPECT_GT(Redness(upper_lip), Redness(forehead) + 0.05);
  EXPECT_LT(Brightness(brow), Brightness(forehead) - 0.2);
  for (const Eigen::Vector3d& c : {cheek, lower_lip, brow, forehead}) {
    EXPECT_GE(c.minCoeff(), 0.0);
    EXPECT_LE(c.maxCoeff(), 1.0);
  }
}

TEST(SkinColor, RandomSkinsDiffer) {
  Random a(1), b(2);
  const SkinParameters first = RandomSkin(&a), second = RandomSkin(&b);
  EXPECT_NE(first.tone, second.tone);
  EXPECT_GE(first.tone.minCoeff(), 0.0);
  EXPECT_LE(first.tone.maxCoeff(), 1.0);
}

TEST(CheckerColor, AlternatesBetweenSquares) {
  const double step = 1.0 / 16;
  const Eigen::Vector3d a = CheckerColor(Eigen::Vector2d(0.5 * step, 0.5 * step));
  const Eigen::Vector3d b = CheckerColor(Eigen::Vector2d(1.5 * step, 0.5 * step));
  const Eigen::Vector3d c = CheckerColor(Eigen::Vector2d(1.5 * step, 1.5 * step));
  EXPECT_GT(std::abs(Brightness(a) - Brightness(b)), 0.7);
  EXPECT_GT(std::abs(Brightness(b) - Brightness(c)), 0.7);
}

TEST(ValueNoise, IsBoundedAndContinuous) {
  double previous = ValueNoise(0.0, 0.3, 5);
  for (int i = 1; i <= 1000; ++i) {
    const double x = i * 0.005;
    const double value = ValueNoise(x, 0.3, 5);
    ASSERT_GE(value, 0.0);
    ASSERT_LE(value, 1.0);
    // The smoothed lattice has slope at most 1.5 per unit: 0.0075 per step.
    ASSERT_LT(std::abs(value - previous), 0.008);
    previous = value;
  }
  EXPECT_NE(ValueNoise(0.5, 0.5, 1), ValueNoise(0.5, 0.5, 2));
}

TEST(RenderUvTexture, PutsVUp) {
  const Image image = RenderUvTexture(
      [](const Eigen::Vector2d& uv) { return Eigen::Vector3d(uv.x(), uv.y(), 0.0); }, 8);
  EXPECT_GT(image.at(0, 0)[1], 200);      // Top row: v near 1.
  EXPECT_LT(image.at(0, 7)[1], 50);       // Bottom row: v near 0.
  EXPECT_GT(image.at(7, 0)[0], image.at(0, 0)[0]);
}

TEST(FaceColorMode, ParsesAndRefuses) {
  EXPECT_EQ(ParseFaceColorMode("skin", "--color"), FaceColorMode::kSkin);
  EXPECT_EQ(ParseFaceColorMode("checker", "--color"), FaceColorMode::kChecker);
  EXPECT_THROW(ParseFaceColorMode("plaid", "--color"), InputError);
}

}  // namespace
}  // namespace facefit
