#pragma once
// Point-to-plane residual of a similarity pose (SICP, method.md section 1):
//
//   r = sqrt(w) * n . (e^l R(q) a + t - b)        (1 residual)
//
// a: source point (template frame), b: its paired target point (scan frame), n: the unit target
// normal at b (scan frame), w >= 0: the pair's weight. Parameters: q, a unit quaternion (w, x, y,
// z; Ceres' order, use QuaternionManifold); t, a translation (3); l, the log of the scale (1), so
// the scale e^l stays positive. The residual only measures the offset along n: the point may
// slide in the target's tangent plane, which is why ICP converges faster with it near the optimum.

#include <ceres/autodiff_cost_function.h>
#include <ceres/rotation.h>

#include <Eigen/Core>
#include <cmath>

namespace facefit {

class PointToPlaneCost {
 public:
  PointToPlaneCost(const Eigen::Vector3d& source, const Eigen::Vector3d& target,
                   const Eigen::Vector3d& target_normal, double weight)
      : source_(source),
        target_(target),
        target_normal_(target_normal),
        sqrt_weight_(std::sqrt(weight)) {}

  template <typename T>
  bool operator()(const T* const quaternion, const T* const translation, const T* const log_scale,
                  T* residuals) const {
    const T source[3] = {T(source_.x()), T(source_.y()), T(source_.z())};
    T rotated[3];
    ceres::UnitQuaternionRotatePoint(quaternion, source, rotated);
    using std::exp;
    const T scale = exp(log_scale[0]);
    T along = T(0.0);
    for (int k = 0; k < 3; ++k) {
      along += T(target_normal_(k)) * (scale * rotated[k] + translation[k] - T(target_(k)));
    }
    residuals[0] = T(sqrt_weight_) * along;
    return true;
  }

  static ceres::CostFunction* Create(const Eigen::Vector3d& source, const Eigen::Vector3d& target,
                                     const Eigen::Vector3d& target_normal, double weight) {
    return new ceres::AutoDiffCostFunction<PointToPlaneCost, 1, 4, 3, 1>(
        new PointToPlaneCost(source, target, target_normal, weight));
  }

 private:
  Eigen::Vector3d source_;
  Eigen::Vector3d target_;
  Eigen::Vector3d target_normal_;
  double sqrt_weight_;
};

}  // namespace facefit
