#pragma once
// Small smooth scalar functions the synthetic face is built from: a C1 profile through knots,
// smoothsteps and Gaussian bumps. Header-only, used by face_surface.cc and face_model.cc.

#include <algorithm>
#include <cmath>
#include <initializer_list>
#include <utility>
#include <vector>

namespace facefit::synth_internal {

// Cubic Hermite interpolation through knots (x_k, y_k), x increasing, with finite-difference
// (Catmull-Rom) tangents: C1, exact at the knots, constant beyond the end knots.
class SmoothProfile {
 public:
  SmoothProfile(std::initializer_list<std::pair<double, double>> knots) {
    for (const auto& [x, y] : knots) {
      x_.push_back(x);
      y_.push_back(y);
    }
    const size_t n = x_.size();
    slope_.assign(n, 0.0);
    for (size_t k = 1; k + 1 < n; ++k) {
      slope_[k] = (y_[k + 1] - y_[k - 1]) / (x_[k + 1] - x_[k - 1]);
    }
  }
  double operator()(double x) const {
    if (x <= x_.front()) return y_.front();
    if (x >= x_.back()) return y_.back();
    const size_t k = std::upper_bound(x_.begin(), x_.end(), x) - x_.begin() - 1;
    const double h = x_[k + 1] - x_[k];
    const double t = (x - x_[k]) / h;
    const double t2 = t * t, t3 = t2 * t;
    return (2 * t3 - 3 * t2 + 1) * y_[k] + (t3 - 2 * t2 + t) * h * slope_[k] +
           (-2 * t3 + 3 * t2) * y_[k + 1] + (t3 - t2) * h * slope_[k + 1];
  }

 private:
  std::vector<double> x_, y_, slope_;
};

// 0 for x <= edge0, 1 for x >= edge1, quintic (C2) in between. Works for edge0 > edge1 too.
inline double SmoothStep(double edge0, double edge1, double x) {
  const double t = std::clamp((x - edge0) / (edge1 - edge0), 0.0, 1.0);
  return t * t * t * (t * (6 * t - 15) + 10);
}

// exp(-((s - cs)^2 / rs^2 + (y - cy)^2 / ry^2)).
inline double Gauss(double s, double y, double cs, double cy, double rs, double ry) {
  const double ds = (s - cs) / rs, dy = (y - cy) / ry;
  return std::exp(-(ds * ds + dy * dy));
}

// The same bump at (cs, cy) and its mirror image (-cs, cy).
inline double GaussPair(double s, double y, double cs, double cy, double rs, double ry) {
  return Gauss(s, y, cs, cy, rs, ry) + Gauss(s, y, -cs, cy, rs, ry);
}

}  // namespace facefit::synth_internal
