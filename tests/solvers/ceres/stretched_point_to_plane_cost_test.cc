#include "solvers/ceres/stretched_point_to_plane_cost.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <memory>
#include <random>

#include "tests/solvers/ceres/pose_cost_checks.h"

namespace facefit {
namespace {

TEST(StretchedPointToPlaneCost, GradientMatchesNumericDifferencesOnRandomPoses) {
  std::mt19937 rng(23);
  std::normal_distribution<double> normal;
  std::uniform_real_distribution<double> log_scale_dist(-7.0, 7.0);  // Scales 1e-3 .. 1e3.
  std::uniform_real_distribution<double> log_stretch_dist(-0.3, 0.3);
  for (int trial = 0; trial < 50; ++trial) {
    const Eigen::Vector3d source(normal(rng), normal(rng), normal(rng));
    const Eigen::Vector3d target(normal(rng), normal(rng), normal(rng));
    const Eigen::Vector3d normal_vector =
        Eigen::Vector3d(normal(rng), normal(rng), normal(rng)).normalized();
    std::unique_ptr<ceres::CostFunction> cost(
        StretchedPointToPlaneCost::Create(source, target, normal_vector, 1.3));
    Eigen::Quaterniond q(normal(rng), normal(rng), normal(rng), normal(rng));
    q.normalize();
    double quaternion[4] = {q.w(), q.x(), q.y(), q.z()};
    double translation[3] = {normal(rng), normal(rng), normal(rng)};
    const double log_scale = log_scale_dist(rng);
    double log_stretch[3] = {log_scale + log_stretch_dist(rng), log_scale + log_stretch_dist(rng),
                             log_scale + log_stretch_dist(rng)};
    testing::ExpectPoseGradientCheckPasses(*cost, {quaternion, translation, log_stretch});
  }
}

// The residual is the stretched similarity's offset along the normal.
TEST(StretchedPointToPlaneCost, ResidualIsTheOffsetAlongTheNormal) {
  const Eigen::Vector3d source(1.0, 2.0, -1.0), target(0.5, 3.0, 1.0), n(0.0, 0.6, 0.8);
  std::unique_ptr<ceres::CostFunction> cost(
      StretchedPointToPlaneCost::Create(source, target, n, 4.0));
  const Eigen::Quaterniond q(Eigen::AngleAxisd(0.4, Eigen::Vector3d(1, 1, 0).normalized()));
  double quaternion[4] = {q.w(), q.x(), q.y(), q.z()};
  double translation[3] = {0.1, -0.2, 0.3};
  double log_stretch[3] = {std::log(1.1), std::log(0.9), std::log(1.05)};
  const double* parameters[3] = {quaternion, translation, log_stretch};
  double residual = 0.0;
  ASSERT_TRUE(cost->Evaluate(parameters, &residual, nullptr));
  const Eigen::Vector3d moved =
      q * Eigen::Vector3d(1.1 * source.x(), 0.9 * source.y(), 1.05 * source.z()) +
      Eigen::Vector3d(0.1, -0.2, 0.3);
  EXPECT_NEAR(residual, 2.0 * n.dot(moved - target), 1e-14);
}

}  // namespace
}  // namespace facefit
