#include "facefit/pipeline/anderson.h"

#include <glog/logging.h>

#include <Eigen/QR>

namespace facefit {

AndersonAccelerator::AndersonAccelerator(int depth) : depth_(depth) { CHECK_GE(depth_, 1); }

void AndersonAccelerator::Reset() {
  has_previous_ = false;
  residual_differences_.clear();
  image_differences_.clear();
}

Eigen::VectorXd AndersonAccelerator::Next(const Eigen::VectorXd& x, const Eigen::VectorXd& image) {
  CHECK_EQ(x.size(), image.size());
  const Eigen::VectorXd residual = image - x;
  if (has_previous_) {
    residual_differences_.push_back(residual - previous_residual_);
    image_differences_.push_back(image - previous_image_);
    if (static_cast<int>(residual_differences_.size()) > depth_) {
      residual_differences_.pop_front();
      image_differences_.pop_front();
    }
  }
  previous_residual_ = residual;
  previous_image_ = image;
  has_previous_ = true;
  const int m = static_cast<int>(residual_differences_.size());
  if (m == 0) return image;
  Eigen::MatrixXd dF(x.size(), m), dG(x.size(), m);
  for (int j = 0; j < m; ++j) {
    dF.col(j) = residual_differences_[j];
    dG.col(j) = image_differences_[j];
  }
  // Rank-revealing QR: nearly parallel secants (a converged coordinate) get no weight.
  const Eigen::VectorXd gamma = dF.colPivHouseholderQr().solve(residual);
  if (!gamma.allFinite()) return image;
  return image - dG * gamma;
}

}  // namespace facefit
