#include "facefit/pipeline/verdict.h"

#include <cmath>
#include <cstdio>
#include <limits>

#include "facefit/geometry/graph_distance.h"
#include "facefit/mesh/topology.h"
#include "facefit/pipeline/mirror_plane.h"
#include "facefit/util/errors.h"
#include "solvers/closed_form/umeyama.h"

namespace facefit {
namespace {

std::string Format(const char* format, double a, double b) {
  char text[256];
  std::snprintf(text, sizeof(text), format, a, b);
  return text;
}

}  // namespace

void VerdictOptions::Check() const {
  const std::string where = "VerdictOptions.";
  for (const auto& [name, value] : {std::pair<const char*, double>{"min_accepted_fraction", min_accepted_fraction},
                                    {"min_core_coverage", min_core_coverage}}) {
    if (!(value >= 0.0 && value <= 1.0)) ThrowExpected(where + name, "a value in [0, 1]", std::to_string(value));
  }
  for (const auto& [name, value] : {std::pair<const char*, double>{"max_rms", max_rms},
                                    {"max_asymmetry", max_asymmetry},
                                    {"max_pose_drift", max_pose_drift},
                                    {"max_deformation", max_deformation}}) {
    if (!(value >= 0.0 && std::isfinite(value))) {
      ThrowExpected(where + name, "a finite fraction of the template size >= 0", std::to_string(value));
    }
  }
  if (!(core_fraction > 0.0 && core_fraction < 1.0)) {
    ThrowExpected(where + "core_fraction", "a value in (0, 1)", std::to_string(core_fraction));
  }
}

VerdictTemplate MakeVerdictTemplate(const Mesh& template_mesh, const VerdictOptions& options,
                                    const MirrorPlaneResult* template_plane) {
  options.Check();
  const int n = template_mesh.num_vertices();
  VerdictTemplate judged;
  judged.core.assign(n, true);
  const std::vector<std::vector<int>> loops = BoundaryLoops(template_mesh.triangles, n);
  if (!loops.empty()) {
    const std::vector<double> distance =
        EdgePathDistances(template_mesh.positions, template_mesh.triangles, loops.front());
    double largest = 0.0;
    for (const double d : distance) {
      if (std::isfinite(d)) largest = std::max(largest, d);
    }
    // Vertices on the eye and mouth openings pair with the scan's own openings, which the fit
    // rejects: they are not what coverage measures.
    const std::vector<bool> boundary = BoundaryVertexFlags(template_mesh.triangles, n);
    for (int i = 0; i < n; ++i) {
      judged.core[i] = !boundary[i] && distance[i] >= options.core_fraction * largest;
    }
  }
  const SurfaceIndex surface(template_mesh);
  const MirrorPlaneResult plane = template_plane != nullptr && template_plane->usable
                                      ? *template_plane
                                      : TemplateMirrorPlane(template_mesh, surface, 2000);
  if (plane.usable && plane.accepted_fraction >= 0.5) {
    const Eigen::RowVector3d centroid = template_mesh.positions.colwise().mean();
    const double radius =
        std::sqrt((template_mesh.positions.rowwise() - centroid).rowwise().squaredNorm().mean());
    // A vertex's partner: the vertex nearest its reflection, if that is within 2 % of the
    // template's radius (an asymmetric part of the template has none).
    const double tolerance = 0.02 * radius;
    for (int i = 0; i < n; ++i) {
      const Eigen::Vector3d p = template_mesh.positions.row(i).transpose();
      if (plane.plane.normal.dot(p) - plane.plane.offset <= tolerance) continue;  // Left side only.
      double squared = 0.0;
      const int j = surface.NearestVertex(plane.plane.Reflect(p), &squared);
      if (std::sqrt(squared) <= tolerance) judged.mirror.push_back({i, j});
    }
  }
  return judged;
}

FitVerdict JudgeFit(const Mesh& template_mesh, const VerdictTemplate& judged,
                    const StretchedSimilarity& aligned, const FitResult& fit,
                    const std::string& alignment_warning, const VerdictOptions& options) {
  options.Check();
  const int n = template_mesh.num_vertices();
  CHECK_EQ(fit.fitted.num_vertices(), n);
  CHECK_EQ(static_cast<int>(judged.core.size()), n);
  const double h = fit.template_size;
  FitVerdict verdict;
  verdict.accepted_fraction = fit.accepted_fraction;
  verdict.rms = fit.rms / h;
  std::vector<bool> accepted(n);
  Eigen::VectorXd weights(n);
  int core = 0, core_accepted = 0;
  for (int i = 0; i < n; ++i) {
    accepted[i] = fit.status[i] == PairStatus::kAccepted;
    weights(i) = accepted[i] ? 1.0 : 0.0;
    if (judged.core[i]) {
      ++core;
      core_accepted += accepted[i];
    }
  }
  verdict.core_coverage = core > 0 ? static_cast<double>(core_accepted) / core : 0.0;
  double left = 0.0, right = 0.0;
  int mirrored = 0;
  for (const auto& [l, r] : judged.mirror) {
    if (!accepted[l] || !accepted[r] || !judged.core[l]) continue;
    left += fit.distance(l);
    right += fit.distance(r);
    ++mirrored;
  }
  verdict.asymmetry = mirrored > 0 ? std::abs(left - right) / (mirrored * h) : 0.0;
  // The alignment's similarity over the same accepted vertices: a stretched pose means a
  // different similarity for another part of the face.
  Sim3 aligned_pose, fit_pose;
  if (EstimateSimilarityPointToPoint(template_mesh.positions,
                                     aligned.Apply(template_mesh.positions), weights, ScaleBounds(),
                                     /*estimate_scale=*/true, &aligned_pose) &&
      EstimateSimilarityPointToPoint(template_mesh.positions, fit.fitted.positions, weights,
                                     ScaleBounds(), /*estimate_scale=*/true, &fit_pose)) {
    const Points at_fit = fit_pose.Apply(template_mesh.positions);
    verdict.pose_drift =
        (at_fit - aligned_pose.Apply(template_mesh.positions)).rowwise().norm().mean() / h;
    verdict.deformation = (fit.fitted.positions - at_fit).rowwise().norm().mean() / h;
    verdict.drift_rotation_deg = RotationAngleDeg(fit_pose.rotation, aligned_pose.rotation);
    verdict.drift_scale = fit_pose.scale / aligned_pose.scale - 1.0;
  } else {
    verdict.pose_drift = verdict.deformation = std::numeric_limits<double>::infinity();
  }

  auto check = [&](bool failed, const std::string& reason) {
    if (failed) verdict.reasons.push_back(reason);
  };
  check(!(verdict.accepted_fraction >= options.min_accepted_fraction),
        Format("accepted fraction %.3f below %.3f: much of the template found no scan surface",
               verdict.accepted_fraction, options.min_accepted_fraction));
  check(!(verdict.rms <= options.max_rms),
        Format("RMS over accepted pairs %.4f h above %.4f h: the fit does not reach the scan",
               verdict.rms, options.max_rms));
  check(!(verdict.core_coverage >= options.min_core_coverage),
        Format("core coverage %.3f below %.3f: nose, eyes or mouth found no scan surface",
               verdict.core_coverage, options.min_core_coverage));
  check(!(verdict.asymmetry <= options.max_asymmetry),
        Format("left-right residual asymmetry %.4f h above %.4f h: the pose may be turned",
               verdict.asymmetry, options.max_asymmetry));
  check(!(verdict.pose_drift <= options.max_pose_drift),
        Format("pose drift %.4f h above %.4f h: the fit carried a similarity the alignment got "
               "wrong",
               verdict.pose_drift, options.max_pose_drift));
  check(!(verdict.deformation <= options.max_deformation),
        Format("deformation %.4f h above %.4f h: the scan is far from the template's shape (not a "
               "face, or not aligned)",
               verdict.deformation, options.max_deformation));
  if (!alignment_warning.empty()) verdict.reasons.push_back("alignment: " + alignment_warning);
  verdict.ok = verdict.reasons.empty();
  return verdict;
}

nlohmann::json VerdictToJson(const FitVerdict& verdict, const VerdictOptions& options) {
  return {{"status", verdict.ok ? "ok" : "suspect"},
          {"reasons", verdict.reasons},
          {"measures",
           {{"accepted_fraction", verdict.accepted_fraction},
            {"rms_over_h", verdict.rms},
            {"core_coverage", verdict.core_coverage},
            {"asymmetry_over_h", verdict.asymmetry},
            {"pose_drift_over_h", verdict.pose_drift},
            {"drift_rotation_deg", verdict.drift_rotation_deg},
            {"drift_scale", verdict.drift_scale},
            {"deformation_over_h", verdict.deformation}}},
          {"bounds",
           {{"min_accepted_fraction", options.min_accepted_fraction},
            {"max_rms_over_h", options.max_rms},
            {"min_core_coverage", options.min_core_coverage},
            {"max_asymmetry_over_h", options.max_asymmetry},
            {"max_pose_drift_over_h", options.max_pose_drift},
            {"max_deformation_over_h", options.max_deformation}}}};
}

}  // namespace facefit
