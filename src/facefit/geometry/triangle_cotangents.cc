#include "facefit/geometry/triangle_cotangents.h"

#include <Eigen/Geometry>
#include <algorithm>

namespace facefit {

TriangleCorners MeasureTriangle(const Points& positions, const Triangles& triangles, int f) {
  TriangleCorners corners;
  const Eigen::Vector3d p[3] = {positions.row(triangles(f, 0)), positions.row(triangles(f, 1)),
                                positions.row(triangles(f, 2))};
  for (int k = 0; k < 3; ++k) {
    const Eigen::Vector3d to_next = p[(k + 1) % 3] - p[k];
    const Eigen::Vector3d to_prev = p[(k + 2) % 3] - p[k];
    corners.dot(k) = to_next.dot(to_prev);
    corners.squared_edge(k) = (p[(k + 2) % 3] - p[(k + 1) % 3]).squaredNorm();
  }
  corners.double_area = (p[1] - p[0]).cross(p[2] - p[0]).norm();
  return corners;
}

Eigen::Vector3d TriangleCotangents(const Points& positions, const Triangles& triangles, int f) {
  const TriangleCorners corners = MeasureTriangle(positions, triangles, f);
  const double denominator =
      std::max(corners.double_area, kMinRelativeDoubleArea * corners.squared_edge.sum());
  if (!(denominator > 0.0)) return Eigen::Vector3d::Zero();
  return corners.dot / denominator;
}

}  // namespace facefit
