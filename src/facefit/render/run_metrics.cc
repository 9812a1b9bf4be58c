#include "facefit/render/run_metrics.h"

#include <glog/logging.h>

#include <algorithm>
#include <cmath>

namespace facefit {

ErrorSummary Summarize(const std::vector<double>& values) {
  std::vector<double> sorted;
  sorted.reserve(values.size());
  for (double v : values) {
    if (std::isfinite(v)) sorted.push_back(v);
  }
  ErrorSummary summary;
  if (sorted.empty()) return summary;
  std::sort(sorted.begin(), sorted.end());
  summary.count = static_cast<int>(sorted.size());
  double sum = 0.0;
  for (double v : sorted) sum += v;
  summary.mean = sum / summary.count;
  auto quantile = [&](double q) {
    const double position = q * (summary.count - 1);
    const size_t lo = static_cast<size_t>(std::floor(position));
    const size_t hi = std::min(lo + 1, sorted.size() - 1);
    return sorted[lo] + (position - lo) * (sorted[hi] - sorted[lo]);
  };
  summary.median = quantile(0.5);
  summary.p95 = quantile(0.95);
  summary.max = sorted.back();
  return summary;
}

ErrorSummary Summarize(const Eigen::VectorXd& values) {
  return Summarize(std::vector<double>(values.data(), values.data() + values.size()));
}

Eigen::VectorXd VertexDistances(const Points& a, const Points& b) {
  CHECK_EQ(a.rows(), b.rows()) << "VertexDistances needs the same topology";
  return (a - b).rowwise().norm();
}

double FaceWidth(const Points& positions, const ViewFrame& frame) {
  if (positions.rows() == 0) return 0.0;
  const Eigen::Vector3d side = frame.up.cross(frame.forward).normalized();
  const Eigen::VectorXd along = positions * side;
  return along.maxCoeff() - along.minCoeff();
}

SimilarityError CompareSimilarity(const Sim3& estimated, const Sim3& truth,
                                  const Eigen::Vector3d& template_centroid, double face_width) {
  CHECK_GT(face_width, 0.0);
  SimilarityError error;
  error.rotation_deg = RotationAngleDeg(estimated.rotation, truth.rotation);
  error.scale_percent = 100.0 * std::abs(estimated.scale / truth.scale - 1.0);
  error.translation = (estimated * template_centroid - truth * template_centroid).norm();
  error.translation_percent_of_face_width = 100.0 * error.translation / face_width;
  return error;
}

}  // namespace facefit
