#pragma once
// The cotangent Laplacian C (libigl's sign convention).
//
//   C_ij = (cot a_ij + cot b_ij) / 2   for an edge (i, j), a_ij and b_ij the angles opposite it
//                                       (one angle on a boundary edge),
//   C_ii = -sum_{j != i} C_ij,
//
// so C is symmetric and negative semi-definite, C * 1 = 0, and -x' C x is the Dirichlet energy
// of a piecewise-linear x. It is scale invariant: scaling the mesh by s leaves C unchanged.
// The Laplace-Beltrami operator is L = M^-1 C with M from massmatrix.h.

#include <Eigen/Sparse>

#include "facefit/mesh/mesh.h"

namespace facefit {

// `positions` #V by 3 (any unit), `triangles` #F by 3. Returns #V by #V, dimensionless.
// Obtuse triangles give negative weights (C stays negative semi-definite: every triangle's
// contribution is). Degenerate triangles contribute finite values: a triangle's three cotangents
// share the denominator max(2 * area, 1e-6 * sum of squared edges), which keeps them finite
// (|cot| <= ~1e6) and the contribution negative semi-definite (triangle_cotangents.h); a triangle
// collapsed to a point contributes nothing.
Eigen::SparseMatrix<double> CotangentMatrix(const Points& positions, const Triangles& triangles);

}  // namespace facefit
