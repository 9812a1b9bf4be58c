#include "solvers/ceres/point_to_plane_cost.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <memory>
#include <random>

#include "tests/solvers/ceres/pose_cost_checks.h"

namespace facefit {
namespace {

TEST(PointToPlaneCost, GradientMatchesNumericDifferencesOnRandomPoses) {
  std::mt19937 rng(22);
  std::normal_distribution<double> normal;
  std::uniform_real_distribution<double> log_scale_dist(-7.0, 7.0);  // Scales 1e-3 .. 1e3.
  for (int trial = 0; trial < 50; ++trial) {
    const Eigen::Vector3d source(normal(rng), normal(rng), normal(rng));
    const Eigen::Vector3d target(normal(rng), normal(rng), normal(rng));
    const Eigen::Vector3d normal_vector =
        Eigen::Vector3d(normal(rng), normal(rng), normal(rng)).normalized();
    std::unique_ptr<ceres::CostFunction> cost(
        PointToPlaneCost::Create(source, target, normal_vector, 1.3));
    Eigen::Quaterniond q(normal(rng), normal(rng), normal(rng), normal(rng));
    q.normalize();
    double quaternion[4] = {q.w(), q.x(), q.y(), q.z()};
    double translation[3] = {normal(rng), normal(rng), normal(rng)};
    double log_scale = log_scale_dist(rng);
    testing::ExpectPoseGradientCheckPasses(*cost, {quaternion, translation, &log_scale});
  }
}

TEST(PointToPlaneCost, ResidualIsOffsetAlongTheNormal) {
  const Eigen::Vector3d source(1.0, 2.0, 3.0), target(0.5, -1.0, 2.0);
  const Eigen::Vector3d normal_vector = Eigen::Vector3d(1.0, 1.0, 0.0).normalized();
  std::unique_ptr<ceres::CostFunction> cost(
      PointToPlaneCost::Create(source, target, normal_vector, 9.0));
  const Eigen::Quaterniond q(Eigen::AngleAxisd(-0.4, Eigen::Vector3d(1, 0, 0)));
  double quaternion[4] = {q.w(), q.x(), q.y(), q.z()};
  double translation[3] = {0.1, 0.2, 0.3};
  double log_scale = std::log(0.2);
  const double* parameters[3] = {quaternion, translation, &log_scale};
  double residual;
  ASSERT_TRUE(cost->Evaluate(parameters, &residual, nullptr));
  const double expected =
      3.0 * normal_vector.dot(0.2 * (q * source) + Eigen::Vector3d(0.1, 0.2, 0.3) - target);
  EXPECT_NEAR(residual, expected, 1e-14);
}

}  // namespace
}  // namespace facefit
