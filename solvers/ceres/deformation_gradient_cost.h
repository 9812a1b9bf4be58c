#pragma once
// Deformation-gradient residual of one triangle j in deformation transfer (method.md section 4;
// solvers/closed_form/deformation_transfer.h states the whole energy):
//
//   r_j = sqrt(w_j) vec( [x_1 x_2 x_3 q] G_j - M_j )              (9 residuals)
//
// with x_1, x_2, x_3 the triangle's deformed target vertices, q its fourth point, G_j = D W_j^-1
// (4 by 3: the target neutral's frame inverted, D taking differences to the first corner) and
// M_j the source's deformation gradient in the target's frame. |r_j|^2 = w_j |T_j - M_j|_F^2 with
// T_j the target's gradient. Parameters: x_1, x_2, x_3, q (3 each, the target's units). Linear
// in them, written as a templated functor for autodiff.

#include <ceres/autodiff_cost_function.h>
#include <glog/logging.h>

#include <Eigen/Core>
#include <cmath>

namespace facefit {

class DeformationGradientCost {
 public:
  DeformationGradientCost(double sqrt_weight, const Eigen::Matrix<double, 4, 3>& op,
                          const Eigen::Matrix3d& gradient)
      : sqrt_weight_(sqrt_weight), operator_(op), gradient_(gradient) {}

  template <typename T>
  bool operator()(const T* const x1, const T* const x2, const T* const x3, const T* const q,
                  T* residuals) const {
    const T* const point[4] = {x1, x2, x3, q};
    for (int row = 0; row < 3; ++row) {
      for (int col = 0; col < 3; ++col) {
        T value = T(-gradient_(row, col));
        for (int k = 0; k < 4; ++k) value += point[k][row] * T(operator_(k, col));
        residuals[3 * row + col] = T(sqrt_weight_) * value;
      }
    }
    return true;
  }

  // weight w_j >= 0; op G_j; gradient M_j (deformation_transfer.h's TransferTerms and
  // TargetGradients).
  static ceres::CostFunction* Create(double weight, const Eigen::Matrix<double, 4, 3>& op,
                                     const Eigen::Matrix3d& gradient) {
    CHECK_GE(weight, 0.0);
    return new ceres::AutoDiffCostFunction<DeformationGradientCost, 9, 3, 3, 3, 3>(
        new DeformationGradientCost(std::sqrt(weight), op, gradient));
  }

 private:
  double sqrt_weight_;
  Eigen::Matrix<double, 4, 3> operator_;
  Eigen::Matrix3d gradient_;
};

}  // namespace facefit
