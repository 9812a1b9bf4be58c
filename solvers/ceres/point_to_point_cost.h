#pragma once
// Point-to-point residual of a similarity pose (SICP, method.md section 1):
//
//   r = sqrt(w) * (e^l R(q) a + t - b)            (3 residuals)
//
// a: source point (template frame), b: its paired target point (scan frame), w >= 0: the pair's
// weight. Parameters: q, a unit quaternion (w, x, y, z; Ceres' order, use QuaternionManifold);
// t, a translation (3); l, the log of the scale (1), so the scale e^l stays positive.
// The numbers come in already normalised by the caller when it wants unit-free residuals.

#include <ceres/autodiff_cost_function.h>
#include <ceres/rotation.h>

#include <Eigen/Core>
#include <cmath>

namespace facefit {

class PointToPointCost {
 public:
  PointToPointCost(const Eigen::Vector3d& source, const Eigen::Vector3d& target, double weight)
      : source_(source), target_(target), sqrt_weight_(std::sqrt(weight)) {}

  template <typename T>
  bool operator()(const T* const quaternion, const T* const translation, const T* const log_scale,
                  T* residuals) const {
    const T source[3] = {T(source_.x()), T(source_.y()), T(source_.z())};
    T rotated[3];
    ceres::UnitQuaternionRotatePoint(quaternion, source, rotated);
    using std::exp;
    const T scale = exp(log_scale[0]);
    for (int k = 0; k < 3; ++k) {
      residuals[k] = T(sqrt_weight_) * (scale * rotated[k] + translation[k] - T(target_(k)));
    }
    return true;
  }

  static ceres::CostFunction* Create(const Eigen::Vector3d& source, const Eigen::Vector3d& target,
                                     double weight) {
    return new ceres::AutoDiffCostFunction<PointToPointCost, 3, 4, 3, 1>(
        new PointToPointCost(source, target, weight));
  }

 private:
  Eigen::Vector3d source_;
  Eigen::Vector3d target_;
  double sqrt_weight_;
};

}  // namespace facefit
