#pragma once
// The lumped (diagonal) mass matrix M: each vertex's share of the surface area. Scaling the mesh
// by s scales M by s^2. The diagonal sums to the total area.

#include <Eigen/Sparse>

#include "facefit/mesh/mesh.h"

namespace facefit {

enum class MassType {
  kBarycentric,  // A third of each incident triangle's area.
  // Mixed Voronoi (Meyer et al. 2003): circumcentric Voronoi areas for non-obtuse triangles; an
  // obtuse triangle gives half its area to the obtuse corner and a quarter to each other one.
  kVoronoi,
};

// `positions` #V by 3, `triangles` #F by 3. Returns #V by #V diagonal, in squared position
// units. An unreferenced vertex gets zero mass; a zero-area triangle adds nothing.
Eigen::SparseMatrix<double> MassMatrix(const Points& positions, const Triangles& triangles,
                                       MassType type = MassType::kVoronoi);

}  // namespace facefit
