#include "facefit/mesh/normals.h"

#include <Eigen/Geometry>
#include <cmath>

namespace facefit {
namespace {

// Cross product of triangle f's edges: twice its area times its unit normal.
Eigen::Vector3d DoubleAreaNormal(const Points& positions, const Triangles& triangles, int f) {
  const Eigen::Vector3d a = positions.row(triangles(f, 0));
  const Eigen::Vector3d b = positions.row(triangles(f, 1));
  const Eigen::Vector3d c = positions.row(triangles(f, 2));
  return (b - a).cross(c - a);
}

}  // namespace

Eigen::VectorXd FaceAreas(const Points& positions, const Triangles& triangles) {
  Eigen::VectorXd areas(triangles.rows());
  for (int f = 0; f < triangles.rows(); ++f) {
    areas(f) = 0.5 * DoubleAreaNormal(positions, triangles, f).norm();
  }
  return areas;
}

Points FaceNormals(const Points& positions, const Triangles& triangles) {
  Points normals(triangles.rows(), 3);
  for (int f = 0; f < triangles.rows(); ++f) {
    const Eigen::Vector3d n = DoubleAreaNormal(positions, triangles, f);
    const double length = n.norm();
    normals.row(f) = (length > 0.0 && std::isfinite(length)) ? Eigen::Vector3d(n / length)
                                                              : Eigen::Vector3d::Zero();
  }
  return normals;
}

Eigen::Vector3d MeanFacing(const Points& positions, const Triangles& triangles) {
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  double double_area = 0.0;
  for (int f = 0; f < triangles.rows(); ++f) {
    const Eigen::Vector3d n = DoubleAreaNormal(positions, triangles, f);
    const double length = n.norm();
    if (!(length > 0.0 && std::isfinite(length))) continue;
    sum += n;
    double_area += length;
  }
  return double_area > 0.0 ? Eigen::Vector3d(sum / double_area) : Eigen::Vector3d::Zero();
}

Points VertexNormals(const Points& positions, const Triangles& triangles) {
  // Summing un-normalised cross products weights every face normal by twice its area.
  Points normals = Points::Zero(positions.rows(), 3);
  for (int f = 0; f < triangles.rows(); ++f) {
    const Eigen::Vector3d n = DoubleAreaNormal(positions, triangles, f);
    if (!n.allFinite()) continue;
    for (int k = 0; k < 3; ++k) normals.row(triangles(f, k)) += n.transpose();
  }
  for (int v = 0; v < normals.rows(); ++v) {
    const double length = normals.row(v).norm();
    if (length > 0.0) {
      normals.row(v) /= length;
    } else {
      normals.row(v).setZero();
    }
  }
  return normals;
}

double MeanEdgeLength(const Points& positions, const Triangles& triangles) {
  if (triangles.rows() == 0) return 0.0;
  double sum = 0.0;
  for (int f = 0; f < triangles.rows(); ++f) {
    for (int k = 0; k < 3; ++k) {
      sum += (positions.row(triangles(f, k)) - positions.row(triangles(f, (k + 1) % 3))).norm();
    }
  }
  return sum / (3.0 * static_cast<double>(triangles.rows()));
}

}  // namespace facefit
