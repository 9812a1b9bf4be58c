#include "solvers/closed_form/umeyama.h"

#include <glog/logging.h>

#include <Eigen/Cholesky>
#include <Eigen/Geometry>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>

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
  if (max_steps < 1) ThrowExpected("PointToPlaneSolveOptions.max_steps", ">= 1", std::to_string(max_steps));
  if (!(step_tolerance > 0.0)) {
    ThrowExpected("PointToPlaneSolveOptions.step_tolerance", "> 0", std::to_string(step_tolerance));
  }
  if (!(bounds.min_scale >= 0.0) || !(bounds.max_scale >= bounds.min_scale) ||
      !(bounds.max_scale > 0.0)) {
    ThrowExpected("PointToPlaneSolveOptions.bounds", "0 <= min_scale <= max_scale, max_scale > 0",
                  std::to_string(bounds.min_scale) + "," + std::to_string(bounds.max_scale));
  }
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
    Points centred = moved;
    centred.rowwise() -= m.transpose();
    const double length =
        std::sqrt((centred.rowwise().squaredNorm().transpose() * weights)(0) / total);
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
    const Eigen::MatrixXd reduced = basis.transpose() * normal * basis;
    const Eigen::VectorXd reduced_rhs = basis.transpose() * rhs;
    const double mean_diagonal = reduced.diagonal().mean();
    if (!(mean_diagonal > 0.0)) return false;

    bool improved = false;
    for (int attempt = 0; attempt < 30 && !improved; ++attempt) {
      Eigen::MatrixXd damped = reduced;
      damped.diagonal().array() += lambda * mean_diagonal;
      const Eigen::LDLT<Eigen::MatrixXd> ldlt(damped);
      const Eigen::VectorXd x = basis * ldlt.solve(reduced_rhs);
      if (ldlt.info() != Eigen::Success || !x.allFinite()) return false;
      if (x.norm() < options.step_tolerance) {
        *target_from_source = pose;
        return true;
      }
      const Eigen::Vector3d omega = x.head<3>();
      const Eigen::Vector3d tau = x.segment<3>(3) * length;
      const double sigma = options.estimate_scale ? x(6) : 0.0;
      const double angle = omega.norm();
      const Eigen::Matrix3d delta_rotation =
          angle > 0.0 ? Eigen::AngleAxisd(angle, omega / angle).toRotationMatrix()
                      : Eigen::Matrix3d::Identity();
      const double new_scale = ClampScale(pose.scale * std::exp(sigma), options.bounds);
      const double delta_scale = new_scale / pose.scale;
      // candidate = (m + tau) + delta_scale * delta_rotation * (pose(a) - m).
      Sim3 candidate;
      candidate.scale = new_scale;
      candidate.rotation = delta_rotation * pose.rotation;
      candidate.translation = delta_scale * delta_rotation * (pose.translation - m) + m + tau;
      const double candidate_cost =
          PointToPlaneCost(source, target, target_normals, weights, candidate);
      if (candidate_cost <= cost) {
        pose = candidate;
        cost = candidate_cost;
        lambda = std::max(lambda / 10.0, 1e-12);
        improved = true;
      } else {
        lambda *= 10.0;
      }
    }
    // No damping lowers the cost: we sit at a minimum to working precision.
    if (!improved) break;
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
  CheckSizes(source, target, weights);
  CHECK_EQ(target_normals.rows(), target.rows());
  const Points residual = target_from_source.Apply(source) - target;
  const Eigen::VectorXd along = (residual.array() * target_normals.array()).rowwise().sum();
  return 0.5 * (along.array().square() * weights.array()).sum();
}

}  // namespace facefit
