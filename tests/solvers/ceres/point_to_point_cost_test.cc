#include "solvers/ceres/point_to_point_cost.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <memory>
#include <random>

#include "tests/solvers/ceres/pose_cost_checks.h"

namespace facefit {
namespace {

TEST(PointToPointCost, GradientMatchesNumericDifferencesOnRandomPoses) {
  std::mt19937 rng(21);
  std::normal_distribution<double> normal;
  std::uniform_real_distribution<double> log_scale_dist(-7.0, 7.0);  // Scales 1e-3 .. 1e3.
  for (int trial = 0; trial < 50; ++trial) {
    const Eigen::Vector3d source(normal(rng), normal(rng), normal(rng));
    const Eigen::Vector3d target(normal(rng), normal(rng), normal(rng));
    std::unique_ptr<ceres::CostFunction> cost(PointToPointCost::Create(source, target, 0.7));
    Eigen::Quaterniond q(normal(rng), normal(rng), normal(rng), normal(rng));
    q.normalize();
    double quaternion[4] = {q.w(), q.x(), q.y(), q.z()};
    double translation[3] = {normal(rng), normal(rng), normal(rng)};
    double log_scale = log_scale_dist(rng);
    testing::ExpectPoseGradientCheckPasses(*cost, {quaternion, translation, &log_scale});
  }
}

TEST(PointToPointCost, ResidualIsWeightedSimilarityMinusTarget) {
  const Eigen::Vector3d source(1.0, 2.0, 3.0), target(0.5, -1.0, 2.0);
  std::unique_ptr<ceres::CostFunction> cost(PointToPointCost::Create(source, target, 4.0));
  const Eigen::Quaterniond q(Eigen::AngleAxisd(0.3, Eigen::Vector3d(0, 0, 1)));
  double quaternion[4] = {q.w(), q.x(), q.y(), q.z()};
  double translation[3] = {0.1, 0.2, 0.3};
  double log_scale = std::log(2.5);
  const double* parameters[3] = {quaternion, translation, &log_scale};
  double residuals[3];
  ASSERT_TRUE(cost->Evaluate(parameters, residuals, nullptr));
  const Eigen::Vector3d expected =
      2.0 * (2.5 * (q * source) + Eigen::Vector3d(0.1, 0.2, 0.3) - target);
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(residuals[k], expected(k), 1e-14);
}

}  // namespace
}  // namespace facefit
