#pragma once
// Re-estimating the similarity from a fit (method.md section 8): SICP matches surfaces, so a
// face of another shape than the template's (a longer chin, a flatter brow) pulls its scale and
// rotation off by a few percent and degrees, and the shell fit, which starts from that pose,
// keeps the error as tangential sliding. A fit, though, puts every template vertex near its
// anatomical place, so the similarity that best maps the template's vertices onto the fitted
// ones (weighted Umeyama over the vertices with an accepted final pair) is the pose of the face
// itself, not of its surface. Alternating
//
//   fit_k   = Fit(template, scan, pose_k, probe options)
//   pose_k+1 = argmin_{s,R,t} sum_i w_i |s R p_i + t - fit_k(p_i)|^2,   w_i = 1 if accepted
//
// converges in a few rounds; the final fit then starts from the refined pose.
#include <memory>
#include <vector>

#include "facefit/geometry/closest_point.h"
#include "facefit/geometry/sim3.h"
#include "facefit/mesh/mesh.h"
#include "facefit/pipeline/fit.h"

namespace facefit {

struct PoseRefineOptions {
  // Refinement rounds (probe fit + similarity), in [0, 20]; 0 keeps the pose. Default 0: each
  // round costs a probe fit, and two rounds lowered the mean vertex error from SICP's pose by
  // 8-17 % (configs/accurate.flags uses them).
  int rounds = 0;
  // Stages of the probe fits' annealing (same ks/kb range and iterations per stage as the final
  // fit), >= 1. Default 3.
  int probe_stages = 3;
  // Stop early when a round moves the template's vertices by less than this fraction of the
  // template size h on average (>= 0). Default 1e-3.
  double tolerance = 1e-3;

  // Throws InputError naming the field when a value is out of range.
  void Check() const;
};

struct PoseRefineResult {
  Sim3 scan_from_template;        // The refined pose.
  std::vector<Sim3> history;      // The pose after each round (history.size() rounds done).
  // Mean motion of the template's vertices per round (scan units).
  std::vector<double> vertex_motion;
  double seconds = 0.0;           // Wall time of the probe fits.
  // The probe fits' shell system (null without rounds), which the final fit reuses
  // (FitSession's system constructor) instead of building the same operators and symbolic
  // analysis again.
  std::shared_ptr<ShellSystem> system;
};

// The probe fits use `fit_options` with options.probe_stages stages and the closed-form solver
// (the probe only has to place the vertices; its solver does not change its minimiser), all on
// one shell system.
PoseRefineResult RefinePoseByFit(const Mesh& template_mesh, const SurfaceIndex& scan_index,
                                 const Sim3& scan_from_template, const ShellFitOptions& fit_options,
                                 const PoseRefineOptions& options);

// RefinePoseByFit, then the final fit from the refined pose, with one closest-point index of the
// scan for both. The index build counts as the fit's setup time, as in FitSession::Fit(const
// Mesh&). With options.rounds == 0 this is Fit() from `scan_from_template`, or from `rest_pose`
// when given (a stretched pose whose nearest similarity is scan_from_template; refinement
// rounds replace it by their similarity).
struct RefinedFitResult {
  PoseRefineResult refinement;
  FitResult fit;
  StretchedSimilarity rest_pose;  // The pose the final fit's rest shape was placed by.
};
RefinedFitResult RefineAndFit(const Mesh& template_mesh, const Mesh& scan,
                              const Sim3& scan_from_template, const ShellFitOptions& fit_options,
                              const PoseRefineOptions& options,
                              const StretchedSimilarity* rest_pose = nullptr);

}  // namespace facefit
