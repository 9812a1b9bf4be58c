#pragma once
// Deformation transfer (solvers/closed_form/deformation_transfer.h) as a Ceres problem: one
// 3-vector parameter block per touched target vertex and per fourth point, one
// DeformationGradientCost per kept triangle. The energy is linear least squares, so its
// minimiser is the closed form's: the twin test checks it. Plain inputs, so this file depends on
// no other solver.

#include <ceres/solver.h>

#include <Eigen/Core>
#include <vector>

#include "facefit/mesh/mesh.h"

namespace facefit {

struct CeresTransferInput {
  Triangles triangles;  // The shared triangle list.
  std::vector<int> kept;  // Rows of `triangles` with a term.
  std::vector<Eigen::Matrix<double, 4, 3>> operators;  // G_j per kept triangle.
  std::vector<double> weights;                          // w_j per kept triangle.
  std::vector<Eigen::Matrix3d> gradients;               // M_j per kept triangle.
  // Vertices held constant (the gauge: one per component), at their rows of `start`.
  std::vector<int> anchors;
  Points start;  // #V by 3: the initial vertices (the target neutral).
};

// Minimises E from `start` (fourth points started at the start's own fourth vertices), with
// SPARSE_NORMAL_CHOLESKY. Writes the vertices (#V by 3; untouched ones keep `start`) and the
// fourth points (#kept by 3); returns Ceres' summary (cost = E / 2).
ceres::Solver::Summary SolveTransferCeres(const CeresTransferInput& input, Points* vertices,
                                          Points* fourth_points);

}  // namespace facefit
