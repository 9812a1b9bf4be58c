#pragma once
// Closed-form similarity estimation from weighted point pairs (a_i, b_i), the inner step of SICP
// (method.md section 1, eq. 2). Knows nothing of meshes: it gets the numbers.
//
// Point-to-point (Umeyama 1991, Horn 1987), weights w_i >= 0, W = sum_i w_i:
//   minimise E(s, R, t) = sum_i w_i |s R a_i + t - b_i|^2
//   mu_a = sum_i w_i a_i / W,   mu_b = sum_i w_i b_i / W,
//   sigma_a^2 = sum_i w_i |a_i - mu_a|^2 / W,
//   Sigma = sum_i w_i (b_i - mu_b)(a_i - mu_a)^T / W = U D V^T (SVD),
//   S = diag(1, 1, sign(det U det V))   (reflection guard: det R = +1 always),
//   R = U S V^T,   s = tr(D S) / sigma_a^2,   t = mu_b - s R mu_a.
// For a fixed R the energy is a convex quadratic in s, and R does not depend on s, so clamping
// s into [min_scale, max_scale] gives the exact bounded optimum (ICPBS, Du et al. 2007).
//
// Point-to-plane with unit normals n_i at b_i:
//   minimise E(s, R, t) = sum_i w_i (n_i . (s R a_i + t - b_i))^2.
// No closed form exists; we take Gauss-Newton steps, linearised at the current pose about the
// weighted centroid m of the moved points y_i = s R a_i + t:
//   y_i' = e^sigma Exp([omega]_x) (y_i - m) + m + tau,
//   r_i(x) ~ n_i . (y_i - b_i) + ((y_i - m) x n_i) . omega + sigma n_i . (y_i - m) + n_i . tau,
// solve the 7x7 normal equations (damped by lambda, raised when a step does not lower E), apply
// the step exactly (rotation by the angle-axis omega, scale by e^sigma) and repeat until the step
// is below `step_tolerance`. A stationary point of E is a fixed point of the damped iteration, so
// iterated to convergence it reaches the same optimum as any other solver of E.
//
// Point-to-plane with axis stretches (StretchedSimilarity, geometry/sim3.h), A = axes fixed:
//   minimise E(R, m, t) = sum_i w_i (n_i . (R A diag(m) A^T a_i + t - b_i))^2.
// The same damped Gauss-Newton as above with nine unknowns: the rotation and shift as there, and
// each stretch by e^sigma_k about the weighted centroid of the source,
//   r_i(x) ~ ... + sum_k sigma_k m_k (n_i . R A e_k) (A^T (a_i - mu_a))_k,
// and the stretches clamped after each step into the bounds, the largest at most max_stretch_ratio
// times the smallest.
//
// Units: a_i in the source frame, b_i in the target frame; the result is target_from_source.

#include <Eigen/Core>
#include <limits>

#include "facefit/geometry/sim3.h"
#include "facefit/mesh/mesh.h"

namespace facefit {

struct ScaleBounds {
  // Smallest allowed scale (target units per source unit), >= 0. Default 0 (unbounded).
  double min_scale = 0.0;
  // Largest allowed scale, >= min_scale and > 0. Default +infinity (unbounded).
  double max_scale = std::numeric_limits<double>::infinity();
};

// Weighted point-to-point similarity. `source` and `target` are #N by 3, `weights` #N (>= 0).
// When `estimate_scale` is false the scale is fixed at 1 (rigid Kabsch/Horn). Returns false (and
// leaves *target_from_source untouched) when the problem is degenerate: total weight zero, the
// weighted source points coincide, or they are collinear (rotation about their line undefined).
bool EstimateSimilarityPointToPoint(const Points& source, const Points& target,
                                    const Eigen::VectorXd& weights, const ScaleBounds& bounds,
                                    bool estimate_scale, Sim3* target_from_source);

struct PointToPlaneSolveOptions {
  // Most Gauss-Newton steps. Default 10 (SICP re-pairs after each solve; a few steps suffice).
  int max_steps = 10;
  // Stop when the step's size |(omega, sigma, tau / l)| is below this, l being the RMS distance
  // of the moved source points from their weighted centroid (so the test is unit-free).
  // Default 1e-10.
  double step_tolerance = 1e-10;
  // Estimate the scale (false: fixed at its initial value). Default true.
  bool estimate_scale = true;
  // Scale bounds. Default unbounded.
  ScaleBounds bounds;
  // Keep the plane {x : plane_normal . (x - plane_point) = 0} of the target frame where the
  // initial pose puts it: every step rotates about plane_normal only, translates within the
  // plane and scales about a point of it (4 unknowns; 3 without scale), so a plane the moved
  // source points are symmetric about stays their plane (align.h's mirror step). Default false.
  bool keep_plane = false;
  Eigen::Vector3d plane_normal = Eigen::Vector3d::UnitX();  // Unit.
  Eigen::Vector3d plane_point = Eigen::Vector3d::Zero();

  void Check() const;
};

// Weighted point-to-plane similarity by damped Gauss-Newton from *target_from_source (the
// initial pose, updated in place). `target_normals` is #N by 3, unit. Returns false when the
// normal equations are degenerate (zero weight, a single point) or a step is not finite; the pose
// is then left at its last good value.
bool EstimateSimilarityPointToPlane(const Points& source, const Points& target,
                                    const Points& target_normals, const Eigen::VectorXd& weights,
                                    const PointToPlaneSolveOptions& options,
                                    Sim3* target_from_source);

struct StretchSolveOptions {
  // Most Gauss-Newton steps, >= 1. Default 10.
  int max_steps = 10;
  // Stop when the step's size (as PointToPlaneSolveOptions') is below this, > 0. Default 1e-10.
  double step_tolerance = 1e-10;
  // Bounds of every stretch (target units per source unit). Default unbounded.
  ScaleBounds bounds;
  // The largest stretch is at most this times the smallest, >= 1 (1: a similarity). Default
  // 1.5: faces differ from a template's proportions by ~10-15 % per axis (width, height, depth;
  // bench-align's whole heads fitted 0.89-1.09 of their scale), so 1.5 only stops a runaway
  // stretch along an axis the pairs hardly see.
  double max_stretch_ratio = 1.5;

  void Check() const;
};

// Weighted point-to-plane stretched similarity by damped Gauss-Newton from *target_from_source
// (updated in place; its axes stay). Returns false as EstimateSimilarityPointToPlane does.
bool EstimateStretchedSimilarityPointToPlane(const Points& source, const Points& target,
                                             const Points& target_normals,
                                             const Eigen::VectorXd& weights,
                                             const StretchSolveOptions& options,
                                             StretchedSimilarity* target_from_source);

// The least-squares similarity over the rows of `points` (source frame, unit weights) of the map
// `stretched`: argmin_{s,R,t} sum_i |s R p_i + t - stretched(p_i)|^2, the similarity that a
// stretched pose means for these points. Returns false when the points are degenerate.
bool NearestSimilarity(const StretchedSimilarity& stretched, const Points& points,
                       Sim3* similarity);

// 0.5 * sum_i w_i |s R a_i + t - b_i|^2 (target units squared).
double PointToPointCost(const Points& source, const Points& target, const Eigen::VectorXd& weights,
                        const Sim3& target_from_source);

// 0.5 * sum_i w_i (n_i . (s R a_i + t - b_i))^2 (target units squared).
double PointToPlaneCost(const Points& source, const Points& target, const Points& target_normals,
                        const Eigen::VectorXd& weights, const Sim3& target_from_source);

// 0.5 * sum_i w_i (n_i . (R A diag(m) A^T a_i + t - b_i))^2 (target units squared).
double StretchedPointToPlaneCost(const Points& source, const Points& target,
                                 const Points& target_normals, const Eigen::VectorXd& weights,
                                 const StretchedSimilarity& target_from_source);

}  // namespace facefit
