#pragma once
// Shared checks for the shell cost functor tests: a GradientChecker probe whose comparison is
// relative to each Jacobian block's size (Probe's own test is per entry, which flags the exact
// structural zeros of a * I3 blocks where differencing leaves rounding noise).

#include <ceres/cost_function.h>
#include <ceres/gradient_checker.h>
#include <ceres/manifold.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <vector>

namespace facefit::testing {

// The residuals are linear, so central differences are exact up to rounding (~1e-10 of a block's
// size with Ceres' default step); 1e-7 leaves margin while a wrong Jacobian entry (an error of the
// block's own size) still fails by seven orders of magnitude.
constexpr double kJacobianRelativePrecision = 1e-7;

inline void ExpectGradientCheckPasses(const ceres::CostFunction& cost,
                                      const std::vector<const double*>& parameters) {
  const std::vector<const ceres::Manifold*>* euclidean = nullptr;  // Every block is R^3.
  ceres::GradientChecker checker(&cost, euclidean, ceres::NumericDiffOptions());
  ceres::GradientChecker::ProbeResults results;
  checker.Probe(parameters.data(), kJacobianRelativePrecision, &results);
  ASSERT_TRUE(results.return_value);
  ASSERT_EQ(results.jacobians.size(), parameters.size());
  for (size_t block = 0; block < results.jacobians.size(); ++block) {
    const ceres::Matrix& user = results.jacobians[block];
    const ceres::Matrix& numeric = results.numeric_jacobians[block];
    const double size = std::max(1e-300, numeric.cwiseAbs().maxCoeff());
    EXPECT_LT((user - numeric).cwiseAbs().maxCoeff() / size, kJacobianRelativePrecision)
        << "block " << block << "\nuser:\n"
        << user << "\nnumeric:\n"
        << numeric;
  }
}

}  // namespace facefit::testing
