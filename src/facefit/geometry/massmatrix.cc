#include "facefit/geometry/massmatrix.h"

#include <vector>

#include "facefit/geometry/triangle_cotangents.h"

namespace facefit {

Eigen::SparseMatrix<double> MassMatrix(const Points& positions, const Triangles& triangles,
                                       MassType type) {
  Eigen::VectorXd mass = Eigen::VectorXd::Zero(positions.rows());
  for (int f = 0; f < triangles.rows(); ++f) {
    const TriangleCorners corners = MeasureTriangle(positions, triangles, f);
    const double area = 0.5 * corners.double_area;
    if (!(area > 0.0)) continue;
    Eigen::Vector3d share;
    if (type == MassType::kBarycentric) {
      share.setConstant(area / 3.0);
    } else {
      int obtuse = -1;
      for (int k = 0; k < 3; ++k) {
        if (corners.dot(k) < 0.0) obtuse = k;
      }
      if (obtuse >= 0) {
        // Meyer et al.: the Voronoi cell would leave the triangle; give the obtuse corner half.
        share.setConstant(area / 4.0);
        share(obtuse) = area / 2.0;
      } else {
        // Voronoi area of corner k: (|e_kj|^2 cot(angle at i) + |e_ki|^2 cot(angle at j)) / 8,
        // with cot = dot / 2A; the three shares sum to the area exactly.
        const Eigen::Vector3d cot = corners.dot / corners.double_area;
        for (int k = 0; k < 3; ++k) {
          const int i = (k + 1) % 3, j = (k + 2) % 3;
          // Edge (k, i) is opposite j; edge (k, j) is opposite i.
          share(k) = (corners.squared_edge(j) * cot(j) + corners.squared_edge(i) * cot(i)) / 8.0;
        }
      }
    }
    for (int k = 0; k < 3; ++k) mass(triangles(f, k)) += share(k);
  }
  std::vector<Eigen::Triplet<double>> entries;
  entries.reserve(mass.size());
  for (int v = 0; v < mass.size(); ++v) entries.emplace_back(v, v, mass(v));
  Eigen::SparseMatrix<double> matrix(positions.rows(), positions.rows());
  matrix.setFromTriplets(entries.begin(), entries.end());
  return matrix;
}

}  // namespace facefit
