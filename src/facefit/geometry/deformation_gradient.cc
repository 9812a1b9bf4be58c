#include "facefit/geometry/deformation_gradient.h"

#include <glog/logging.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

namespace facefit {

Eigen::Vector3d FourthVertex(const Eigen::Vector3d& v1, const Eigen::Vector3d& v2,
                             const Eigen::Vector3d& v3) {
  const Eigen::Vector3d n = (v2 - v1).cross(v3 - v1);
  const double length = n.norm();
  CHECK_GT(length, 0.0) << "degenerate triangle";
  return v1 + n / std::sqrt(length);
}

Eigen::Matrix3d TriangleFrame(const Eigen::Vector3d& v1, const Eigen::Vector3d& v2,
                              const Eigen::Vector3d& v3) {
  Eigen::Matrix3d frame;
  frame.col(0) = v2 - v1;
  frame.col(1) = v3 - v1;
  frame.col(2) = FourthVertex(v1, v2, v3) - v1;
  return frame;
}

double TriangleShapeQuality(const Eigen::Vector3d& v1, const Eigen::Vector3d& v2,
                            const Eigen::Vector3d& v3) {
  const double longest =
      std::max({(v2 - v1).squaredNorm(), (v3 - v2).squaredNorm(), (v1 - v3).squaredNorm()});
  if (!(longest > 0.0)) return 0.0;
  return (v2 - v1).cross(v3 - v1).norm() / longest;
}

}  // namespace facefit
