#include "solvers/ceres/point_to_plane_cost.h"

#include <ceres/gradient_checker.h>
#include <ceres/manifold.h>
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <memory>
#include <random>

namespace facefit {
namespace {

// Central differences on a smooth residual: ~1e-9 of the Jacobian's size is reachable; 1e-7
// leaves margin for the largest scales (e^7) without hiding a wrong derivative (whose error is of
// the Jacobian's own size).
constexpr double kRelativePrecision = 1e-7;

// GradientChecker::Probe's test is relative per entry, so it flags structural zeros (e.g. the
// derivative of (R a)_k with respect to a rotation about axis k) where rounding leaves 1e-16.
// We compare every entry against the size of its Jacobian block instead.
void ExpectJacobiansMatch(const ceres::GradientChecker::ProbeResults& results) {
  ASSERT_TRUE(results.return_value);
  ASSERT_EQ(results.local_jacobians.size(), results.local_numeric_jacobians.size());
  for (size_t block = 0; block < results.local_jacobians.size(); ++block) {
    const ceres::Matrix& user = results.local_jacobians[block];
    const ceres::Matrix& numeric = results.local_numeric_jacobians[block];
    const double size = std::max(1e-300, numeric.cwiseAbs().maxCoeff());
    EXPECT_LT((user - numeric).cwiseAbs().maxCoeff() / size, kRelativePrecision)
        << "block " << block << "\nuser:\n" << user << "\nnumeric:\n" << numeric;
  }
}

TEST(PointToPlaneCost, GradientMatchesNumericDifferencesOnRandomPoses) {
  std::mt19937 rng(22);
  std::normal_distribution<double> normal;
  std::uniform_real_distribution<double> log_scale_dist(-7.0, 7.0);  // Scales 1e-3 .. 1e3.
  ceres::QuaternionManifold quaternion_manifold;
  const std::vector<const ceres::Manifold*> manifolds = {&quaternion_manifold, nullptr, nullptr};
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
    const double* parameters[3] = {quaternion, translation, &log_scale};
    ceres::GradientChecker checker(cost.get(), &manifolds, ceres::NumericDiffOptions());
    ceres::GradientChecker::ProbeResults results;
    checker.Probe(parameters, kRelativePrecision, &results);
    ExpectJacobiansMatch(results);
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
