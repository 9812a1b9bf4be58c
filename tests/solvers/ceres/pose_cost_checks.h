#pragma once
// Shared check for the pose cost functor tests (point_to_point, point_to_plane and
// stretched_point_to_plane): a GradientChecker probe with the first parameter block a unit
// quaternion on ceres::QuaternionManifold and the others Euclidean, compared relative to each
// Jacobian block's size. Probe's own test is relative per entry, so it flags structural zeros
// (e.g. the derivative of (R a)_k with respect to a rotation about axis k) where rounding leaves
// 1e-16.

#include <ceres/cost_function.h>
#include <ceres/gradient_checker.h>
#include <ceres/manifold.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <vector>

namespace facefit::testing {

// Central differences on a smooth residual: ~1e-9 of the Jacobian's size is reachable; 1e-7
// leaves margin for the largest scales (e^7) without hiding a wrong derivative (whose error is of
// the Jacobian's own size).
constexpr double kPoseJacobianRelativePrecision = 1e-7;

inline void ExpectPoseGradientCheckPasses(const ceres::CostFunction& cost,
                                          const std::vector<const double*>& parameters) {
  ceres::QuaternionManifold quaternion_manifold;
  std::vector<const ceres::Manifold*> manifolds(parameters.size(), nullptr);
  manifolds[0] = &quaternion_manifold;
  ceres::GradientChecker checker(&cost, &manifolds, ceres::NumericDiffOptions());
  ceres::GradientChecker::ProbeResults results;
  checker.Probe(parameters.data(), kPoseJacobianRelativePrecision, &results);
  ASSERT_TRUE(results.return_value);
  ASSERT_EQ(results.local_jacobians.size(), results.local_numeric_jacobians.size());
  for (size_t block = 0; block < results.local_jacobians.size(); ++block) {
    const ceres::Matrix& user = results.local_jacobians[block];
    const ceres::Matrix& numeric = results.local_numeric_jacobians[block];
    const double size = std::max(1e-300, numeric.cwiseAbs().maxCoeff());
    EXPECT_LT((user - numeric).cwiseAbs().maxCoeff() / size, kPoseJacobianRelativePrecision)
        << "block " << block << "\nuser:\n"
        << user << "\nnumeric:\n"
        << numeric;
  }
}

}  // namespace facefit::testing
