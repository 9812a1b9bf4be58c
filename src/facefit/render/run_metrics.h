#pragma once
// The headline numbers of a run, computed the same way wherever they are shown (report, demo):
// alignment error against a known similarity and vertex error against a known face.

#include <Eigen/Core>
#include <vector>

#include "facefit/geometry/sim3.h"
#include "facefit/mesh/mesh.h"
#include "facefit/render/rasterizer.h"

namespace facefit {

// Order statistics of non-negative errors; every field 0 when count is 0.
struct ErrorSummary {
  int count = 0;
  double mean = 0.0;
  double median = 0.0;
  double p95 = 0.0;  // 95th percentile (linear interpolation between order statistics).
  double max = 0.0;
};
// Non-finite values are left out (and not counted).
ErrorSummary Summarize(const std::vector<double>& values);
ErrorSummary Summarize(const Eigen::VectorXd& values);

// |a_i - b_i| per row of two #V by 3 position sets in the same frame and units (same topology).
Eigen::VectorXd VertexDistances(const Points& a, const Points& b);

// Extent of `positions` along the face's left-right axis (frame.up x frame.forward), in their
// units: the "face width" that relative errors are quoted against.
double FaceWidth(const Points& positions, const ViewFrame& frame);

// How far an estimated scan_from_template is from the true one.
struct SimilarityError {
  double rotation_deg = 0.0;   // Angle of estimated.rotation^T * truth.rotation.
  double scale_percent = 0.0;  // 100 * |estimated.scale / truth.scale - 1|.
  // Distance between where the two transforms put the template's centroid, in scan units; it
  // does not depend on where the template's origin happens to be, unlike raw translations.
  double translation = 0.0;
  double translation_percent_of_face_width = 0.0;  // 100 * translation / face_width.
};
// `template_centroid` in the template frame; `face_width` in scan units (> 0).
SimilarityError CompareSimilarity(const Sim3& estimated, const Sim3& truth,
                                  const Eigen::Vector3d& template_centroid, double face_width);

}  // namespace facefit
