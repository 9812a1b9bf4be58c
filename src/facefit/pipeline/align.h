#pragma once
// Automatic similarity alignment of a face template onto a range scan: Scaling ICP (method.md
// section 1) behind a robust global start.
//
//   Align(template, scan, options) -> scan_from_template (p_scan = s R p_template + t)
//
// 1. Start. init=centroid is the paper's eq. 3 (s0 from mean distances to the centroids, R = I,
//    centroids matched). init=global (the default) searches instead, on the scan's vertices
//    thinned to a voxel grid of 1/100 of the scan's RMS radius (align_search.h):
//    a. 4032 raw hypotheses (with the defaults): scales s0 x {1.3, 1, 0.77, 0.6, 0.46, 0.35} (extra
//    geometry
//       inflates s0), the identity and rotations by 20 degrees about +-x, +-y, +-z (more rings
//       when init_max_rotation_deg > 30), and the template's middle vertex placed on 96 scan
//       points spread by farthest-point sampling. A one-sided scan (a range scan, facing its
//       scanner) that faces away from the template's facing by more than
//       init_max_rotation_deg (a camera's frame) adds the rotations turning the template's
//       facing onto the scan's at six rolls, each with its 20-degree ring (FacingBases in
//       align_search.h): 28224 raw hypotheses. Each is scored by the fraction of 64 template
//       vertices landing within about 0.1 h of scan points with compatible normals (occupancy
//       grids, one per scale).
//    b. The 16 best distinct ones refined by a short robust SICP on the thinned scan (nearest
//       points, normals within 60 degrees, a distance threshold annealed from 0.5 h to 0.04 h,
//       point-to-plane steps, scale within x1.5), by successive halving: all for 5 iterations
//       on 128 vertices, the best 6 to iteration 14 and the best 3 to 20 on 256, scored by the
//       fraction of vertices within 0.1 h, then 0.05 h, of a compatible scan point. That score
//       is scale-aware: a template shrinking onto part of the scan does not gain by it, as it
//       would by an RMS. The winner starts the SICP iterations.
//    This survives the scalp, hair, neck and shoulders that bias eq. 3 and the rotations (up to
//    init_max_rotation_deg) that defeat R = I.
// 2. SICP iterations: closest points on the scan surface (correspond/pairs.h) for the sampled
//    template vertices and, with `symmetric`, closest points on the template for as many
//    (thinned) scan vertices within 2.5 h of the template's centroid (the same ones every
//    iteration; those meeting the template's boundary, i.e. neck, hair, shoulders, are always
//    rejected); the rejection rules; then one similarity solve (closed form or Ceres,
//    point-to-point or point-to-plane, any robust loss of solvers/ceres/loss_registry.h), until
//    the RMS comes within `tolerance` of one of the last iterations'.
// 3. Mirror step (`mirror`): the scan's bilateral symmetry plane (mirror_plane.h) pins yaw,
//    roll and the left-right offset; SICP goes on with steps that keep the template's plane on
//    it (see SicpOptions::mirror).
// 4. Stretch step (`stretch`): SICP steps of a stretched similarity (geometry/sim3.h), whose
//    scale differs along the template's own axes (TemplateStretchAxes), since another person's
//    face is wider, longer or deeper than the template by different amounts; a similarity fitted
//    to its surface takes the scale of whichever axis its normals see most. Template-to-scan
//    pairs only (a stretch does not keep closest points). The result is the stretched pose's
//    nearest similarity over the template's vertices (NearestSimilarity): the similarity that
//    best maps the template's vertices where the stretched pose puts them.
//
// Units: every length option is relative to the "template size" h = s * r_T, where r_T is the
// RMS distance of the template's vertices from their centroid (template units) and s the current
// scale, so h is the template's current size in scan units and no option assumes mm. Results are
// in the scan's units.

#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "facefit/geometry/sim3.h"
#include "facefit/mesh/mesh.h"
#include "facefit/pipeline/mirror_plane.h"

namespace facefit {

enum class SicpInit {
  kCentroid,  // Eq. 3: centroids, mean-distance scale ratio, R = I.
  kGlobal,    // Multi-hypothesis search (rotations, scales, positions) with a robust score.
};
enum class SicpSolver { kClosedForm, kCeres };
enum class SicpResidual { kPointToPoint, kPointToPlane };

// Parse/print the names used by flags: "centroid|global", "closed_form|ceres",
// "point_to_point|point_to_plane". Parsers throw InputError naming `where`.
SicpInit ParseSicpInit(const std::string& name, const std::string& where);
SicpSolver ParseSicpSolver(const std::string& name, const std::string& where);
SicpResidual ParseSicpResidual(const std::string& name, const std::string& where);
std::string ToString(SicpInit init);
std::string ToString(SicpSolver solver);
std::string ToString(SicpResidual residual);

struct SicpOptions {
  // How the first pose is found. Default kGlobal (kCentroid is the paper's eq. 3).
  SicpInit init = SicpInit::kGlobal;
  // kGlobal: the largest rotation (degrees, [0, 180]) of the template's frame relative to the
  // scan's that the starting rotations cover; a one-sided scan facing further away is searched
  // about its facing at any roll (FacingBases). Default 30.
  double init_max_rotation_deg = 30.0;
  // Estimate the scale. false: rigid ICP with the scale fixed at 1 (the template's units taken
  // to be the scan's; eq. 3 then uses s0 = 1): the paper's "plain ICP" baseline. Default true.
  bool estimate_scale = true;

  // Similarity solver of every SICP iteration. Default kClosedForm (weighted Umeyama, or
  // Gauss-Newton for point-to-plane; robust losses by reweighting).
  SicpSolver solver = SicpSolver::kClosedForm;
  // Residual of every pair. Default kPointToPlane.
  SicpResidual residual = SicpResidual::kPointToPlane;
  // Robust loss (a name of solvers/ceres/loss_registry.h). Default "huber".
  std::string loss = "huber";
  // Where the loss bends, as a fraction of the template size h (> 0). Default 0.05 (3 mm on a
  // face of 60 mm RMS radius): the plain least squares of pairs that survived the rejection
  // rules, made robust only to the gross errors those rules let through.
  double loss_scale = 0.05;
  // Most SICP iterations of the final stage, >= 1. Default 50.
  int max_iterations = 50;
  // Stop when |rms_k - rms_j| / rms_j < tolerance for one j in k-16 .. k-1, rms_k being the RMS
  // pair distance (accepted pairs, scan units) found at iteration k; j < k-1 ends the cycles of
  // pairs switching in and out of a rejection rule. >= 0. Default 1e-4.
  double tolerance = 1e-4;
  // Scale bounds relative to the starting scale s_start (ICPBS): the scale stays in
  // [min_scale_ratio, max_scale_ratio] * s_start. 0 < min <= 1 <= max. Default 0.5, 2.
  double min_scale_ratio = 0.5;
  double max_scale_ratio = 2.0;
  // Reject this fraction [0, 1) of the accepted pairs, farthest first, every iteration.
  // Default 0.
  double trim_fraction = 0.0;
  // Reject pairs whose normals differ by more than this (degrees, (0, 180]; 180 disables).
  // Default 60.
  double reject_normal_angle_deg = 60.0;
  // Reject pairs whose closest point lies on the scan's boundary (and, for symmetric pairs, on
  // the template's boundary). Default true.
  bool reject_boundary = true;
  // Reject pairs farther than this fraction of the template size h (>= 0; 0 disables).
  // Default 0.1.
  double reject_distance = 0.1;
  // Also pair sampled scan vertices with their closest point on the template (scan-to-template
  // pairs), which keeps the template from shrinking into part of the face. Default true.
  bool symmetric = true;
  // Template vertices used per iteration (and scan vertices for symmetric pairs), drawn once with
  // `seed`; 0 uses all of them. >= 0. Default 1000.
  int sample = 1000;
  // Seed of the vertex samples. Default 1.
  std::uint64_t seed = 1;
  // Keep the face's bilateral symmetry (mirror_plane.h): once SICP has converged, fit the scan's
  // mirror plane around the aligned template, turn the pose (by the least angle) so that it
  // maps the template's plane onto it, and go on with SICP steps that keep it there (rotation
  // about the plane's normal, shifts within it, scale; umeyama.h keep_plane); twice, the second
  // plane fitted around the corrected pose. A surface match of another person's whole head
  // turns by a few degrees about the vertical; the planes pin yaw, roll and the left-right
  // offset. Needs `symmetric` (for the template's surface index), the closed-form
  // point-to-plane solver, and a template that maps onto itself (at least half of its sampled
  // vertices within 0.05 r_T of its surface when reflected); skipped otherwise, and when SICP's
  // pose is within mirror_min_turn_deg of the plane already. Default true.
  bool mirror = true;
  // The mirror step acts only when SICP's pose turns the template's plane away from the scan's
  // by more than this (degrees, [0, 90]). Default 0.5: on the ict set (the template's own face,
  // expressions included) SICP ends within 0.12 degrees of the plane, but for an asymmetric
  // smile 0.38 (its plane fit tilted by the smile, and constraining to it cost 0.45 mm of fit
  // error); on whole heads of other people it ends 1-5 degrees off.
  double mirror_min_turn_deg = 0.5;
  // The stretch step (see the top of this file): after SICP and the mirror step, SICP steps of
  // a similarity with a stretch per template axis, ending at its nearest similarity. Needs the
  // closed-form point-to-plane solver and estimate_scale, and a converged SICP without a scale
  // warning; skipped otherwise. On bench-align's 32 whole heads of other people the median scale
  // error fell from 1.87 to 0.98 % and the fit's pose penalty from 0.51 to 0.22 mm (worst 3.93
  // to 0.95). Default true.
  bool stretch = true;
  // The stretch step's largest stretch is at most this times its smallest ([1, 4];
  // StretchSolveOptions::max_stretch_ratio). Default 1.5.
  double stretch_max_ratio = 1.5;
  // Template vertices per stretch-step iteration, drawn once with `seed` (a superset of
  // `sample`'s); 0 uses all of them. >= 0. Default 3000: on bench-align's 32 whole heads 1000
  // left one rotation error over 2 degrees (2.24) and 3000 none (worst 1.95), for the same pose
  // penalty (median 0.20 mm either way, worst 0.97 and 0.95).
  int stretch_sample = 3000;

  // Throws InputError naming the field and its valid range when a value is out of range.
  void Check() const;
};

// The paper's SICP as written (configs/paper.flags): eq. 3 start, point-to-point closed-form
// steps, no robust loss, rejection, trimming, symmetric pairs or scale bounds, every template
// vertex (sample 0), at most 100 iterations.
SicpOptions PaperSicpOptions();

// One SICP iteration of the final stage.
struct SicpIterationReport {
  double rms = 0.0;           // RMS distance of the accepted pairs at this iteration (scan units).
  int accepted = 0;           // Accepted pairs (both directions).
  int pairs = 0;              // Pairs sought (both directions).
  double scale = 1.0;         // Scale after this iteration's solve.
  double rotation_step_deg = 0.0;  // Rotation change of this iteration's solve.
};

struct AlignResult {
  Sim3 scan_from_template;           // p_scan = scale * R * p_template + t.
  Sim3 initial_scan_from_template;   // The start the SICP iterations began from.
  // rms_history[k] = SicpIterationReport::rms of iteration k (the paper's Figure 1).
  std::vector<double> rms_history;
  std::vector<SicpIterationReport> history;
  int iterations = 0;       // SICP iterations, the mirror and stretch steps' included.
  bool converged = false;   // Tolerance reached and no warning.
  std::string warning;      // Empty, or why the result is not to be trusted (scale collapse...).
  double seconds = 0.0;     // Wall time of Align, including the surface index build.
  // Part of `seconds` spent building the exact closest-point indices (of the scan near the
  // start, and of the template for symmetric pairs).
  double index_seconds = 0.0;
  double search_seconds = 0.0;  // Part of `seconds` spent finding the start.
  // Fraction of template vertices with a scan point within 0.05 h whose normals agree within 60
  // degrees, at the final pose (the global search's score; 1 = the whole template lies on the
  // scan).
  double inlier_fraction = 0.0;
  double template_radius = 0.0;  // r_T, template units.
  int hypotheses = 0;            // Starting poses scored by init=global (0 for init=centroid).
  // SicpOptions::mirror: the template's own mirror plane (template frame; its accepted_fraction
  // is that of the template's sampled vertices it maps onto the template's surface; usable false
  // when not estimated), which the verdict reuses, and the fraction of the scan points around the
  // aligned template that the scan's plane maps onto the scan (0 when not estimated).
  MirrorPlaneResult template_mirror;
  double scan_mirror_accepted = 0.0;
  // SicpOptions::stretch: the stretch step's pose (template axes, stretches in scan units per
  // template unit), of which scan_from_template is the nearest similarity; equal stretches of
  // scan_from_template's scale when the step did not run.
  StretchedSimilarity stretched;
};

// The axes a template is stretched along (columns, right-handed): with a mirror plane, its two
// principal axes within the plane (largest spread first) and the plane's normal; without, its
// principal axes. For a face: its vertical and front-back axes, and its left-right one.
Eigen::Matrix3d TemplateStretchAxes(const Points& template_positions,
                                    const MirrorPlane* mirror_plane);

// Aligns `template_mesh` (any units) to `scan` (any units). Both need triangles. Throws
// InputError for invalid options or meshes without triangles; numerical trouble (scale collapse,
// too few pairs, divergence) is reported in AlignResult::warning with converged = false.
// `given_start` (may be null) skips the start of options.init: the SICP iterations begin there
// (e.g. the similarity of landmark pairs, LandmarkStart).
AlignResult Align(const Mesh& template_mesh, const Mesh& scan, const SicpOptions& options,
                  const Sim3* given_start = nullptr);

// The least-squares similarity mapping the template's vertices `template_vertices` onto the
// scan's landmarks `scan_landmarks` (#L by 3, scan frame). Throws InputError when the counts
// differ (naming both), an index is out of range, or the pairs are degenerate (fewer than 3, or
// collinear).
Sim3 LandmarkStart(const Mesh& template_mesh, const std::vector<int>& template_vertices,
                   const Points& scan_landmarks);

// Eq. 3 of the paper: s0 = mean|q - q_bar| / mean|p - p_bar| (1 when !estimate_scale), R = I,
// t = q_bar - s0 p_bar, over all vertices of `template_mesh` (p) and `scan` (q).
Sim3 CentroidStart(const Mesh& template_mesh, const Mesh& scan, bool estimate_scale);

}  // namespace facefit
