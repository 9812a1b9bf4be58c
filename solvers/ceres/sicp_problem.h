#pragma once
// One SICP similarity-pose problem (method.md section 1) over fixed pairs, solved with Ceres:
//
//   minimise  sum_i rho( w_i |r_i|^2 / u^2 ) u^2 / 2
//   r_i = s R a_i + t - b_i                 (point-to-point, 3 residuals per pair), or
//   r_i = n_i . (s R a_i + t - b_i)         (point-to-plane, 1 residual per pair),
//
// over one pose: a unit quaternion (ceres::QuaternionManifold), a translation and the log of the
// scale (s = e^l > 0, optionally bounded). `u` (residual_unit) is the length the residuals are
// measured in before the loss, so the loss scale is unit-free; with no loss, u cancels and the
// problem is exactly the one the closed-form solvers of solvers/closed_form/umeyama.h solve.
//
// Internally the points are centred on their weighted centroids and divided by u (and the source
// by u / s_initial), so the solve is equally well conditioned in any unit and at any distance
// from the origin; the pose is mapped back exactly afterwards.

#include <Eigen/Core>
#include <limits>
#include <string>

#include "facefit/geometry/sim3.h"
#include "facefit/mesh/mesh.h"

namespace facefit {

struct SimilarityProblemOptions {
  // Point-to-plane residuals (1 per pair) instead of point-to-point (3). Default false.
  bool point_to_plane = false;
  // Robust loss, a name of solvers/ceres/loss_registry.h. Default "none".
  std::string loss = "none";
  // The loss's bend point, in units of residual_unit (> 0). Default 1.
  double loss_scale = 1.0;
  // Length (target units, > 0) residuals are divided by before the loss. Default 1.
  double residual_unit = 1.0;
  // Estimate the scale; false keeps the initial scale. Default true.
  bool estimate_scale = true;
  // Scale bounds (target units per source unit), 0 <= min_scale <= max_scale. Default unbounded.
  double min_scale = 0.0;
  double max_scale = std::numeric_limits<double>::infinity();
  // Ceres Levenberg-Marquardt iterations, >= 1. Default 50.
  int max_num_iterations = 50;
  // Ceres' tolerances (see ceres/solver.h): stop when |delta cost| / cost < function_tolerance,
  // or max-norm of the projected gradient < gradient_tolerance, or |delta x| / (|x| + tol) <
  // parameter_tolerance. In the normalised frame above, so unit-free. Defaults 1e-10, 1e-12,
  // 1e-10 (ample for an inner SICP step; the twin tests use 1e-16).
  double function_tolerance = 1e-10;
  double gradient_tolerance = 1e-12;
  double parameter_tolerance = 1e-10;

  // Throws InputError naming the field when a value is out of range.
  void Check() const;
};

struct SimilarityProblemResult {
  Sim3 target_from_source;  // The solved pose (the initial one if Ceres found nothing usable).
  // sum_i rho(w_i |r_i|^2 / u^2) u^2 / 2 at the start and the end, in target units squared; with
  // no loss this is 0.5 sum_i w_i |r_i|^2.
  double initial_cost = 0.0;
  double final_cost = 0.0;
  int iterations = 0;       // Ceres iterations.
  bool usable = false;      // Ceres' IsSolutionUsable().
  std::string report;       // Ceres' BriefReport().
};

// `source` (#N by 3, source frame), `target` (#N by 3, target frame), `target_normals` (#N by 3,
// unit; may be empty for point-to-point), `weights` (#N, >= 0). `initial` is target_from_source.
SimilarityProblemResult SolveSimilarityProblem(const Points& source, const Points& target,
                                               const Points& target_normals,
                                               const Eigen::VectorXd& weights, const Sim3& initial,
                                               const SimilarityProblemOptions& options);

// The stretched similarity of `initial` (its axes kept) minimising
//   0.5 sum_i w_i (n_i . (R A diag(m) A^T a_i + t - b_i))^2
// with Ceres, unbounded and without a loss: the twin of the closed form's
// EstimateStretchedSimilarityPointToPlane (solvers/closed_form/umeyama.h). Normalised as
// SolveSimilarityProblem (centroids, residual_unit, the initial stretches' geometric mean); of
// `options` it reads residual_unit, max_num_iterations and the tolerances.
struct StretchedSimilarityProblemResult {
  StretchedSimilarity target_from_source;  // The initial pose if Ceres found nothing usable.
  double initial_cost = 0.0;  // 0.5 sum_i w_i r_i^2 at the start and the end (target units^2).
  double final_cost = 0.0;
  int iterations = 0;
  bool usable = false;
};
StretchedSimilarityProblemResult SolveStretchedSimilarityProblem(
    const Points& source, const Points& target, const Points& target_normals,
    const Eigen::VectorXd& weights, const StretchedSimilarity& initial,
    const SimilarityProblemOptions& options);

}  // namespace facefit
