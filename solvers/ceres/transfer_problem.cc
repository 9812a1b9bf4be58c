#include "solvers/ceres/transfer_problem.h"

#include <ceres/problem.h>
#include <glog/logging.h>

#include "facefit/geometry/deformation_gradient.h"
#include "facefit/util/parallel.h"
#include "solvers/ceres/deformation_gradient_cost.h"

namespace facefit {

ceres::Solver::Summary SolveTransferCeres(const CeresTransferInput& input, Points* vertices,
                                          Points* fourth_points) {
  const size_t num_kept = input.kept.size();
  CHECK_EQ(input.operators.size(), num_kept);
  CHECK_EQ(input.weights.size(), num_kept);
  CHECK_EQ(input.gradients.size(), num_kept);
  *vertices = input.start;
  fourth_points->resize(num_kept, 3);
  ceres::Problem problem;
  for (size_t k = 0; k < num_kept; ++k) {
    const Eigen::Vector3i t = input.triangles.row(input.kept[k]).transpose();
    fourth_points->row(k) =
        FourthVertex(input.start.row(t(0)).transpose(), input.start.row(t(1)).transpose(),
                     input.start.row(t(2)).transpose())
            .transpose();
    problem.AddResidualBlock(
        DeformationGradientCost::Create(input.weights[k], input.operators[k], input.gradients[k]),
        nullptr, vertices->row(t(0)).data(), vertices->row(t(1)).data(),
        vertices->row(t(2)).data(), fourth_points->row(k).data());
  }
  // The gauge: E is blind to translating a component; holding one vertex of each fixes it.
  for (const int a : input.anchors) problem.SetParameterBlockConstant(vertices->row(a).data());
  ceres::Solver::Options options;
  options.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
  // E is linear least squares: a trust region wide open from the start makes the first
  // Levenberg-Marquardt step the Gauss-Newton step, the minimiser; the rest only confirm it.
  options.initial_trust_region_radius = 1e16;
  options.max_num_iterations = 10;
  options.function_tolerance = 1e-14;
  options.gradient_tolerance = 1e-16;
  options.parameter_tolerance = 1e-14;
  options.num_threads = 2;
  ceres::Solver::Summary summary;
  OneThreadOpenMpTeams();  // Sparse Cholesky is CHOLMOD's.
  ceres::Solve(options, &problem, &summary);
  return summary;
}

}  // namespace facefit
