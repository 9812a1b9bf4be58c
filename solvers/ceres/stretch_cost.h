#pragma once
// Membrane (stretching) residual of the variational shell on one triangle t with rest corners
// p0, p1, p2:
//
//   r_t = sqrt(ks A_t) [grad d^x, grad d^y, grad d^z]       (9 residuals)
//   grad d^c = sum_k d_k^c g_k,   g_k = n x (p_{k+2} - p_{k+1}) / (2 A_t)
//
// g_k is the gradient of corner k's hat function (n the unit normal, A_t the area), so grad d^c
// is the exact gradient of the piecewise-linear coordinate c of the displacement. Summed over
// triangles, sum_t |r_t|^2 = ks sum_t A_t |grad d|^2 = ks d'(-C)d, the Dirichlet energy with the
// cotangent matrix C, exactly. A residual per edge with weight sqrt(C_ij) would not do: C_ij is
// negative across obtuse angles. Parameters: the three corner displacements d_0, d_1, d_2 (3
// each). Linear in d, written as a templated functor for autodiff.

#include <ceres/autodiff_cost_function.h>
#include <glog/logging.h>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cmath>

namespace facefit {

class StretchCost {
 public:
  // sqrt_weight: sqrt(ks A_t); gradients: g_0, g_1, g_2 (rows), as in the file comment.
  StretchCost(double sqrt_weight, const Eigen::Matrix3d& gradients)
      : sqrt_weight_(sqrt_weight), gradients_(gradients) {}

  template <typename T>
  bool operator()(const T* const d0, const T* const d1, const T* const d2, T* residuals) const {
    const T* const d[3] = {d0, d1, d2};
    for (int axis = 0; axis < 3; ++axis) {
      for (int c = 0; c < 3; ++c) {
        T gradient = T(0.0);
        for (int k = 0; k < 3; ++k) gradient += T(gradients_(k, axis)) * d[k][c];
        residuals[3 * c + axis] = T(sqrt_weight_) * gradient;
      }
    }
    return true;
  }

  // ks >= 0; p0, p1, p2: the triangle's rest corners (any unit: the residual is scale-free, as
  // C is). The triangle must have a positive area.
  static ceres::CostFunction* Create(double ks, const Eigen::Vector3d& p0,
                                     const Eigen::Vector3d& p1, const Eigen::Vector3d& p2) {
    CHECK_GE(ks, 0.0);
    const Eigen::Vector3d cross = (p1 - p0).cross(p2 - p0);
    const double double_area = cross.norm();
    CHECK_GT(double_area, 0.0) << "degenerate triangle";
    const Eigen::Vector3d normal = cross / double_area;
    const Eigen::Vector3d corner[3] = {p0, p1, p2};
    Eigen::Matrix3d gradients;
    for (int k = 0; k < 3; ++k) {
      gradients.row(k) =
          normal.cross(corner[(k + 2) % 3] - corner[(k + 1) % 3]).transpose() / double_area;
    }
    return new ceres::AutoDiffCostFunction<StretchCost, 9, 3, 3, 3>(
        new StretchCost(std::sqrt(ks * 0.5 * double_area), gradients));
  }

 private:
  double sqrt_weight_;
  Eigen::Matrix3d gradients_;
};

}  // namespace facefit
