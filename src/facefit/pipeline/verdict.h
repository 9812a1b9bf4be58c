#pragma once
// A quality verdict on every fit, so that a user with a thousand scans knows which ten to look
// at: "ok", or "suspect" with the reasons. Each reason is one measure of the fit against a
// bound; every measure is unit-free (lengths over the template size h, the aligned template's
// RMS radius), so one set of bounds serves any scan unit and template.
//
//   accepted fraction   template vertices with an accepted final pair (too few: the template
//                       hangs off the scan, or the scan is not a face);
//   rms                 RMS over accepted final pairs / h (the fit does not reach the surface);
//   core coverage       accepted fraction over the template's core, the vertices farthest from
//                       its outer boundary, less those on its eye and mouth openings (nose,
//                       eyes, mouth, brow: a fit that lost them has lost the face, however much
//                       cheek it covers);
//   asymmetry           left-right imbalance of the residual distances over the template's
//                       mirror vertex pairs in its core (mirror_plane.h), |mean_L d - mean_R d|
//                       / h: a turned pose leaves one half farther from the scan than the other
//                       (absolute, not over the mean: an asymmetric expression fitted to 0.1 %
//                       of h is not suspect);
//   pose drift          mean motion / h of the template's vertices between the fit's pose (the
//                       similarity that best maps the template onto the fitted vertices, over
//                       accepted ones) and the alignment's (its similarity over the same
//                       vertices, which for a stretched pose differs from the one the fit
//                       started from): the fit had to carry a rotation, scale or shift that the
//                       alignment got wrong;
//   deformation         mean distance / h of the fitted vertices from that similarity of the
//                       template: how far the face is from the template's shape (a sphere, a
//                       plane or a torso needs far more than any face);
//   alignment           the alignment's own warning, when it gave one.

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "facefit/geometry/sim3.h"
#include "facefit/mesh/mesh.h"
#include "facefit/pipeline/fit.h"
#include "facefit/pipeline/mirror_plane.h"

namespace facefit {

struct VerdictOptions {
  // Bounds of the measures in the file comment; a measure beyond its bound is a reason. The
  // defaults sit outside what bench-align's 32 whole heads and 32 face-only captures gave with a
  // pose penalty under 1 mm and the default alignment and fit (63 fits: accepted 0.47-0.59, rms
  // 0.0018-0.0062 h, core 0.56-0.76, pose drift 0.004-0.032 h, deformation 0.029-0.103), with
  // room for noisier scanners (rms) and smaller scans (coverage): they catch gross failures, not
  // every pose off by a degree. The pose drift bound also leaves room for faces much deeper than
  // the template, whose fits stay nearer the template's proportions than the stretched pose
  // (the test suite's synthetic face, 14 % deeper: 0.039-0.047 h, well fitted); the one gross
  // failure of the 64 drifted 0.096 h. The deformation bound leaves room for strong expressions
  // (an ICT head with its jaw wide open: 0.084-0.089 h) below a sphere's and a plane's (0.13 and
  // 0.14 h).
  double min_accepted_fraction = 0.4;  // In [0, 1].
  double max_rms = 0.01;               // Over h, >= 0.
  double min_core_coverage = 0.5;      // In [0, 1].
  double max_asymmetry = 0.002;        // Over h, >= 0.
  double max_pose_drift = 0.05;        // Over h, >= 0.
  double max_deformation = 0.11;       // Over h, >= 0.
  // The core: vertices off every boundary whose edge-path distance to the outer boundary loop
  // (the longest) is at least this fraction of the largest such distance. In (0, 1).
  // Default 0.4.
  double core_fraction = 0.4;

  // Throws InputError naming the field when a value is out of range.
  void Check() const;
};

struct FitVerdict {
  bool ok = true;
  std::vector<std::string> reasons;  // Empty when ok; one sentence per failed measure.
  // The measures (see the file comment); asymmetry is 0 for a template without a mirror plane.
  double accepted_fraction = 0.0;
  double rms = 0.0;
  double core_coverage = 0.0;
  double asymmetry = 0.0;
  double pose_drift = 0.0;
  double deformation = 0.0;
  // Parts of the pose drift: the rotation (degrees) and the relative scale change between the
  // two poses.
  double drift_rotation_deg = 0.0;
  double drift_scale = 0.0;
};

// What JudgeFit needs of a template, computed once for many fits: its core and its mirror
// vertex pairs.
struct VerdictTemplate {
  std::vector<bool> core;                      // #V.
  std::vector<std::pair<int, int>> mirror;     // (left, right) vertex pairs; empty: none.
};
// `template_plane`: the template's mirror plane when already estimated and usable
// (AlignResult::template_mirror: ~37 ms of the 9.4k-vertex ICT template's ~45); null or not
// usable: estimated here.
VerdictTemplate MakeVerdictTemplate(const Mesh& template_mesh, const VerdictOptions& options,
                                    const MirrorPlaneResult* template_plane = nullptr);

// `fit` started from the nearest similarity of `aligned` (AlignResult::stretched; a given or
// refined similarity as StretchedSimilarity::FromSim3); `alignment_warning` is
// AlignResult::warning (empty when there is none or the pose was given).
FitVerdict JudgeFit(const Mesh& template_mesh, const VerdictTemplate& judged,
                    const StretchedSimilarity& aligned, const FitResult& fit,
                    const std::string& alignment_warning, const VerdictOptions& options);

// {"status": "ok" | "suspect", "reasons": [...], "measures": {...}, "bounds": {...}}.
nlohmann::json VerdictToJson(const FitVerdict& verdict, const VerdictOptions& options);

}  // namespace facefit
