#pragma once
// A residual that is a fixed linear combination of 3-vector parameter blocks:
//
//   r = sum_j a_j x_j        (3 residuals; x_j in R^3; a_j scalars)
//   dr / dx_j = a_j I3        (constant, so the Jacobian is exact and Evaluate is analytic)
//
// The shell's eq.-5 residual (shell_pde_cost.h) and thin-plate residual (bend_cost.h) both have
// this form, with different coefficients; a block count that varies per vertex (its ring) is why
// it is a ceres::CostFunction with runtime block sizes rather than a SizedCostFunction.

#include <ceres/cost_function.h>
#include <glog/logging.h>

#include <utility>
#include <vector>

namespace facefit {

class LinearCombinationCost : public ceres::CostFunction {
 public:
  // One coefficient per parameter block, in the order the blocks are passed to AddResidualBlock.
  explicit LinearCombinationCost(std::vector<double> coefficients)
      : coefficients_(std::move(coefficients)) {
    CHECK(!coefficients_.empty());
    set_num_residuals(3);
    mutable_parameter_block_sizes()->assign(coefficients_.size(), 3);
  }

  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override {
    residuals[0] = residuals[1] = residuals[2] = 0.0;
    for (size_t j = 0; j < coefficients_.size(); ++j) {
      for (int c = 0; c < 3; ++c) residuals[c] += coefficients_[j] * parameters[j][c];
    }
    if (jacobians == nullptr) return true;
    for (size_t j = 0; j < coefficients_.size(); ++j) {
      if (jacobians[j] == nullptr) continue;
      // Row-major 3 x 3: a_j on the diagonal.
      for (int k = 0; k < 9; ++k) jacobians[j][k] = (k % 4 == 0) ? coefficients_[j] : 0.0;
    }
    return true;
  }

  const std::vector<double>& coefficients() const { return coefficients_; }

 private:
  std::vector<double> coefficients_;
};

}  // namespace facefit
