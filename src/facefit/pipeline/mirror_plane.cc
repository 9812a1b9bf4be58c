#include "facefit/pipeline/mirror_plane.h"

#include <Eigen/Eigenvalues>
#include <cmath>
#include <string>

#include "facefit/correspond/pairs.h"
#include "facefit/mesh/normals.h"
#include "facefit/util/errors.h"
#include "solvers/closed_form/umeyama.h"

namespace facefit {

Points MirrorPlane::Reflect(const Points& points) const {
  Points out = points * Linear();  // Linear() is symmetric.
  out.rowwise() += (2.0 * offset * normal).transpose();
  return out;
}

Points MirrorPlane::ReflectDirections(const Points& directions) const {
  return directions * Linear();
}

void MirrorPlaneOptions::Check() const {
  if (!(max_distance > 0.0 && std::isfinite(max_distance))) {
    ThrowExpected("MirrorPlaneOptions.max_distance", "a positive distance",
                  std::to_string(max_distance));
  }
  if (max_iterations < 1) {
    ThrowExpected("MirrorPlaneOptions.max_iterations", ">= 1", std::to_string(max_iterations));
  }
  if (!(tolerance >= 0.0)) {
    ThrowExpected("MirrorPlaneOptions.tolerance", ">= 0", std::to_string(tolerance));
  }
}

MirrorPlaneResult FitMirrorPlane(const SurfaceIndex& surface, const Points& points,
                                 const Points& normals, const MirrorPlane& start,
                                 const MirrorPlaneOptions& options) {
  options.Check();
  MirrorPlaneResult result;
  result.plane = start;
  PairOptions pair_options;
  pair_options.max_distance = options.max_distance;
  const int min_pairs = std::max(10, static_cast<int>(0.05 * points.rows()));
  for (int iteration = 0; iteration < options.max_iterations; ++iteration) {
    const MirrorPlane& plane = result.plane;
    const Points reflected = plane.Reflect(points);
    const Pairs pairs =
        FindPairs(reflected, plane.ReflectDirections(normals), {}, surface, pair_options);
    result.rms = pairs.AcceptedRms();
    result.accepted_fraction = points.rows() > 0 ? pairs.NumAccepted() / double(points.rows()) : 0;
    if (pairs.NumAccepted() < min_pairs) return result;
    Sim3 motion;
    PointToPlaneSolveOptions solve;
    solve.estimate_scale = false;
    if (!EstimateSimilarityPointToPlane(reflected, pairs.target, pairs.target_normal, pairs.weight,
                                        solve, &motion)) {
      return result;
    }
    result.usable = true;
    ++result.iterations;
    // motion o reflect: x -> A x + b. Its nearest reflection: the normal is the eigenvector of
    // A's symmetric part for the eigenvalue nearest -1; the plane halves x and its image.
    const Eigen::Matrix3d a = motion.rotation * plane.Linear();
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eigen(0.5 * (a + a.transpose()));
    Eigen::Vector3d normal = eigen.eigenvectors().col(0);
    if (normal.dot(plane.normal) < 0.0) normal = -normal;
    const Points moved = motion.Apply(reflected);
    const double offset = 0.5 * ((points + moved) * normal).mean();
    const double turn_deg =
        std::acos(std::clamp(normal.dot(plane.normal), -1.0, 1.0)) * 180.0 / M_PI;
    const double shift = std::abs(offset - plane.offset);
    result.plane.normal = normal;
    result.plane.offset = offset;
    if (turn_deg < options.tolerance && shift < options.tolerance * options.max_distance) break;
  }
  return result;
}

MirrorPlaneResult TemplateMirrorPlane(const Mesh& template_mesh, const SurfaceIndex& surface,
                                      int max_points) {
  const Points& all = template_mesh.positions;
  const Eigen::RowVector3d centroid = all.colwise().mean();
  const Points centred = all.rowwise() - centroid;
  const double radius = std::sqrt(centred.rowwise().squaredNorm().mean());
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> pca(centred.transpose() * centred);
  const Points all_normals = VertexNormals(all, template_mesh.triangles);
  const int n = template_mesh.num_vertices();
  const int stride = max_points > 0 ? std::max(1, (n + max_points - 1) / max_points) : 1;
  Points p((n + stride - 1) / stride, 3), normals(p.rows(), 3);
  for (int k = 0; k < p.rows(); ++k) {
    p.row(k) = all.row(k * stride);
    normals.row(k) = all_normals.row(k * stride);
  }
  MirrorPlaneOptions options;
  options.max_distance = 0.05 * radius;
  MirrorPlaneResult best;
  for (int axis = 0; axis < 3; ++axis) {
    MirrorPlane start;
    start.normal = pca.eigenvectors().col(axis);
    start.offset = start.normal.dot(centroid.transpose());
    const MirrorPlaneResult candidate = FitMirrorPlane(surface, p, normals, start, options);
    // More of the template mapped onto itself, then closer.
    if (!best.usable || candidate.accepted_fraction > best.accepted_fraction + 0.05 ||
        (candidate.accepted_fraction > best.accepted_fraction - 0.05 && candidate.rms < best.rms)) {
      if (candidate.usable) best = candidate;
    }
  }
  return best;
}

}  // namespace facefit
