#include "solvers/ceres/deformation_gradient_cost.h"

#include <gtest/gtest.h>

#include <memory>
#include <random>

#include "facefit/geometry/deformation_gradient.h"
#include "tests/solvers/ceres/shell_cost_checks.h"

namespace facefit {
namespace {

TEST(DeformationGradientCost, GradientMatchesNumericDifferences) {
  std::mt19937 rng(3);
  std::normal_distribution<double> normal;
  for (int trial = 0; trial < 20; ++trial) {
    Eigen::Matrix<double, 4, 3> op;
    Eigen::Matrix3d gradient;
    for (int k = 0; k < 12; ++k) op(k) = normal(rng);
    for (int k = 0; k < 9; ++k) gradient(k) = normal(rng);
    Eigen::Vector3d x[4];
    for (auto& p : x) p = Eigen::Vector3d(normal(rng), normal(rng), normal(rng));
    std::unique_ptr<ceres::CostFunction> cost(DeformationGradientCost::Create(2.5, op, gradient));
    testing::ExpectGradientCheckPasses(*cost, {x[0].data(), x[1].data(), x[2].data(), x[3].data()});
  }
}

// On the target triangle itself, with G from its own frame, the residual is sqrt(w) (I - M):
// zero for M = I, and for M = 2 I the frame's own size.
TEST(DeformationGradientCost, ResidualIsTheGradientMismatch) {
  const Eigen::Vector3d a(0, 0, 0), b(3, 0, 0), c(0, 2, 1);
  Eigen::Matrix<double, 4, 3> d;
  d << -1, -1, -1, 1, 0, 0, 0, 1, 0, 0, 0, 1;
  const Eigen::Matrix<double, 4, 3> op = d * TriangleFrame(a, b, c).inverse();
  const Eigen::Vector3d q = FourthVertex(a, b, c);
  const double* points[] = {a.data(), b.data(), c.data(), q.data()};
  double residuals[9];
  std::unique_ptr<ceres::CostFunction> same(
      DeformationGradientCost::Create(4.0, op, Eigen::Matrix3d::Identity()));
  ASSERT_TRUE(same->Evaluate(points, residuals, nullptr));
  for (const double r : residuals) EXPECT_NEAR(r, 0.0, 1e-14);
  std::unique_ptr<ceres::CostFunction> doubled(
      DeformationGradientCost::Create(4.0, op, 2.0 * Eigen::Matrix3d::Identity()));
  ASSERT_TRUE(doubled->Evaluate(points, residuals, nullptr));
  for (int k = 0; k < 9; ++k) EXPECT_NEAR(residuals[k], k % 4 == 0 ? -2.0 : 0.0, 1e-14);
}

}  // namespace
}  // namespace facefit
