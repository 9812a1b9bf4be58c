// Align: a start (eq. 3, or the global search of align_search.cc) followed by SICP iterations on
// the exact scan surface. See align.h for the stages.
#include "facefit/pipeline/align.h"

#include <glog/logging.h>

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <memory>
#include <numeric>
#include <random>
#include <sstream>
#include <unordered_set>

#include "facefit/correspond/pairs.h"
#include "facefit/geometry/closest_point.h"
#include "facefit/mesh/normals.h"
#include "facefit/pipeline/align_search.h"
#include "facefit/pipeline/mirror_plane.h"
#include "facefit/util/errors.h"
#include "facefit/util/stopwatch.h"
#include "solvers/ceres/loss_registry.h"
#include "solvers/ceres/sicp_problem.h"
#include "solvers/closed_form/umeyama.h"

namespace facefit {
namespace {

std::string Str(double value) {
  std::ostringstream out;
  out << value;
  return out.str();
}

// A uniformly random subset of [0, n) of size min(count, n) (all when count == 0), sorted.
std::vector<int> RandomSubset(int n, int count, std::uint64_t seed) {
  std::vector<int> all(n);
  std::iota(all.begin(), all.end(), 0);
  if (count == 0 || count >= n) return all;
  std::mt19937_64 rng(seed);
  for (int i = 0; i < count; ++i) {
    const int j = i + static_cast<int>(rng() % static_cast<std::uint64_t>(n - i));
    std::swap(all[i], all[j]);
  }
  all.resize(count);
  std::sort(all.begin(), all.end());
  return all;
}

Points Rows(const Points& points, const std::vector<int>& indices) {
  Points out(static_cast<int>(indices.size()), 3);
  for (size_t k = 0; k < indices.size(); ++k) out.row(k) = points.row(indices[k]);
  return out;
}

// The similarity of a stretched one with equal stretches (any axes).
Sim3 SimilarityOf(const StretchedSimilarity& pose) {
  Sim3 similarity;
  similarity.scale = pose.stretch(0);
  similarity.rotation = pose.rotation;
  similarity.translation = pose.translation;
  return similarity;
}

// The triangles of `scan` with a vertex near the points `near` (#N by 3): in a cell of edge
// `cell`, or one of the 26 around it, that holds one of them, so every scan vertex within `cell`
// of them is kept (and none farther than 2 sqrt(3) cells). Vertices are renumbered (order kept)
// and carry their rows of `normals` (#V by 3).
Mesh CropScan(const Mesh& scan, const Points& normals, const Points& near, double cell) {
  auto key = [cell](const Eigen::RowVector3d& p, int dx, int dy, int dz) {
    const Eigen::Array3d c = (p / cell).array().floor().max(-1e6).min(1e6);
    constexpr std::int64_t kOffset = 1 << 20;
    return (static_cast<std::uint64_t>(static_cast<std::int64_t>(c(0)) + dx + kOffset) << 42) |
           (static_cast<std::uint64_t>(static_cast<std::int64_t>(c(1)) + dy + kOffset) << 21) |
           static_cast<std::uint64_t>(static_cast<std::int64_t>(c(2)) + dz + kOffset);
  };
  std::unordered_set<std::uint64_t> own;
  for (int i = 0; i < near.rows(); ++i) own.insert(key(near.row(i), 0, 0, 0));
  std::unordered_set<std::uint64_t> occupied;
  occupied.reserve(own.size() * 27);
  for (int i = 0; i < near.rows(); ++i) {
    const std::uint64_t centre = key(near.row(i), 0, 0, 0);
    if (own.erase(centre) == 0) continue;  // This cell's block is already in.
    for (int dx = -1; dx <= 1; ++dx) {
      for (int dy = -1; dy <= 1; ++dy) {
        for (int dz = -1; dz <= 1; ++dz) occupied.insert(key(near.row(i), dx, dy, dz));
      }
    }
  }
  std::vector<bool> kept_vertex(scan.num_vertices());
  for (int i = 0; i < scan.num_vertices(); ++i) {
    kept_vertex[i] = occupied.count(key(scan.positions.row(i), 0, 0, 0)) > 0;
  }
  std::vector<int> kept_triangles;
  std::vector<int> new_from_old(scan.num_vertices(), -1);
  for (int f = 0; f < scan.num_triangles(); ++f) {
    const auto t = scan.triangles.row(f);
    if (kept_vertex[t(0)] || kept_vertex[t(1)] || kept_vertex[t(2)]) {
      kept_triangles.push_back(f);
      for (int k = 0; k < 3; ++k) new_from_old[t(k)] = 0;
    }
  }
  Mesh crop;
  int count = 0;
  for (int& index : new_from_old) {
    if (index == 0) index = count++;
  }
  crop.positions.resize(count, 3);
  crop.normals.resize(count, 3);
  for (int i = 0; i < scan.num_vertices(); ++i) {
    if (new_from_old[i] < 0) continue;
    crop.positions.row(new_from_old[i]) = scan.positions.row(i);
    crop.normals.row(new_from_old[i]) = normals.row(i);
  }
  crop.triangles.resize(static_cast<int>(kept_triangles.size()), 3);
  for (size_t k = 0; k < kept_triangles.size(); ++k) {
    for (int c = 0; c < 3; ++c) {
      crop.triangles(k, c) = new_from_old[scan.triangles(kept_triangles[k], c)];
    }
  }
  return crop;
}

// The pairs of one SICP iteration, both directions stacked: residual i is
// s R source_i + t - target_i (or its component along normal_i).
struct PairSet {
  Points source;        // Template frame.
  Points target;        // Scan frame.
  Points normal;        // Scan frame, unit.
  Eigen::VectorXd weight;
  int accepted = 0;
  double rms = 0.0;     // Over accepted pairs, scan units.
};

struct Scene {
  const AlignTemplate& tmpl;
  const SurfaceIndex& scan;
  const SurfaceIndex* template_surface;  // For symmetric pairs; may be null.
  const ScanCloud& cloud;
  // Every cloud point, in a fixed random order (ascending rank).
  const std::vector<int>& cloud_by_rank;
};

// Pairs at `pose`: sampled template vertices to the scan surface, and (symmetric) scan cloud
// points around the template to the template surface.
PairSet FindAlignPairs(const Scene& scene, const std::vector<int>& template_sample,
                       const StretchedSimilarity& pose, const SicpOptions& options) {
  const double scale = pose.MeanScale();
  const double h = scale * scene.tmpl.radius;
  PairOptions pair_options;
  pair_options.max_normal_angle_deg = options.reject_normal_angle_deg;
  pair_options.reject_scan_boundary = options.reject_boundary;
  pair_options.max_distance = options.reject_distance * h;
  pair_options.trim_fraction = options.trim_fraction;

  const Points source = Rows(scene.tmpl.positions, template_sample);
  const Points moved = pose.Apply(source);
  const Pairs forward =
      FindPairs(moved, pose.ApplyToNormals(Rows(scene.tmpl.normals, template_sample)), {},
                scene.scan, pair_options);

  Pairs backward;
  Points backward_targets, backward_normals;
  if (scene.template_surface != nullptr) {
    // In the template's frame the closest point is the same, as a similarity keeps closeness (a
    // stretch does not: stretch stages pair template to scan only).
    CHECK(pose.stretch.isConstant(pose.stretch(0))) << "scan-to-template pairs of a stretched pose";
    const Sim3 similarity = SimilarityOf(pose);
    // Scan points near the template: within 2.5 h of its centroid (its vertices reach ~2 h).
    const Eigen::Vector3d centre = similarity * scene.tmpl.centroid;
    // The same scan points from one iteration to the next (the first of the fixed random order
    // that fall near), so the RMS does not jitter with the sample and the tolerance test means
    // something. Walking that order stops after about #sample / (fraction near) points.
    const double radius_squared = 2.5 * h * 2.5 * h;
    std::vector<int> chosen;
    chosen.reserve(template_sample.size());
    for (const int i : scene.cloud_by_rank) {
      if (chosen.size() == template_sample.size()) break;
      if ((scene.cloud.positions().row(i).transpose() - centre).squaredNorm() < radius_squared) {
        chosen.push_back(i);
      }
    }
    std::sort(chosen.begin(), chosen.end());
    backward_targets = Rows(scene.cloud.positions(), chosen);
    backward_normals = Rows(scene.cloud.normals(), chosen);
    const Sim3 template_from_scan = similarity.Inverse();
    PairOptions back_options = pair_options;
    back_options.max_distance = pair_options.max_distance / scale;
    // Scan points beyond the face (neck, hair, shoulders) meet the template at its boundary;
    // those pairs are always rejected, whatever reject_boundary says.
    back_options.reject_scan_boundary = true;
    backward = FindPairs(template_from_scan.Apply(backward_targets),
                         template_from_scan.Rotate(backward_normals), {}, *scene.template_surface,
                         back_options);
  }

  const int nf = forward.size(), nb = backward.size();
  PairSet set;
  set.source.resize(nf + nb, 3);
  set.target.resize(nf + nb, 3);
  set.normal.resize(nf + nb, 3);
  set.weight.resize(nf + nb);
  double sum2 = 0.0;
  for (int i = 0; i < nf; ++i) {
    set.source.row(i) = source.row(i);
    set.target.row(i) = forward.target.row(i);
    set.normal.row(i) = forward.target_normal.row(i);
    set.weight(i) = forward.weight(i);
    if (forward.weight(i) > 0.0) sum2 += forward.distance(i) * forward.distance(i);
  }
  for (int j = 0; j < nb; ++j) {
    set.source.row(nf + j) = backward.target.row(j);  // Closest point on the template.
    set.target.row(nf + j) = backward_targets.row(j);
    set.normal.row(nf + j) = backward_normals.row(j);
    set.weight(nf + j) = backward.weight(j);
    const double d = backward.distance(j) * scale;
    if (backward.weight(j) > 0.0) sum2 += d * d;
  }
  set.accepted = forward.NumAccepted() + backward.NumAccepted();
  set.rms = set.accepted > 0 ? std::sqrt(sum2 / set.accepted) : 0.0;
  return set;
}

// `pose` turned (about the least angle) and shifted so that it maps the template's mirror plane
// onto the scan's.
Sim3 OntoPlane(const Sim3& pose, const MirrorPlane& template_plane, const MirrorPlane& scan_plane) {
  const Eigen::Vector3d normal = pose.rotation * template_plane.normal;
  const Eigen::Vector3d pivot = pose * (template_plane.offset * template_plane.normal);
  const Eigen::Matrix3d turn =
      Eigen::Quaterniond::FromTwoVectors(normal, scan_plane.normal).toRotationMatrix();
  Sim3 moved = pose;
  moved.rotation = turn * pose.rotation;
  moved.translation = turn * (pose.translation - pivot) + pivot +
                      (scan_plane.offset - scan_plane.normal.dot(pivot)) * scan_plane.normal;
  return moved;
}

// The scan's mirror plane around the template at `pose`: mirrored ICP (mirror_plane.h) over the
// scan points the template's sampled vertices pair with, started from the template's plane.
MirrorPlaneResult ScanMirrorPlane(const Scene& scene, const std::vector<int>& template_sample,
                                  const Sim3& pose, const MirrorPlane& template_plane,
                                  const SicpOptions& options) {
  const double h = pose.scale * scene.tmpl.radius;
  PairOptions pair_options;
  pair_options.max_normal_angle_deg = options.reject_normal_angle_deg;
  pair_options.max_distance = options.reject_distance * h;
  const Points source = pose.Apply(Rows(scene.tmpl.positions, template_sample));
  const Pairs pairs = FindPairs(source, pose.Rotate(Rows(scene.tmpl.normals, template_sample)), {},
                                scene.scan, pair_options);
  std::vector<int> accepted;
  for (int i = 0; i < pairs.size(); ++i) {
    if (pairs.weight(i) > 0.0) accepted.push_back(i);
  }
  MirrorPlane start;
  start.normal = pose.rotation * template_plane.normal;
  start.offset = start.normal.dot(pose * (template_plane.offset * template_plane.normal));
  MirrorPlaneOptions plane_options;
  plane_options.max_distance = 0.05 * h;
  return FitMirrorPlane(scene.scan, Rows(pairs.target, accepted),
                        Rows(pairs.target_normal, accepted), start, plane_options);
}

// The pairs' weights times the loss's, at the residuals of the source points moved to `moved`:
// the closed form's loss by one reweighting per iteration (IRLS across SICP iterations).
Eigen::VectorXd RobustWeights(const PairSet& pairs, const Points& moved, bool point_to_plane,
                              const SicpOptions& options, double h) {
  Eigen::VectorXd weights = pairs.weight;
  const std::unique_ptr<ceres::LossFunction> loss =
      CreateLoss(options.loss, options.loss_scale, "loss");
  if (loss == nullptr) return weights;
  const Points residual = moved - pairs.target;
  for (int i = 0; i < weights.size(); ++i) {
    if (weights(i) == 0.0) continue;
    const double r =
        point_to_plane ? residual.row(i).dot(pairs.normal.row(i)) : residual.row(i).norm();
    weights(i) *= LossWeight(loss.get(), weights(i) * r * r / (h * h));
  }
  return weights;
}

// One stretched-similarity solve over fixed pairs (closed-form point-to-plane; SicpOptions::
// stretch). Returns false when the solver found the problem degenerate.
bool SolveStretch(const PairSet& pairs, const SicpOptions& options, const ScaleBounds& bounds,
                  double h, StretchedSimilarity* pose) {
  StretchSolveOptions solve;
  solve.max_steps = 3;
  solve.bounds = bounds;
  solve.max_stretch_ratio = options.stretch_max_ratio;
  return EstimateStretchedSimilarityPointToPlane(
      pairs.source, pairs.target, pairs.normal,
      RobustWeights(pairs, pose->Apply(pairs.source), /*point_to_plane=*/true, options, h), solve,
      pose);
}

// One similarity solve over fixed pairs; with `keep_plane` (closed-form point-to-plane only) the
// pose keeps that plane of the scan where it is. Returns false when the solver found the problem
// degenerate.
bool SolvePose(const PairSet& pairs, const SicpOptions& options, const ScaleBounds& bounds,
               double h, const MirrorPlane* keep_plane, Sim3* pose) {
  const bool point_to_plane = options.residual == SicpResidual::kPointToPlane;
  if (options.solver == SicpSolver::kCeres) {
    SimilarityProblemOptions problem;
    problem.point_to_plane = point_to_plane;
    problem.loss = options.loss;
    problem.loss_scale = options.loss_scale;
    problem.residual_unit = h;
    problem.estimate_scale = options.estimate_scale;
    problem.min_scale = bounds.min_scale;
    problem.max_scale = bounds.max_scale;
    problem.max_num_iterations = 50;
    // Tight enough that the pose is the exact optimum of the iteration's pairs to ~1e-8, as the
    // closed form's is, so the two solvers follow the same SICP iterations.
    problem.function_tolerance = 1e-15;
    problem.gradient_tolerance = 1e-15;
    problem.parameter_tolerance = 1e-12;
    const SimilarityProblemResult result =
        SolveSimilarityProblem(pairs.source, pairs.target, pairs.normal, pairs.weight, *pose, problem);
    if (!result.usable) return false;
    *pose = result.target_from_source;
    return true;
  }
  const Eigen::VectorXd weights =
      RobustWeights(pairs, pose->Apply(pairs.source), point_to_plane, options, h);
  if (point_to_plane) {
    PointToPlaneSolveOptions solve;
    solve.max_steps = 3;
    solve.estimate_scale = options.estimate_scale;
    solve.bounds = bounds;
    if (keep_plane != nullptr) {
      solve.keep_plane = true;
      solve.plane_normal = keep_plane->normal;
      solve.plane_point = keep_plane->offset * keep_plane->normal;
    }
    return EstimateSimilarityPointToPlane(pairs.source, pairs.target, pairs.normal, weights, solve,
                                          pose);
  }
  // Without scale estimation the scale is 1 throughout (SicpOptions::estimate_scale).
  return EstimateSimilarityPointToPoint(pairs.source, pairs.target, weights, bounds,
                                        options.estimate_scale, pose);
}

// Mirror-plane estimates, each followed by SICP with mirrored pairs (SicpOptions::mirror): the
// second plane is fitted around the pose the first one corrected.
constexpr int kMirrorRounds = 2;

struct StageResult {
  Sim3 pose;
  // The stage's stretched pose: `pose` with equal stretches, but for a stretch stage, whose
  // `pose` is its nearest similarity over the template's vertices.
  StretchedSimilarity stretched;
  std::vector<SicpIterationReport> history;
  bool converged = false;
  bool failed = false;  // Diverged or a degenerate solve (the pose is the last good one).
  std::string warning;
};

// Iterations back that the convergence test compares the RMS with (SicpOptions::tolerance). A
// whole head's stretch step can settle into a 12-iteration cycle (scale within 2e-4, turns of
// 0.01 degrees) that a shorter memory runs to max_iterations.
constexpr size_t kCycleMemory = 16;

// SICP iterations from `start` on the exact scan surface; with `stretch_axes`, of a stretched
// similarity along those axes (SicpOptions::stretch) instead of a similarity.
StageResult RunSicp(const Scene& scene, const std::vector<int>& template_sample, const Sim3& start,
                    const ScaleBounds& bounds, const MirrorPlane* keep_plane,
                    const Eigen::Matrix3d* stretch_axes, const SicpOptions& options) {
  StageResult stage;
  StretchedSimilarity& pose = stage.stretched;
  pose = StretchedSimilarity::FromSim3(
      start, stretch_axes != nullptr ? *stretch_axes : Eigen::Matrix3d::Identity());
  const int min_pairs = std::max(10, static_cast<int>(0.02 * template_sample.size()));
  for (int k = 0; k < options.max_iterations; ++k) {
    const double h = pose.MeanScale() * scene.tmpl.radius;
    const PairSet pairs = FindAlignPairs(scene, template_sample, pose, options);
    SicpIterationReport report;
    report.rms = pairs.rms;
    report.accepted = pairs.accepted;
    report.pairs = static_cast<int>(pairs.weight.size());
    report.scale = pose.MeanScale();
    if (pairs.accepted < min_pairs) {
      stage.warning = "only " + std::to_string(pairs.accepted) + " of " +
                      std::to_string(report.pairs) +
                      " pairs accepted at iteration " + std::to_string(k) +
                      ": the template lies off the scan (diverged)";
      stage.failed = true;
      stage.history.push_back(report);
      break;
    }
    // Converged when the RMS barely changed from one of the last kCycleMemory iterations: all
    // but the last catch the cycles of pairs switching in and out of a rejection rule.
    bool converged = false;
    for (size_t back = 1; back <= kCycleMemory && back <= stage.history.size(); ++back) {
      const double previous = stage.history[stage.history.size() - back].rms;
      converged = converged ||
                  (previous > 0.0 && std::abs(pairs.rms - previous) / previous < options.tolerance);
    }
    if (converged) {
      stage.history.push_back(report);
      stage.converged = true;
      break;
    }
    StretchedSimilarity next = pose;
    bool solved = false;
    if (stretch_axes != nullptr) {
      solved = SolveStretch(pairs, options, bounds, h, &next);
    } else {
      Sim3 similarity = SimilarityOf(pose);
      solved = SolvePose(pairs, options, bounds, h, keep_plane, &similarity);
      next = StretchedSimilarity::FromSim3(similarity, pose.axes);
    }
    if (!solved || !next.rotation.allFinite() || !next.translation.allFinite() ||
        !(next.stretch.minCoeff() > 0.0) || !next.stretch.allFinite()) {
      stage.warning = "the similarity solve failed at iteration " + std::to_string(k) +
                      " (degenerate pairs)";
      stage.failed = true;
      stage.history.push_back(report);
      break;
    }
    report.scale = next.MeanScale();
    report.rotation_step_deg = RotationAngleDeg(pose.rotation, next.rotation);
    stage.history.push_back(report);
    pose = next;
  }
  if (!stage.converged && !stage.failed) {
    stage.warning = "no convergence in " + std::to_string(options.max_iterations) +
                    " iterations (relative RMS change still above " + Str(options.tolerance) + ")";
  }
  stage.pose = SimilarityOf(pose);
  if (stretch_axes != nullptr && !NearestSimilarity(pose, scene.tmpl.positions, &stage.pose)) {
    stage.pose = start;
  }
  return stage;
}

// Flags a scale that collapsed toward zero or ran away: at a bound, below a quarter of the start
// and still shrinking, or a factor 1000 from the start.
std::string ScaleWarning(const Sim3& start, const StageResult& stage, const SicpOptions& options) {
  if (!options.estimate_scale) return "";
  const double ratio = stage.pose.scale / start.scale;
  if (options.min_scale_ratio > 0.0 && ratio <= options.min_scale_ratio * (1.0 + 1e-6)) {
    return "the scale reached its lower bound (" + Str(options.min_scale_ratio) +
           " x the start): the template is collapsing toward zero size";
  }
  if (std::isfinite(options.max_scale_ratio) &&
      ratio >= options.max_scale_ratio * (1.0 - 1e-6)) {
    return "the scale reached its upper bound (" + Str(options.max_scale_ratio) +
           " x the start): the template is growing away from the scan";
  }
  if (ratio < 1e-3) return "the scale collapsed toward zero (" + Str(ratio) + " x the start)";
  if (ratio > 1e3) return "the scale diverged (" + Str(ratio) + " x the start)";
  const size_t n = stage.history.size();
  if (ratio < 0.25 && n >= 2 && stage.history[n - 1].scale < stage.history[n - 2].scale) {
    return "the scale is collapsing toward zero (" + Str(ratio) +
           " x the start and still shrinking)";
  }
  return "";
}

}  // namespace

Eigen::Matrix3d TemplateStretchAxes(const Points& template_positions,
                                    const MirrorPlane* mirror_plane) {
  const Eigen::RowVector3d centroid = template_positions.colwise().mean();
  const Points centred = template_positions.rowwise() - centroid;
  const Eigen::Matrix3d covariance = centred.transpose() * centred;
  Eigen::Matrix3d axes;
  if (mirror_plane != nullptr) {
    // The principal axes within the plane, whose normal is the third axis.
    const Eigen::Vector3d normal = mirror_plane->normal.normalized();
    const Eigen::Matrix3d within = Eigen::Matrix3d::Identity() - normal * normal.transpose();
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> in_plane(within * covariance * within);
    // Eigenvalues ascend; the smallest (~0) belongs to the normal.
    axes << in_plane.eigenvectors().col(2), in_plane.eigenvectors().col(1), normal;
  } else {
    axes = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(covariance).eigenvectors();
  }
  if (axes.determinant() < 0.0) axes.col(2) = -axes.col(2);
  return axes;
}

SicpInit ParseSicpInit(const std::string& name, const std::string& where) {
  if (name == "centroid") return SicpInit::kCentroid;
  if (name == "global") return SicpInit::kGlobal;
  ThrowExpected(where, "one of centroid|global", "'" + name + "'");
}
SicpSolver ParseSicpSolver(const std::string& name, const std::string& where) {
  if (name == "closed_form") return SicpSolver::kClosedForm;
  if (name == "ceres") return SicpSolver::kCeres;
  ThrowExpected(where, "one of closed_form|ceres", "'" + name + "'");
}
SicpResidual ParseSicpResidual(const std::string& name, const std::string& where) {
  if (name == "point_to_point") return SicpResidual::kPointToPoint;
  if (name == "point_to_plane") return SicpResidual::kPointToPlane;
  ThrowExpected(where, "one of point_to_point|point_to_plane", "'" + name + "'");
}
std::string ToString(SicpInit init) { return init == SicpInit::kCentroid ? "centroid" : "global"; }
std::string ToString(SicpSolver solver) {
  return solver == SicpSolver::kClosedForm ? "closed_form" : "ceres";
}
std::string ToString(SicpResidual residual) {
  return residual == SicpResidual::kPointToPoint ? "point_to_point" : "point_to_plane";
}

SicpOptions PaperSicpOptions() {
  SicpOptions options;
  options.init = SicpInit::kCentroid;
  options.solver = SicpSolver::kClosedForm;
  options.residual = SicpResidual::kPointToPoint;
  options.loss = "none";
  options.reject_distance = 0.0;
  options.reject_normal_angle_deg = 180.0;
  options.reject_boundary = false;
  options.trim_fraction = 0.0;
  options.symmetric = false;
  options.min_scale_ratio = 1e-9;
  options.max_scale_ratio = std::numeric_limits<double>::infinity();
  options.sample = 0;
  options.max_iterations = 100;
  return options;
}

void SicpOptions::Check() const {
  const std::string where = "SicpOptions.";
  if (!(init_max_rotation_deg >= 0.0 && init_max_rotation_deg <= 180.0)) {
    ThrowExpected(where + "init_max_rotation_deg", "a value in [0, 180] degrees",
                  Str(init_max_rotation_deg));
  }
  if (!IsLossName(loss)) CreateLoss(loss, 1.0, where + "loss");  // Throws, listing valid names.
  if (!(loss_scale > 0.0) || !std::isfinite(loss_scale)) {
    ThrowExpected(where + "loss_scale", "a positive fraction of the template size", Str(loss_scale));
  }
  if (max_iterations < 1) {
    ThrowExpected(where + "max_iterations", ">= 1", std::to_string(max_iterations));
  }
  if (!(tolerance >= 0.0) || !std::isfinite(tolerance)) {
    ThrowExpected(where + "tolerance", ">= 0", Str(tolerance));
  }
  if (!(min_scale_ratio > 0.0 && min_scale_ratio <= 1.0 && max_scale_ratio >= 1.0)) {
    ThrowExpected(where + "min_scale_ratio,max_scale_ratio", "0 < lo <= 1 <= hi",
                  Str(min_scale_ratio) + "," + Str(max_scale_ratio));
  }
  if (!(trim_fraction >= 0.0 && trim_fraction < 1.0)) {
    ThrowExpected(where + "trim_fraction", "a value in [0, 1)", Str(trim_fraction));
  }
  if (!(reject_normal_angle_deg > 0.0 && reject_normal_angle_deg <= 180.0)) {
    ThrowExpected(where + "reject_normal_angle_deg", "a value in (0, 180] degrees",
                  Str(reject_normal_angle_deg));
  }
  if (!(reject_distance >= 0.0) || !std::isfinite(reject_distance)) {
    ThrowExpected(where + "reject_distance", ">= 0 (a fraction of the template size; 0 disables)",
                  Str(reject_distance));
  }
  if (sample < 0) ThrowExpected(where + "sample", ">= 0 (0 = all vertices)", std::to_string(sample));
  if (stretch_sample < 0) {
    ThrowExpected(where + "stretch_sample", ">= 0 (0 = all vertices)",
                  std::to_string(stretch_sample));
  }
  if (!(stretch_max_ratio >= 1.0 && stretch_max_ratio <= 4.0)) {
    ThrowExpected(where + "stretch_max_ratio", "a value in [1, 4]", Str(stretch_max_ratio));
  }
  if (!(mirror_min_turn_deg >= 0.0 && mirror_min_turn_deg <= 90.0)) {
    ThrowExpected(where + "mirror_min_turn_deg", "an angle in [0, 90] degrees",
                  Str(mirror_min_turn_deg));
  }

}

Sim3 CentroidStart(const Mesh& template_mesh, const Mesh& scan, bool estimate_scale) {
  const Eigen::RowVector3d p_bar = template_mesh.positions.colwise().mean();
  const Eigen::RowVector3d q_bar = scan.positions.colwise().mean();
  const double p_spread = (template_mesh.positions.rowwise() - p_bar).rowwise().norm().mean();
  const double q_spread = (scan.positions.rowwise() - q_bar).rowwise().norm().mean();
  Sim3 start;
  start.scale = estimate_scale && p_spread > 0.0 ? q_spread / p_spread : 1.0;
  start.translation = q_bar.transpose() - start.scale * p_bar.transpose();
  return start;
}

Sim3 LandmarkStart(const Mesh& template_mesh, const std::vector<int>& template_vertices,
                   const Points& scan_landmarks) {
  if (static_cast<Eigen::Index>(template_vertices.size()) != scan_landmarks.rows()) {
    ThrowExpected("landmarks", "as many scan landmarks as template landmark vertices (" +
                                   std::to_string(template_vertices.size()) + ")",
                  std::to_string(scan_landmarks.rows()) + " scan landmarks");
  }
  Points source(scan_landmarks.rows(), 3);
  for (size_t k = 0; k < template_vertices.size(); ++k) {
    if (template_vertices[k] < 0 || template_vertices[k] >= template_mesh.num_vertices()) {
      ThrowExpected("template landmarks", "vertex indices in [0, " +
                                              std::to_string(template_mesh.num_vertices()) + ")",
                    std::to_string(template_vertices[k]));
    }
    source.row(k) = template_mesh.positions.row(template_vertices[k]);
  }
  Sim3 start;
  if (source.rows() < 3 ||
      !EstimateSimilarityPointToPoint(source, scan_landmarks, Eigen::VectorXd::Ones(source.rows()),
                                      ScaleBounds(), /*estimate_scale=*/true, &start)) {
    ThrowExpected("landmarks", "at least 3 landmark pairs not on one line",
                  std::to_string(source.rows()) + " degenerate pairs");
  }
  return start;
}

AlignResult Align(const Mesh& template_mesh, const Mesh& scan, const SicpOptions& options,
                  const Sim3* given_start) {
  const Stopwatch stopwatch;
  options.Check();
  if (scan.num_triangles() == 0) {
    ThrowExpected("scan", "a mesh with triangles",
                  std::to_string(scan.num_vertices()) + " vertices and no triangles");
  }
  const AlignTemplate tmpl = MakeAlignTemplate(template_mesh);

  AlignResult result;
  result.template_radius = tmpl.radius;
  // SurfaceIndex's own rule: the mesh's normals when present, else area-weighted ones.
  const Points scan_normals =
      scan.has_normals() ? scan.normals : VertexNormals(scan.positions, scan.triangles);
  // The cloud's voxel: 1/100 of the scan's RMS radius, far below the search's tolerances
  // (a twentieth of the template size) yet a tenth or less of a 100k-vertex scan.
  const Eigen::RowVector3d q_bar = scan.positions.colwise().mean();
  const double scan_radius =
      std::sqrt((scan.positions.rowwise() - q_bar).rowwise().squaredNorm().mean());
  if (!(scan_radius > 0.0) || !std::isfinite(scan_radius)) {
    ThrowExpected("scan", "finite vertices spread in space",
                  "an RMS radius of " + Str(scan_radius));
  }
  const ScanCloud cloud(scan.positions, scan_normals, scan_radius / 100.0);

  const Sim3 centroid_start = CentroidStart(template_mesh, scan, options.estimate_scale);
  Sim3 start = centroid_start;
  const Stopwatch search_stopwatch;
  if (given_start != nullptr) {
    start = *given_start;
  } else if (options.init == SicpInit::kGlobal) {
    const GlobalSearchResult search = GlobalSearch(
        tmpl, cloud, centroid_start, MeanFacing(scan.positions, scan.triangles), options);
    start = search.scan_from_template;
    result.hypotheses = search.hypotheses;
    VLOG(1) << "global search: " << search.hypotheses << " hypotheses, best inlier fraction "
            << search.score << ", scale " << start.scale;
  }
  result.initial_scan_from_template = start;
  result.search_seconds = search_stopwatch.Seconds();

  // The exact closest-point index covers only what the SICP iterations can reach: with a
  // distance limit, the scan within (the limit + 0.05 h for the pose still moving) of the
  // template at the start. The scalp, hair and shoulders beyond cannot pair, so the pairs are
  // those of the whole scan, at a fraction of the index's cost.
  const Stopwatch index_stopwatch;
  std::unique_ptr<SurfaceIndex> scan_surface;
  if (options.reject_distance > 0.0) {
    const double h = start.scale * tmpl.radius;
    const Mesh near = CropScan(scan, scan_normals, start.Apply(tmpl.positions),
                               (options.reject_distance + 0.05) * h);
    VLOG(1) << "scan index over " << near.num_triangles() << " of " << scan.num_triangles()
            << " triangles (those near the start)";
    if (near.num_triangles() > 0) scan_surface = std::make_unique<SurfaceIndex>(near);
  }
  if (scan_surface == nullptr) scan_surface = std::make_unique<SurfaceIndex>(scan);
  std::unique_ptr<SurfaceIndex> template_surface;
  if (options.symmetric) template_surface = std::make_unique<SurfaceIndex>(template_mesh);
  result.index_seconds = index_stopwatch.Seconds();

  const std::vector<int> template_sample =
      RandomSubset(tmpl.positions.rows(), options.sample, options.seed);
  std::vector<std::pair<std::uint64_t, int>> ranked(cloud.size());
  std::mt19937_64 rank_rng(options.seed + 2);
  for (int i = 0; i < cloud.size(); ++i) ranked[i] = {rank_rng(), i};
  std::sort(ranked.begin(), ranked.end());
  std::vector<int> cloud_by_rank(cloud.size());
  for (int i = 0; i < cloud.size(); ++i) cloud_by_rank[i] = ranked[i].second;
  const Scene scene{tmpl, *scan_surface, template_surface.get(), cloud, cloud_by_rank};
  ScaleBounds bounds;
  bounds.min_scale = options.min_scale_ratio * start.scale;
  bounds.max_scale = options.max_scale_ratio * start.scale;
  StageResult stage = RunSicp(scene, template_sample, start, bounds, nullptr, nullptr, options);
  // The mirror and stretch steps' solves exist in the closed form's point-to-plane only.
  const bool closed_form_point_to_plane =
      options.solver == SicpSolver::kClosedForm && options.residual == SicpResidual::kPointToPlane;
  if (options.mirror && template_surface != nullptr && !stage.failed &&
      closed_form_point_to_plane) {
    result.template_mirror = TemplateMirrorPlane(template_mesh, *template_surface, options.sample);
    const MirrorPlaneResult& template_plane = result.template_mirror;
    // A template that does not map onto itself has no plane to keep.
    if (template_plane.usable && template_plane.accepted_fraction >= 0.5) {
      for (int round = 0; round < kMirrorRounds; ++round) {
        const MirrorPlaneResult scan_plane =
            ScanMirrorPlane(scene, template_sample, stage.pose, template_plane.plane, options);
        if (!scan_plane.usable) break;
        result.scan_mirror_accepted = scan_plane.accepted_fraction;
        const Sim3 snapped = OntoPlane(stage.pose, template_plane.plane, scan_plane.plane);
        const double turn_deg = RotationAngleDeg(stage.pose.rotation, snapped.rotation);
        VLOG(1) << "mirror round " << round << ": scan plane normal "
                << scan_plane.plane.normal.transpose() << " (" << scan_plane.accepted_fraction
                << " of the points mirrored onto the scan, rms " << scan_plane.rms
                << "), turn " << turn_deg << " deg";
        // SICP already left the planes together, within what the plane fit can tell (an
        // asymmetric expression tilts it by a few tenths of a degree): keep its pose.
        if (round == 0 && turn_deg < options.mirror_min_turn_deg) break;
        StageResult next =
            RunSicp(scene, template_sample, snapped, bounds, &scan_plane.plane, nullptr, options);
        next.history.insert(next.history.begin(), stage.history.begin(), stage.history.end());
        stage = std::move(next);
        if (stage.failed) break;
      }
    }
  }
  // The stretch step refines a converged similarity; a failed or doubtful one keeps its warning.
  if (options.stretch && stage.converged && ScaleWarning(start, stage, options).empty() &&
      options.estimate_scale && closed_form_point_to_plane) {
    const Eigen::Matrix3d axes = TemplateStretchAxes(
        template_mesh.positions,
        result.template_mirror.usable && result.template_mirror.accepted_fraction >= 0.5
            ? &result.template_mirror.plane
            : nullptr);
    // Template-to-scan pairs only: the scan-to-template ones keep a similarity from shrinking
    // into part of the face, but this stage starts from a converged similarity, and a stretched
    // template's closest points are not the template's. On bench-align's 32 whole heads (pose
    // penalty median / worst, SICP's 1000 vertices) 0.20 / 0.97 mm against 0.33 / 1.41 with
    // them.
    const Scene template_to_scan{tmpl, *scan_surface, nullptr, cloud, cloud_by_rank};
    StageResult next = RunSicp(
        template_to_scan, RandomSubset(tmpl.positions.rows(), options.stretch_sample, options.seed),
        stage.pose, bounds, nullptr, &axes, options);
    VLOG(1) << "stretch step: stretches " << next.stretched.stretch.transpose() / next.pose.scale
            << " of the nearest similarity's scale " << next.pose.scale
            << " along the template's axes\n"
            << axes << "\nafter " << next.history.size() << " iterations";
    if (next.failed) {
      VLOG(1) << "stretch step: " << next.warning << "; keeping the similarity";
    } else {
      next.history.insert(next.history.begin(), stage.history.begin(), stage.history.end());
      stage = std::move(next);
    }
  }
  result.scan_from_template = stage.pose;
  result.stretched = stage.stretched;
  result.history = stage.history;
  for (const SicpIterationReport& report : stage.history) result.rms_history.push_back(report.rms);
  result.iterations = static_cast<int>(stage.history.size());
  result.warning = stage.warning;
  const std::string scale_warning = ScaleWarning(start, stage, options);
  if (!scale_warning.empty()) {
    result.warning += (result.warning.empty() ? "" : "; ") + scale_warning;
  }
  result.converged = stage.converged && result.warning.empty();
  result.inlier_fraction =
      InlierFraction(tmpl, RandomSubset(tmpl.positions.rows(), 1000, options.seed + 3), cloud,
                     stage.pose, 0.05);
  result.seconds = stopwatch.Seconds();
  return result;
}

}  // namespace facefit
