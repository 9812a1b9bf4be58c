#include "solvers/ceres/sicp_problem.h"

#include <ceres/ceres.h>
#include <ceres/rotation.h>
#include <glog/logging.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <memory>

#include "facefit/util/errors.h"
#include "solvers/ceres/loss_registry.h"
#include "solvers/ceres/point_to_plane_cost.h"
#include "solvers/ceres/point_to_point_cost.h"
#include "solvers/ceres/stretched_point_to_plane_cost.h"

namespace facefit {
namespace {

std::string Str(double value) { return std::to_string(value); }

// Dense QR on one thread (a pose has at most 10 parameters), quiet, with `options`' limits.
ceres::Solver::Options SolverOptions(const SimilarityProblemOptions& options) {
  ceres::Solver::Options solver_options;
  solver_options.linear_solver_type = ceres::DENSE_QR;
  solver_options.max_num_iterations = options.max_num_iterations;
  solver_options.function_tolerance = options.function_tolerance;
  solver_options.gradient_tolerance = options.gradient_tolerance;
  solver_options.parameter_tolerance = options.parameter_tolerance;
  solver_options.num_threads = 1;
  solver_options.logging_type = ceres::SILENT;
  return solver_options;
}

}  // namespace

void SimilarityProblemOptions::Check() const {
  const std::string where = "SimilarityProblemOptions.";
  if (!IsLossName(loss)) CreateLoss(loss, 1.0, where + "loss");  // Throws, listing valid names.
  if (!(loss_scale > 0.0) || !std::isfinite(loss_scale)) {
    ThrowExpected(where + "loss_scale", "a positive finite number", Str(loss_scale));
  }
  if (!(residual_unit > 0.0) || !std::isfinite(residual_unit)) {
    ThrowExpected(where + "residual_unit", "a positive finite number", Str(residual_unit));
  }
  if (!(min_scale >= 0.0) || !(max_scale >= min_scale) || !(max_scale > 0.0)) {
    ThrowExpected(where + "min_scale,max_scale", "0 <= min_scale <= max_scale, max_scale > 0",
                  Str(min_scale) + "," + Str(max_scale));
  }
  if (max_num_iterations < 1) {
    ThrowExpected(where + "max_num_iterations", ">= 1", std::to_string(max_num_iterations));
  }
  if (!(function_tolerance >= 0.0) || !(gradient_tolerance >= 0.0) ||
      !(parameter_tolerance >= 0.0)) {
    ThrowExpected(where + "*_tolerance", ">= 0",
                  Str(function_tolerance) + "," + Str(gradient_tolerance) + "," +
                      Str(parameter_tolerance));
  }
}

SimilarityProblemResult SolveSimilarityProblem(const Points& source, const Points& target,
                                               const Points& target_normals,
                                               const Eigen::VectorXd& weights, const Sim3& initial,
                                               const SimilarityProblemOptions& options) {
  options.Check();
  CHECK_EQ(source.rows(), target.rows());
  CHECK_EQ(source.rows(), weights.size());
  if (options.point_to_plane) CHECK_EQ(target_normals.rows(), target.rows());

  SimilarityProblemResult result;
  result.target_from_source = initial;
  const double total = weights.sum();
  if (!(total > 0.0)) return result;

  // Normalised frame: a' = (a - a_bar) s0 / u, b' = (b - b_bar) / u, so that the pose there is
  // s' = s / s0, R' = R, t' = (s R a_bar + t - b_bar) / u, and residuals are r / u.
  const double unit = options.residual_unit;
  Sim3 start = initial;
  if (options.estimate_scale) {
    start.scale = std::clamp(start.scale, options.min_scale, options.max_scale);
  }
  const double s0 = start.scale;
  CHECK_GT(s0, 0.0);
  const Eigen::Vector3d a_bar = (source.transpose() * weights) / total;
  const Eigen::Vector3d b_bar = (target.transpose() * weights) / total;

  const Eigen::Quaterniond q0(start.rotation);
  double quaternion[4] = {q0.w(), q0.x(), q0.y(), q0.z()};
  Eigen::Vector3d translation = (start * a_bar - b_bar) / unit;
  double log_scale = 0.0;

  ceres::Problem problem;
  ceres::LossFunction* loss = CreateLoss(options.loss, options.loss_scale).release();
  bool loss_used = false;
  for (int i = 0; i < source.rows(); ++i) {
    if (weights(i) == 0.0) continue;
    const Eigen::Vector3d a = (source.row(i).transpose() - a_bar) * (s0 / unit);
    const Eigen::Vector3d b = (target.row(i).transpose() - b_bar) / unit;
    ceres::CostFunction* cost =
        options.point_to_plane
            ? PointToPlaneCost::Create(a, b, target_normals.row(i).transpose(), weights(i))
            : PointToPointCost::Create(a, b, weights(i));
    problem.AddResidualBlock(cost, loss, quaternion, translation.data(), &log_scale);
    loss_used = true;
  }
  if (!loss_used) delete loss;  // The problem owns the loss only once a residual uses it.
  problem.SetManifold(quaternion, new ceres::QuaternionManifold);
  if (!options.estimate_scale) {
    problem.SetParameterBlockConstant(&log_scale);
  } else {
    if (options.min_scale > 0.0) {
      problem.SetParameterLowerBound(&log_scale, 0, std::log(options.min_scale / s0));
    }
    if (std::isfinite(options.max_scale)) {
      problem.SetParameterUpperBound(&log_scale, 0, std::log(options.max_scale / s0));
    }
  }

  const ceres::Solver::Options solver_options = SolverOptions(options);
  ceres::Solver::Summary summary;
  ceres::Solve(solver_options, &problem, &summary);
  int iterations = static_cast<int>(summary.iterations.size());
  // Ceres projects trust-region steps onto bounds, which stalls short of the optimum when the
  // scale bound is active (the steps shrink until a tolerance fires). Fixing the scale at its
  // bound and solving again finishes the job: for a fixed scale the rest is unconstrained.
  if (options.estimate_scale && summary.IsSolutionUsable()) {
    const double at_bound_tolerance = 1e-9;
    const bool at_lower = options.min_scale > 0.0 &&
                          log_scale <= std::log(options.min_scale / s0) + at_bound_tolerance;
    const bool at_upper = std::isfinite(options.max_scale) &&
                          log_scale >= std::log(options.max_scale / s0) - at_bound_tolerance;
    if (at_lower || at_upper) {
      log_scale = at_lower ? std::log(options.min_scale / s0) : std::log(options.max_scale / s0);
      problem.SetParameterBlockConstant(&log_scale);
      ceres::Solver::Summary active_set_summary;
      ceres::Solve(solver_options, &problem, &active_set_summary);
      iterations += static_cast<int>(active_set_summary.iterations.size());
      active_set_summary.initial_cost = summary.initial_cost;
      summary = active_set_summary;
    }
  }

  result.initial_cost = summary.initial_cost * unit * unit;
  result.final_cost = summary.final_cost * unit * unit;
  result.iterations = iterations;
  result.usable = summary.IsSolutionUsable();
  result.report = summary.BriefReport();
  if (!result.usable) return result;

  Sim3 solved;
  solved.scale = s0 * std::exp(log_scale);
  solved.rotation =
      Eigen::Quaterniond(quaternion[0], quaternion[1], quaternion[2], quaternion[3])
          .normalized()
          .toRotationMatrix();
  solved.translation = b_bar + unit * translation - solved.scale * (solved.rotation * a_bar);
  result.target_from_source = solved;
  return result;
}

StretchedSimilarityProblemResult SolveStretchedSimilarityProblem(
    const Points& source, const Points& target, const Points& target_normals,
    const Eigen::VectorXd& weights, const StretchedSimilarity& initial,
    const SimilarityProblemOptions& options) {
  options.Check();
  CHECK_EQ(source.rows(), target.rows());
  CHECK_EQ(source.rows(), weights.size());
  CHECK_EQ(target_normals.rows(), target.rows());
  StretchedSimilarityProblemResult result;
  result.target_from_source = initial;
  const double total = weights.sum();
  if (!(total > 0.0)) return result;

  // Normalised frame: u' = A^T (a - a_bar) g0 / u, b' = (b - b_bar) / u, g0 the initial
  // stretches' geometric mean, so that R' = R A, e^l' = m / g0, t' = (L a_bar + t - b_bar) / u.
  const double unit = options.residual_unit;
  const Eigen::Matrix3d& axes = initial.axes;
  const double g0 = initial.MeanScale();
  CHECK_GT(g0, 0.0);
  const Eigen::Vector3d a_bar = (source.transpose() * weights) / total;
  const Eigen::Vector3d b_bar = (target.transpose() * weights) / total;
  const Eigen::Quaterniond q0(initial.rotation * axes);
  double quaternion[4] = {q0.w(), q0.x(), q0.y(), q0.z()};
  Eigen::Vector3d translation = (initial.Linear() * a_bar + initial.translation - b_bar) / unit;
  Eigen::Vector3d log_stretch = (initial.stretch / g0).array().log().matrix();

  ceres::Problem problem;
  for (int i = 0; i < source.rows(); ++i) {
    if (weights(i) == 0.0) continue;
    const Eigen::Vector3d u = axes.transpose() * (source.row(i).transpose() - a_bar) * (g0 / unit);
    const Eigen::Vector3d b = (target.row(i).transpose() - b_bar) / unit;
    problem.AddResidualBlock(
        StretchedPointToPlaneCost::Create(u, b, target_normals.row(i).transpose(), weights(i)),
        nullptr, quaternion, translation.data(), log_stretch.data());
  }
  if (problem.NumResidualBlocks() == 0) return result;
  problem.SetManifold(quaternion, new ceres::QuaternionManifold);

  const ceres::Solver::Options solver_options = SolverOptions(options);
  ceres::Solver::Summary summary;
  ceres::Solve(solver_options, &problem, &summary);
  result.initial_cost = summary.initial_cost * unit * unit;
  result.final_cost = summary.final_cost * unit * unit;
  result.iterations = static_cast<int>(summary.iterations.size());
  result.usable = summary.IsSolutionUsable();
  if (!result.usable) return result;

  StretchedSimilarity solved = initial;
  solved.rotation = Eigen::Quaterniond(quaternion[0], quaternion[1], quaternion[2], quaternion[3])
                        .normalized()
                        .toRotationMatrix() *
                    axes.transpose();
  solved.stretch = g0 * log_stretch.array().exp().matrix();
  solved.translation = b_bar + unit * translation - solved.Linear() * a_bar;
  result.target_from_source = solved;
  return result;
}

}  // namespace facefit
