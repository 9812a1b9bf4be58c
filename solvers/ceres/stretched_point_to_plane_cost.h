#pragma once
// Point-to-plane residual of a stretched similarity (SicpOptions::stretch; geometry/sim3.h's
// StretchedSimilarity with its axes folded into the source):
//
//   r = sqrt(w) * n . (R(q) (e^l (.) u) + t - b)        (1 residual)
//
// u: the source point's coordinates along the stretch axes (A^T a), b: its paired target point,
// n: the unit target normal at b, w >= 0: the pair's weight, (.) the element-wise product.
// Parameters: q, a unit quaternion (w, x, y, z; QuaternionManifold) for R A; t, a translation
// (3); l, the logs of the three stretches (3), so each stays positive.

#include <ceres/autodiff_cost_function.h>
#include <ceres/rotation.h>

#include <Eigen/Core>
#include <cmath>

namespace facefit {

class StretchedPointToPlaneCost {
 public:
  StretchedPointToPlaneCost(const Eigen::Vector3d& source_along_axes, const Eigen::Vector3d& target,
                            const Eigen::Vector3d& target_normal, double weight)
      : source_(source_along_axes),
        target_(target),
        target_normal_(target_normal),
        sqrt_weight_(std::sqrt(weight)) {}

  template <typename T>
  bool operator()(const T* const quaternion, const T* const translation, const T* const log_stretch,
                  T* residuals) const {
    using std::exp;
    const T stretched[3] = {exp(log_stretch[0]) * T(source_.x()),
                            exp(log_stretch[1]) * T(source_.y()),
                            exp(log_stretch[2]) * T(source_.z())};
    T rotated[3];
    ceres::UnitQuaternionRotatePoint(quaternion, stretched, rotated);
    T along = T(0.0);
    for (int k = 0; k < 3; ++k) {
      along += T(target_normal_(k)) * (rotated[k] + translation[k] - T(target_(k)));
    }
    residuals[0] = T(sqrt_weight_) * along;
    return true;
  }

  static ceres::CostFunction* Create(const Eigen::Vector3d& source_along_axes,
                                     const Eigen::Vector3d& target,
                                     const Eigen::Vector3d& target_normal, double weight) {
    return new ceres::AutoDiffCostFunction<StretchedPointToPlaneCost, 1, 4, 3, 3>(
        new StretchedPointToPlaneCost(source_along_axes, target, target_normal, weight));
  }

 private:
  Eigen::Vector3d source_;
  Eigen::Vector3d target_;
  Eigen::Vector3d target_normal_;
  double sqrt_weight_;
};

}  // namespace facefit
