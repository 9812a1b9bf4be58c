#include "facefit/geometry/cotmatrix.h"

#include <Eigen/Geometry>
#include <vector>

#include "facefit/geometry/triangle_cotangents.h"

namespace facefit {

Eigen::SparseMatrix<double> CotangentMatrix(const Points& positions, const Triangles& triangles) {
  std::vector<Eigen::Triplet<double>> entries;
  entries.reserve(12 * static_cast<size_t>(triangles.rows()));
  for (int f = 0; f < triangles.rows(); ++f) {
    const Eigen::Vector3d cot = TriangleCotangents(positions, triangles, f);
    for (int k = 0; k < 3; ++k) {
      // The angle at corner k is opposite the edge (i, j).
      const int i = triangles(f, (k + 1) % 3), j = triangles(f, (k + 2) % 3);
      const double w = 0.5 * cot(k);
      entries.emplace_back(i, j, w);
      entries.emplace_back(j, i, w);
      entries.emplace_back(i, i, -w);
      entries.emplace_back(j, j, -w);
    }
  }
  Eigen::SparseMatrix<double> cotangent(positions.rows(), positions.rows());
  cotangent.setFromTriplets(entries.begin(), entries.end());
  return cotangent;
}

}  // namespace facefit
