#include "facefit/synth/random.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

namespace facefit {
namespace {

// Standard error of a mean of 200000 unit-variance samples is 0.0022: 5 standard errors.
constexpr int kSamples = 200000;
constexpr double kMeanTolerance = 0.011;
// The sample variance of 200000 normals has a relative standard error of sqrt(2 / n) = 0.3%.
constexpr double kVarianceTolerance = 0.015;

TEST(Random, SameSeedAndStreamGiveSameSequence) {
  Random a(42, 3), b(42, 3);
  for (int i = 0; i < 1000; ++i) {
    ASSERT_EQ(a.Uniform(), b.Uniform());
    ASSERT_EQ(a.Normal(), b.Normal());
  }
}

TEST(Random, StreamsAndSeedsDiffer) {
  Random a(42, 3), b(42, 4), c(43, 3);
  int equal_streams = 0, equal_seeds = 0;
  for (int i = 0; i < 100; ++i) {
    const double x = a.Uniform();
    equal_streams += x == b.Uniform();
    equal_seeds += x == c.Uniform();
  }
  EXPECT_EQ(equal_streams, 0);
  EXPECT_EQ(equal_seeds, 0);
}

TEST(Random, UniformHasUnitIntervalMoments) {
  Random random(7);
  double sum = 0.0, sum2 = 0.0;
  for (int i = 0; i < kSamples; ++i) {
    const double u = random.Uniform();
    ASSERT_GE(u, 0.0);
    ASSERT_LT(u, 1.0);
    sum += u;
    sum2 += u * u;
  }
  const double mean = sum / kSamples;
  EXPECT_NEAR(mean, 0.5, kMeanTolerance / std::sqrt(12.0));
  EXPECT_NEAR(sum2 / kSamples - mean * mean, 1.0 / 12.0, kVarianceTolerance / 12.0);
}

TEST(Random, BoxMullerNormalHasUnitMoments) {
  Random random(11);
  double sum = 0.0, sum2 = 0.0, beyond_two = 0.0;
  for (int i = 0; i < kSamples; ++i) {
    const double x = random.Normal();
    sum += x;
    sum2 += x * x;
    beyond_two += std::abs(x) > 2.0;
  }
  const double mean = sum / kSamples;
  EXPECT_NEAR(mean, 0.0, kMeanTolerance);
  EXPECT_NEAR(sum2 / kSamples - mean * mean, 1.0, kVarianceTolerance);
  // P(|x| > 2) = 0.0455 for a normal; a uniform or a wrong transform would miss it.
  EXPECT_NEAR(beyond_two / kSamples, 0.0455, 0.003);
}

TEST(Random, UnitVectorsAreUnitAndCentred) {
  Random random(5);
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  for (int i = 0; i < 20000; ++i) {
    const Eigen::Vector3d v = random.UnitVector();
    ASSERT_NEAR(v.norm(), 1.0, 1e-12);
    sum += v;
  }
  // Each coordinate has variance 1/3: 5 standard errors of the mean.
  EXPECT_LT((sum / 20000).norm(), 5 * std::sqrt(1.0 / 3.0 / 20000) * std::sqrt(3.0));
}

TEST(Random, UniformIntCoversItsRange) {
  Random random(9);
  std::vector<int> counts(5, 0);
  for (int i = 0; i < 5000; ++i) ++counts[random.UniformInt(5)];
  for (int c : counts) EXPECT_GT(c, 850);
}

}  // namespace
}  // namespace facefit
