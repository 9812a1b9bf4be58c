#pragma once
// Fit residual of the shell (eq. 5's data term) at one matched vertex i:
//
//   r_i = sqrt_weight * (d_i - (c_i - p_i))          (3 residuals)
//
// d_i: the vertex's displacement (parameter block, 3); c_i: its closest scan point; p_i: its
// rest position, so c_i - p_i is the displacement that would put it on the scan (`target`).
// With sqrt_weight = sqrt(kc w_i) and no loss, |r_i|^2 is vertex i's term kc w_i |d_i - t_i|^2.
// With a robust loss rho the caller passes sqrt_weight = 1 and wraps rho in
// ceres::ScaledLoss(rho, kc w_i) so the term is kc w_i rho(|d_i - t_i|^2) and the loss's scale is
// a distance, whatever kc.

#include <ceres/autodiff_cost_function.h>

#include <Eigen/Core>

namespace facefit {

class FitCost {
 public:
  FitCost(const Eigen::Vector3d& target, double sqrt_weight)
      : target_(target), sqrt_weight_(sqrt_weight) {}

  template <typename T>
  bool operator()(const T* const displacement, T* residuals) const {
    for (int c = 0; c < 3; ++c) {
      residuals[c] = T(sqrt_weight_) * (displacement[c] - T(target_(c)));
    }
    return true;
  }

  static ceres::CostFunction* Create(const Eigen::Vector3d& target, double sqrt_weight) {
    return new ceres::AutoDiffCostFunction<FitCost, 3, 3>(new FitCost(target, sqrt_weight));
  }

 private:
  Eigen::Vector3d target_;
  double sqrt_weight_;
};

}  // namespace facefit
