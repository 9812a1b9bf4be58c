#include "solvers/closed_form/umeyama.h"

#include <glog/logging.h>

#include <Eigen/Cholesky>
#include <Eigen/Geometry>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <string>

#include "facefit/util/errors.h"

namespace facefit {
namespace {

void CheckSizes(const Points& source, const Points& target, const Eigen::VectorXd& weights) {
  CHECK_EQ(source.rows(), target.rows());
  CHECK_EQ(source.rows(), weights.size());
}

double ClampScale(double scale, const ScaleBounds& bounds) {
  return std::clamp(scale, bounds.min_scale, bounds.max_scale);
}

// 0.5 * sum_i w_i (n_i . (pose(a_i) - b_i))^2 for a Sim3 or a StretchedSimilarity.
template <typename Pose>
double AlongNormalsCost(const Points& source, const Points& target, const Points& target_normals,
                        const Eigen::VectorXd& weights, const Pose& target_from_source) {
  CheckSizes(source, target, weights);
  CHECK_EQ(target_normals.rows(), target.rows());
  const Points residual = target_from_source.Apply(source) - target;
  const Eigen::VectorXd along = (residual.array() * target_normals.array()).rowwise().sum();
  return 0.5 * (along.array().square() * weights.array()).sum();
}

// The Gauss-Newton fields both point-to-plane solvers' options share; `where` names the struct.
void CheckGaussNewtonOptions(const std::string& where, int max_steps, double step_tolerance,
                             const ScaleBounds& bounds) {
  if (max_steps < 1) ThrowExpected(where + ".max_steps", ">= 1", std::to_string(max_steps));
  if (!(step_tolerance > 0.0)) {
    ThrowExpected(where + ".step_tolerance", "> 0", std::to_string(step_tolerance));
  }
  if (!(bounds.min_scale >= 0.0) || !(bounds.max_scale >= bounds.min_scale) ||
      !(bounds.max_scale > 0.0)) {
    ThrowExpected(where + ".bounds", "0 <= min_scale <= max_scale, max_scale > 0",
                  std::to_string(bounds.min_scale) + "," + std::to_string(bounds.max_scale));
  }
}

// *centred = `points` about `pivot`; returns their RMS distance from it under `weights` (summing to
// `total`), the length that makes a Gauss-Newton step's unknowns and residuals unit-free.
double CentredAbout(const Points& points, const Eigen::Vector3d& pivot,
                    const Eigen::VectorXd& weights, double total, Points* centred) {
  *centred = points.rowwise() - pivot.transpose();
  return std::sqrt((centred->rowwise().squaredNorm().transpose() * weights)(0) / total);
}

// The rotation by the angle-axis vector `omega`.
Eigen::Matrix3d RotationOf(const Eigen::Vector3d& omega) {
  const double angle = omega.norm();
  return angle > 0.0 ? Eigen::AngleAxisd(angle, omega / angle).toRotationMatrix()
                     : Eigen::Matrix3d::Identity();
}

// How one damped Gauss-Newton step of the point-to-plane solvers ended.
enum class StepOutcome { kImproved, kConverged, kStuck, kFailed };

// Solves (normal + lambda mean(diag(normal)) I) y = rhs with lambda raised tenfold until the pose
// `candidate(basis y)` lowers *cost (then *pose and *cost take it and lambda falls tenfold):
// kImproved; a step |basis y| below `step_tolerance`: kConverged; no damping in 30 lowers the
// cost (a minimum to working precision): kStuck; a singular or non-finite solve: kFailed.
template <typename Pose, typename Candidate, typename Cost>
StepOutcome DampedStep(const Eigen::MatrixXd& normal, const Eigen::VectorXd& rhs,
                       const Eigen::MatrixXd& basis, double step_tolerance,
                       const Candidate& candidate, const Cost& cost_of, double* lambda, Pose* pose,
                       double* cost) {
  const double mean_diagonal = normal.diagonal().mean();
  if (!(mean_diagonal > 0.0)) return StepOutcome::kFailed;
  for (int attempt = 0; attempt < 30; ++attempt) {
    Eigen::MatrixXd damped = normal;
    damped.diagonal().array() += *lambda * mean_diagonal;
    const Eigen::LDLT<Eigen::MatrixXd> ldlt(damped);
    const Eigen::VectorXd x = basis * ldlt.solve(rhs);
    if (ldlt.info() != Eigen::Success || !x.allFinite()) return StepOutcome::kFailed;
    if (x.norm() < step_tolerance) return StepOutcome::kConverged;
    const Pose next = candidate(x);
    const double next_cost = cost_of(next);
    if (next_cost <= *cost) {
      *pose = next;
      *cost = next_cost;
      *lambda = std::max(*lambda / 10.0, 1e-12);
      return StepOutcome::kImproved;
    }
    *lambda *= 10.0;
  }
  return StepOutcome::kStuck;
}

}  // namespace

bool EstimateSimilarityPointToPoint(const Points& source, const Points& target,
                                    const Eigen::VectorXd& weights, const ScaleBounds& bounds,
                                    bool estimate_scale, Sim3* target_from_source) {
  CheckSizes(source, target, weights);
  CHECK(target_from_source != nullptr);
  const double total = weights.sum();
  if (!(total > 0.0)) return false;
  const Eigen::Vector3d mu_a = (source.transpose() * weights) / total;
  const Eigen::Vector3d mu_b = (target.transpose() * weights) / total;
  Points a = source;
  a.rowwise() -= mu_a.transpose();
  Points b = target;
  b.rowwise() -= mu_b.transpose();
  const double sigma_a2 = (a.rowwise().squaredNorm().transpose() * weights)(0) / total;
  if (!(sigma_a2 > 0.0)) return false;
  const Eigen::Matrix3d sigma = (b.transpose() * weights.asDiagonal() * a) / total;

  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(sigma, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Eigen::Vector3d d = svd.singularValues();
  // Collinear (or coincident) pairs: rank(Sigma) < 2 leaves a rotation about their line free.
  if (!(d(1) > 1e-12 * d(0))) return false;
  Eigen::Vector3d s_diag(1.0, 1.0, 1.0);
  if (svd.matrixU().determinant() * svd.matrixV().determinant() < 0.0) s_diag(2) = -1.0;
  const Eigen::Matrix3d rotation = svd.matrixU() * s_diag.asDiagonal() * svd.matrixV().transpose();
  const double scale =
      estimate_scale ? ClampScale(d.dot(s_diag) / sigma_a2, bounds) : 1.0;
  if (!(scale > 0.0) || !std::isfinite(scale)) return false;
  target_from_source->scale = scale;
  target_from_source->rotation = rotation;
  target_from_source->translation = mu_b - scale * rotation * mu_a;
  return true;
}

void PointToPlaneSolveOptions::Check() const {
  CheckGaussNewtonOptions("PointToPlaneSolveOptions", max_steps, step_tolerance, bounds);
}

bool EstimateSimilarityPointToPlane(const Points& source, const Points& target,
                                    const Points& target_normals, const Eigen::VectorXd& weights,
                                    const PointToPlaneSolveOptions& options,
                                    Sim3* target_from_source) {
  CheckSizes(source, target, weights);
  CHECK_EQ(target_normals.rows(), target.rows());
  CHECK(target_from_source != nullptr);
  options.Check();
  const double total = weights.sum();
  if (!(total > 0.0)) return false;

  Sim3 pose = *target_from_source;
  double cost = PointToPlaneCost(source, target, target_normals, weights, pose);
  double lambda = 1e-9;  // Relative to the mean diagonal of the normal matrix.
  const int num_unknowns = options.estimate_scale ? 7 : 6;
  // The step lives in span(basis): all of (omega, tau / length, sigma), or with keep_plane the
  // rotations about the normal, translations within the plane and the scale.
  Eigen::MatrixXd basis = Eigen::MatrixXd::Identity(7, num_unknowns);
  if (options.keep_plane) {
    const Eigen::Vector3d n = options.plane_normal.normalized();
    const Eigen::Vector3d u = n.unitOrthogonal(), v = n.cross(u);
    basis = Eigen::MatrixXd::Zero(7, options.estimate_scale ? 4 : 3);
    basis.block<3, 1>(0, 0) = n;
    basis.block<3, 1>(3, 1) = u;
    basis.block<3, 1>(3, 2) = v;
    if (options.estimate_scale) basis(6, 3) = 1.0;
  }
  for (int step = 0; step < options.max_steps; ++step) {
    const Points moved = pose.Apply(source);
    Eigen::Vector3d m = (moved.transpose() * weights) / total;
    if (options.keep_plane) {
      // Rotate and scale about a point of the plane, which both keep.
      const Eigen::Vector3d n = options.plane_normal.normalized();
      m -= n.dot(m - options.plane_point) * n;
    }
    Points centred;
    const double length = CentredAbout(moved, m, weights, total, &centred);
    if (!(length > 0.0)) return false;

    // Unknowns (omega, tau / length[, sigma]), all unit-free; residuals divided by length.
    Eigen::Matrix<double, 7, 7> normal = Eigen::Matrix<double, 7, 7>::Zero();
    Eigen::Matrix<double, 7, 1> rhs = Eigen::Matrix<double, 7, 1>::Zero();
    for (int i = 0; i < source.rows(); ++i) {
      if (weights(i) == 0.0) continue;
      const Eigen::Vector3d n = target_normals.row(i).transpose();
      const Eigen::Vector3d d = centred.row(i).transpose() / length;
      const double r = n.dot(moved.row(i).transpose() - target.row(i).transpose()) / length;
      Eigen::Matrix<double, 7, 1> j;
      j << d.cross(n), n, n.dot(d);
      normal.noalias() += weights(i) * j * j.transpose();
      rhs.noalias() -= weights(i) * r * j;
    }
    const auto candidate = [&](const Eigen::VectorXd& x) {
      const Eigen::Vector3d omega = x.head<3>();
      const Eigen::Vector3d tau = x.segment<3>(3) * length;
      const double sigma = options.estimate_scale ? x(6) : 0.0;
      const Eigen::Matrix3d delta_rotation = RotationOf(omega);
      const double new_scale = ClampScale(pose.scale * std::exp(sigma), options.bounds);
      const double delta_scale = new_scale / pose.scale;
      // next = (m + tau) + delta_scale * delta_rotation * (pose(a) - m).
      Sim3 next;
      next.scale = new_scale;
      next.rotation = delta_rotation * pose.rotation;
      next.translation = delta_scale * delta_rotation * (pose.translation - m) + m + tau;
      return next;
    };
    const auto cost_of = [&](const Sim3& candidate_pose) {
      return PointToPlaneCost(source, target, target_normals, weights, candidate_pose);
    };
    const StepOutcome outcome =
        DampedStep(basis.transpose() * normal * basis, basis.transpose() * rhs, basis,
                   options.step_tolerance, candidate, cost_of, &lambda, &pose, &cost);
    if (outcome == StepOutcome::kFailed) return false;
    if (outcome != StepOutcome::kImproved) break;
  }
  *target_from_source = pose;
  return true;
}

double PointToPointCost(const Points& source, const Points& target, const Eigen::VectorXd& weights,
                        const Sim3& target_from_source) {
  CheckSizes(source, target, weights);
  const Points residual = target_from_source.Apply(source) - target;
  return 0.5 * (residual.rowwise().squaredNorm().transpose() * weights)(0);
}

double PointToPlaneCost(const Points& source, const Points& target, const Points& target_normals,
                        const Eigen::VectorXd& weights, const Sim3& target_from_source) {
  return AlongNormalsCost(source, target, target_normals, weights, target_from_source);
}

void StretchSolveOptions::Check() const {
  CheckGaussNewtonOptions("StretchSolveOptions", max_steps, step_tolerance, bounds);
  if (!(max_stretch_ratio >= 1.0) || !std::isfinite(max_stretch_ratio)) {
    ThrowExpected("StretchSolveOptions.max_stretch_ratio", "a finite number >= 1",
                  std::to_string(max_stretch_ratio));
  }
}

double StretchedPointToPlaneCost(const Points& source, const Points& target,
                                 const Points& target_normals, const Eigen::VectorXd& weights,
                                 const StretchedSimilarity& target_from_source) {
  return AlongNormalsCost(source, target, target_normals, weights, target_from_source);
}

bool EstimateStretchedSimilarityPointToPlane(const Points& source, const Points& target,
                                             const Points& target_normals,
                                             const Eigen::VectorXd& weights,
                                             const StretchSolveOptions& options,
                                             StretchedSimilarity* target_from_source) {
  CheckSizes(source, target, weights);
  CHECK_EQ(target_normals.rows(), target.rows());
  CHECK(target_from_source != nullptr);
  options.Check();
  const double total = weights.sum();
  if (!(total > 0.0)) return false;

  StretchedSimilarity pose = *target_from_source;
  const Eigen::Matrix3d& axes = pose.axes;
  // Source coordinates along the axes, about their weighted centroid (the stretches' pivot).
  const Eigen::Vector3d mu_a = (source.transpose() * weights) / total;
  const Points along_axes = (source.rowwise() - mu_a.transpose()) * axes;
  // The ratio bound about the log-midpoint of the extremes (so the projection is exact), then
  // the bounds (which can only narrow the spread).
  const auto clamp_stretch = [&options](Eigen::Vector3d stretch) {
    const double half_range = 0.5 * std::log(options.max_stretch_ratio);
    const Eigen::Array3d log_stretch = stretch.array().log();
    const double middle = 0.5 * (log_stretch.maxCoeff() + log_stretch.minCoeff());
    for (int k = 0; k < 3; ++k) {
      const double bounded =
          std::exp(std::clamp(log_stretch(k), middle - half_range, middle + half_range));
      stretch(k) = ClampScale(bounded, options.bounds);
    }
    return stretch;
  };
  double cost = StretchedPointToPlaneCost(source, target, target_normals, weights, pose);
  double lambda = 1e-9;  // Relative to the mean diagonal of the normal matrix.
  for (int step = 0; step < options.max_steps; ++step) {
    const Points moved = pose.Apply(source);
    const Eigen::Vector3d m = (moved.transpose() * weights) / total;
    Points centred;
    const double length = CentredAbout(moved, m, weights, total, &centred);
    if (!(length > 0.0)) return false;
    // Moved directions of the axes, each times its stretch: d x / d sigma_k per unit of
    // (A^T (a - mu_a))_k.
    const Eigen::Matrix3d stretched_axes = pose.rotation * axes * pose.stretch.asDiagonal();

    // Unknowns (omega, tau / length, sigma), unit-free; residuals divided by length.
    Eigen::Matrix<double, 9, 9> normal = Eigen::Matrix<double, 9, 9>::Zero();
    Eigen::Matrix<double, 9, 1> rhs = Eigen::Matrix<double, 9, 1>::Zero();
    for (int i = 0; i < source.rows(); ++i) {
      if (weights(i) == 0.0) continue;
      const Eigen::Vector3d n = target_normals.row(i).transpose();
      const Eigen::Vector3d d = centred.row(i).transpose() / length;
      const double r = n.dot(moved.row(i).transpose() - target.row(i).transpose()) / length;
      const Eigen::Vector3d u = along_axes.row(i).transpose() / length;
      Eigen::Matrix<double, 9, 1> j;
      j << d.cross(n), n, (stretched_axes.transpose() * n).cwiseProduct(u);
      normal.noalias() += weights(i) * j * j.transpose();
      rhs.noalias() -= weights(i) * r * j;
    }
    const auto candidate = [&](const Eigen::VectorXd& x) {
      const Eigen::Vector3d omega = x.head<3>();
      const Eigen::Vector3d tau = x.segment<3>(3) * length;
      const Eigen::Matrix3d delta_rotation = RotationOf(omega);
      StretchedSimilarity next = pose;
      next.stretch = clamp_stretch(pose.stretch.cwiseProduct(x.tail<3>().array().exp().matrix()));
      // Stretch about mu_a (whose image stays), then turn about m and shift by tau:
      //   x' = dR (L' (a - mu_a) + L mu_a + t - m) + m + tau.
      next.rotation = delta_rotation * pose.rotation;
      const Eigen::Matrix3d new_linear =
          pose.rotation * axes * next.stretch.asDiagonal() * axes.transpose();
      next.translation =
          delta_rotation * (pose.Linear() * mu_a - new_linear * mu_a + pose.translation - m) + m +
          tau;
      return next;
    };
    const auto cost_of = [&](const StretchedSimilarity& candidate_pose) {
      return StretchedPointToPlaneCost(source, target, target_normals, weights, candidate_pose);
    };
    const StepOutcome outcome =
        DampedStep(normal, rhs, Eigen::MatrixXd::Identity(9, 9), options.step_tolerance, candidate,
                   cost_of, &lambda, &pose, &cost);
    if (outcome == StepOutcome::kFailed) return false;
    if (outcome != StepOutcome::kImproved) break;
  }
  *target_from_source = pose;
  return true;
}

bool NearestSimilarity(const StretchedSimilarity& stretched, const Points& points,
                       Sim3* similarity) {
  return EstimateSimilarityPointToPoint(points, stretched.Apply(points),
                                        Eigen::VectorXd::Ones(points.rows()), ScaleBounds(),
                                        /*estimate_scale=*/true, similarity);
}

}  // namespace facefit
