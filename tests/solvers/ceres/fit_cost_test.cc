#include "solvers/ceres/fit_cost.h"

#include <gtest/gtest.h>

#include <Eigen/Core>
#include <memory>
#include <random>

#include "tests/solvers/ceres/shell_cost_checks.h"

namespace facefit {
namespace {

TEST(FitCost, GradientMatchesNumericDifferences) {
  std::mt19937 rng(13);
  std::normal_distribution<double> normal;
  for (int trial = 0; trial < 10; ++trial) {
    const Eigen::Vector3d target(normal(rng), normal(rng), normal(rng));
    Eigen::Vector3d d(normal(rng), normal(rng), normal(rng));
    std::unique_ptr<ceres::CostFunction> cost(FitCost::Create(target, 1.7));
    testing::ExpectGradientCheckPasses(*cost, {d.data()});
  }
}

TEST(FitCost, SquaredResidualIsTheWeightedFitTerm) {
  const Eigen::Vector3d target(1, 2, 3), d(0, 0, 1);
  constexpr double kc = 2.0, w = 0.5;
  std::unique_ptr<ceres::CostFunction> cost(FitCost::Create(target, std::sqrt(kc * w)));
  const double* parameters[] = {d.data()};
  Eigen::Vector3d residual;
  ASSERT_TRUE(cost->Evaluate(parameters, residual.data(), nullptr));
  EXPECT_NEAR(residual.squaredNorm(), kc * w * (d - target).squaredNorm(), 1e-13);
}

}  // namespace
}  // namespace facefit
