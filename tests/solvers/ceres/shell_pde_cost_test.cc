#include "solvers/ceres/shell_pde_cost.h"

#include <gtest/gtest.h>

#include <Eigen/Core>
#include <memory>
#include <random>
#include <vector>

#include "tests/solvers/ceres/shell_cost_checks.h"

namespace facefit {
namespace {

TEST(ShellPdeCost, GradientMatchesNumericDifferences) {
  std::mt19937 rng(5);
  std::normal_distribution<double> normal;
  for (int blocks : {1, 7, 19, 40}) {
    std::vector<double> coefficients(blocks);
    for (double& a : coefficients) a = 100.0 * normal(rng);
    std::vector<Eigen::Vector3d> d(blocks);
    std::vector<const double*> parameters;
    for (Eigen::Vector3d& x : d) {
      x = Eigen::Vector3d(normal(rng), normal(rng), normal(rng));
      parameters.push_back(x.data());
    }
    std::unique_ptr<ceres::CostFunction> cost(ShellPdeCost::Create(coefficients));
    testing::ExpectGradientCheckPasses(*cost, parameters);
  }
}

TEST(ShellPdeCost, ResidualIsTheOperatorRowTimesTheDisplacements) {
  const std::vector<double> coefficients = {2.0, -0.5, 3.0};
  const Eigen::Vector3d d0(1, 2, 3), d1(-1, 0, 4), d2(0.5, 0.25, -2);
  std::unique_ptr<ceres::CostFunction> cost(ShellPdeCost::Create(coefficients));
  const double* parameters[] = {d0.data(), d1.data(), d2.data()};
  Eigen::Vector3d residual;
  ASSERT_TRUE(cost->Evaluate(parameters, residual.data(), nullptr));
  const Eigen::Vector3d expected = 2.0 * d0 - 0.5 * d1 + 3.0 * d2;
  EXPECT_NEAR((residual - expected).norm(), 0.0, 1e-14);
  // A row of the Laplacian sums to zero: a translation of all blocks leaves the residual.
  const std::vector<double> zero_sum = {-3.0, 1.0, 2.0};
  std::unique_ptr<ceres::CostFunction> laplacian_row(ShellPdeCost::Create(zero_sum));
  const Eigen::Vector3d t(7, -8, 9);
  const double* translated[] = {t.data(), t.data(), t.data()};
  ASSERT_TRUE(laplacian_row->Evaluate(translated, residual.data(), nullptr));
  EXPECT_NEAR(residual.norm(), 0.0, 1e-13);
}

}  // namespace
}  // namespace facefit
