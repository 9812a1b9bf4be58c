#pragma once
// Anderson acceleration (type II, Walker & Ni 2011) of a fixed-point iteration x <- G(x), as
// used to speed up ICP-like alternations (Pavlov et al. 2018; Zhang et al. 2019, "Fast and Robust
// ICP"). With the last m differences of residuals f = G(x) - x and of images G(x),
//
//   gamma = argmin |f_k - dF gamma|,   x_{k+1} = G(x_k) - dG gamma,
//
// i.e. the image extrapolated along the recent secant directions. The caller safeguards it (the
// shell fit keeps the step only when it lowers the fit energy, else takes the plain image and
// Reset()s), which makes the accelerated iteration monotone like the plain one.

#include <Eigen/Core>
#include <deque>

namespace facefit {

class AndersonAccelerator {
 public:
  // depth m >= 1: how many past differences the extrapolation uses.
  explicit AndersonAccelerator(int depth);

  // x: the current iterate; image: G(x) (same size, any shape flattened column-major). Returns
  // the accelerated next iterate (the image itself on the first call after a Reset()).
  Eigen::VectorXd Next(const Eigen::VectorXd& x, const Eigen::VectorXd& image);

  // Forgets the history (after a rejected step, or when G changes).
  void Reset();

  int depth() const { return depth_; }
  int history() const { return static_cast<int>(residual_differences_.size()); }

 private:
  int depth_;
  bool has_previous_ = false;
  Eigen::VectorXd previous_residual_;
  Eigen::VectorXd previous_image_;
  std::deque<Eigen::VectorXd> residual_differences_;
  std::deque<Eigen::VectorXd> image_differences_;
};

}  // namespace facefit
