#pragma once
// Thin-shell template fitting (paper section 3.2, method.md sections 2, 6, 7): deform the aligned
// template onto the scan so that every template vertex lands on its anatomical place, holes
// filled and noise smoothed.
//
//   Fit(template, scan, scan_from_template, options) -> FitResult { fitted mesh, stage reports }
//
// 1. The template is moved into the scan's frame by scan_from_template (from Align); the shell
//    operators are computed there, once (solvers/closed_form/shell_system.h, normalised unit).
// 2. For every stage of the annealing schedule (schedule.h) and every iteration of the stage:
//    closest points on the scan surface from the current positions p + d, rejected when the
//    normals differ by more than max_normal_angle_deg, when the closest point lies on the scan's
//    boundary, when farther than the distance limits, or (optionally) at template boundary
//    vertices (correspond/pairs.h); then one minimisation of the shell energy (paper eq. 5 or the
//    variational form) over d, by the closed form (one sparse factorisation, three right-hand
//    sides; robust losses by iteratively reweighted least squares) or by Ceres.
// 3. Rejected vertices get no data term, so the regions the scan does not cover follow the
//    shell's smooth extension of what it does cover (method.md section 7).
//
// Units: positions in and out are in the scan's frame and units; every length option is a
// fraction of the template size h = RMS distance of the aligned template's vertices from their
// centroid (scan units), as in align.h, so no option assumes millimetres.

#include <Eigen/Core>
#include <memory>
#include <string>
#include <vector>

#include "facefit/correspond/pairs.h"
#include "facefit/geometry/closest_point.h"
#include "facefit/geometry/sim3.h"
#include "facefit/mesh/mesh.h"
#include "facefit/pipeline/schedule.h"
#include "solvers/ceres/shell_problem.h"
#include "solvers/closed_form/shell_system.h"

namespace facefit {

enum class FitSolver {
  kClosedForm,  // ShellSystem: sparse factorisation; robust losses by IRLS.
  kCeres,       // ShellProblem: Ceres trust region; robust losses natively.
};
// "closed_form" / "ceres"; the parser throws InputError naming `where`.
std::string FitSolverName(FitSolver solver);
FitSolver ParseFitSolver(const std::string& name, const std::string& where);

// When the fit's rejection rules (which pairs carry weight) are re-decided.
enum class RejectionRefresh {
  // Every iteration (the paper): each weight change alters the shell system's matrix, so every
  // iteration updates the factorisation (rank-one updates, ~0.3 ms per changed pair on the ICT
  // template; 100-300 pairs flip per iteration on a whole head).
  kEveryIteration,
  // At each stage's first iteration (and the fit's last one), so the other solves of a stage
  // reuse its factorisation unchanged: a vertex whose pair a later iteration rejects keeps its
  // position as its target (it stays put rather than being freed), one it accepts follows the
  // shell until the next stage.
  kEveryStage,
};
// "iteration" / "stage"; the parser throws InputError naming `where`.
std::string RejectionRefreshName(RejectionRefresh refresh);
RejectionRefresh ParseRejectionRefresh(const std::string& name, const std::string& where);

struct ShellFitOptions {
  // Energy, closed-form backend and CG settings (shell_system.h). Defaults: paper energy (eq. 5),
  // CHOLMOD supernodal.
  ShellSystemOptions shell;
  // Operator normalisation and mass (shell_system.h). Default: local edge-length normalisation.
  ShellOperatorOptions operators;
  // Annealing schedule (schedule.h). Default: ks 50 -> 1, kb 20 -> 1, kc 2.
  ScheduleOptions schedule;
  // Who minimises each iteration's energy. Default kClosedForm.
  FitSolver solver = FitSolver::kClosedForm;
  // Closed form without a loss: a stage keeps the last stage's factor as a preconditioner while
  // the coefficients stay within max_ratio of it, with cg_steps CG steps per iteration instead of
  // an exact solve (shell_system.h). Default max_ratio 8, cg_steps 1: the default schedule's five
  // stages factorise twice (at 5 x 5: a quarter less time, ~1 % more error; the three iterations
  // a stage this buys lower every error), and one step a kept iteration fits as well as two from
  // facefit's own pose at ~0.1 s less a fit (README, "Kept factors"). max_ratio 1 solves every
  // iteration exactly, as the paper and the Ceres twin do.
  FactorReuse factor_reuse = {/*max_ratio=*/8.0, /*cg_steps=*/1};
  // Closed form (CHOLMOD) without a loss: a stage that factorises is factorised during the stage
  // before it (ShellSystem::FactorizeAhead), on another thread when there are two or more
  // (MaxThreads()), so that its factorisation costs no wait. Default true.
  bool factorize_ahead = true;
  // Ceres settings for solver == kCeres. Defaults as in shell_problem.h.
  CeresShellOptions ceres;

  // Correspondence rejection (correspond/pairs.h). Reject when the angle between the template's
  // and the scan's normals is more than this (degrees, (0, 180]; 180 disables). Default 60.
  double max_normal_angle_deg = 60.0;
  // Reject pairs whose closest point lies on the scan's boundary (holes, outline). Default true.
  bool reject_scan_boundary = true;
  // Reject every template boundary vertex (outline, eye and mouth openings). Default false.
  bool reject_template_boundary = false;
  // Reject pairs farther than this fraction of the template size h (>= 0; 0 disables).
  // Default 0.1 (8 mm on an 80 mm face), the align default.
  double max_distance = 0.1;
  // Reject pairs farther than this multiple of the median accepted distance (>= 0; 0 disables).
  // Default 0.
  double max_distance_median_multiple = 0.0;
  // When the rejections are re-decided. Default kEveryStage: from SICP's pose as accurate as
  // every iteration or more (bench-fit, mean vertex error: synthetic 2.37 vs 2.45 mm, MeshMonk
  // 3.07 vs 3.09, ICT 0.805 vs 0.810, 3 cases each; 8 whole heads 3.81 vs 3.83), from the exact
  // pose within 0.04 mm but on whole heads (2.54 vs 2.45), at 13-25 % less fit time (20 % on
  // whole heads, whose iterations otherwise update the factorisation for 100-300 flipped pairs
  // each). configs/paper.flags keeps kEveryIteration.
  RejectionRefresh rejection_refresh = RejectionRefresh::kEveryStage;

  // Robust loss on the fit residuals |d_i - (c_i - p_i)|, a name of
  // solvers/ceres/loss_registry.h. Default "none" (the paper: w_i in {0, 1}).
  std::string loss = "none";
  // Where the loss bends, as a fraction of the template size h (> 0). Default 0.01.
  double loss_scale = 0.01;
  // Closed form with a robust loss: reweighted solves per fit iteration, >= 1. Default 3 (the
  // correspondences change every iteration anyway; the twin tests use many more).
  int irls_iterations = 3;
  // ... stopping early when the largest displacement change of a reweighted solve is below this
  // fraction of h (>= 0). Default 1e-6.
  double irls_tolerance = 1e-6;

  // Anderson acceleration of the fit iterations (anderson.h): extrapolate from this many past
  // iterations, keeping a step only when it lowers the closest-point energy; 0 disables (the
  // paper's plain iteration). In [0, 50]. Default 5 (with 5 x 5 iterations it lowered the mean
  // vertex error from 1.80 to 1.67 mm on synthetic faces and from 1.21 to 1.09 mm on MeshMonk's;
  // depths 3 and 10 did the same).
  int anderson_depth = 5;

  // Soft landmark constraints (a scan's landmarks with the template's landmark vertices, e.g.
  // BU-3DFE's .bnd and a vertex-index list): the fit term of template vertex
  // landmark_vertices[k] gains kc * landmark_weight * |p + d - landmark_positions.row(k)|^2
  // (scan frame and units), beside its closest-point pair. Default none.
  std::vector<int> landmark_vertices;
  Points landmark_positions;  // #landmark_vertices by 3.
  // Weight of a landmark relative to one accepted pair, >= 0. Default 10: a landmark vertex
  // follows its landmark ten times more than its closest point; the shell spreads the pull.
  double landmark_weight = 10.0;
  // Per-landmark weights (one per landmark vertex, >= 0) in place of landmark_weight, e.g. a
  // scan's landmarks beside tracking's smoothness targets; empty uses landmark_weight for all.
  // Default empty.
  std::vector<double> landmark_weights;

  // Warm start (tracking, a refit): positions (#V by 3, scan frame and units) the first
  // correspondences are searched from; empty starts from the aligned template. The shell's rest
  // shape stays the aligned template. Default empty.
  Points initial_positions;
  // Keep every stage's positions and distances in the result (for --save_stages). Default false.
  bool keep_stage_positions = false;

  // Throws InputError naming the field when a value is out of range.
  void Check() const;
};

struct StageReport {
  int stage = 0;  // 0-based.
  double ks = 0.0, kb = 0.0, kc = 0.0;
  int iterations = 0;
  // After the stage's last solve, fresh closest points from the new positions: RMS distance of
  // the accepted ones (scan units) and the fraction of template vertices accepted.
  double rms = 0.0;
  double accepted_fraction = 0.0;
  // The closest-point energy the iterations decrease, at the stage's final positions with the
  // pairs found from them (scan units squared): shell(d) + kc sum_i w_i rho(|p_i + d_i - c_i|^2)
  // (rho(s) = s without a robust loss), and its two parts.
  double energy = 0.0;
  double shell_energy = 0.0;
  double fit_energy = 0.0;
  double seconds = 0.0;            // Wall time of the stage.
  int solver_iterations = 0;       // Reweighted solves (closed form) or Ceres iterations.
  int rejected_accelerations = 0;  // Anderson steps replaced by the plain step.
  // Only with keep_stage_positions: positions (#V by 3, scan frame) and distance to the scan
  // surface of every vertex (#V, scan units).
  Points positions;
  Eigen::VectorXd distance;
};

struct FitResult {
  // Template topology and vertex order, template UVs and texture kept, positions in the scan's
  // frame and units (normals recomputed when the template had them).
  Mesh fitted;
  std::vector<StageReport> stages;
  // Final closest points from the fitted positions: per-vertex distance (#V, scan units; for
  // colour maps) and status (#V; accepted or why rejected).
  Eigen::VectorXd distance;
  std::vector<PairStatus> status;
  // The same for the starting positions, before any solve (the first correspondences).
  Eigen::VectorXd initial_distance;
  double initial_rms = 0.0;
  double initial_accepted_fraction = 0.0;
  double rms = 0.0;                // RMS distance of the accepted final pairs (scan units).
  double accepted_fraction = 0.0;  // Accepted final pairs / #V.
  double energy = 0.0;             // The last stage's energy (scan units squared).
  int iterations = 0;              // Fit iterations over all stages.
  double template_size = 0.0;      // h (scan units).
  // Wall times (seconds): the whole Fit including the session's one-time setup; the part spent on
  // setup (operators, the scan's closest-point index), on correspondences, and in the solver.
  double seconds = 0.0;
  double setup_seconds = 0.0;
  double pair_seconds = 0.0;
  double solve_seconds = 0.0;
  // Closed form only, the parts of solve_seconds: numeric factorisations, low-rank factor
  // updates, and triangular solves with the conjugate-gradient steps on a kept factor (0 with
  // Ceres).
  double factorization_seconds = 0.0;
  double update_seconds = 0.0;
  double triangular_solve_seconds = 0.0;
  std::string solver;        // "closed_form (cholmod)", "ceres (sparse_normal_cholesky, ...)".
  std::string energy_name;   // "paper" or "variational".
  std::string ceres_report;  // Ceres' FullReport() of the last solve (solver == kCeres).
  // The shell system on the aligned template; with the closed form it is factorised with the
  // last stage's coefficients and weights, ready for texture reconstruction (eq. 6: the same
  // matrix, new right-hand sides). With Ceres it holds the operators; call Factorize() first.
  std::shared_ptr<ShellSystem> shell_system;
  // The scan's closest-point index the fit searched, kept for the texture step (building it
  // costs more than that step on a 100k-point scan); null when the caller passed its own index.
  std::shared_ptr<const SurfaceIndex> scan_index;
};

// Built once per template pose: operators, shell system (pattern and symbolic analysis reused by
// every Fit). Fit several scans with it (tracking) or reuse its system (texture reconstruction).
class FitSession {
 public:
  // template_mesh: any units; scan_from_template maps it into the scan's frame. Throws
  // InputError for invalid options or a template without triangles or with area-less vertices.
  FitSession(const Mesh& template_mesh, const Sim3& scan_from_template,
             const ShellFitOptions& options);
  // The same, reusing `system` (another session's shell_system() on the same template with the
  // same options.shell and options.operators; null builds one): the operators are invariant to
  // the template's pose (a similarity), so pose-refinement rounds, tracked frames and a batch of
  // scans skip the setup (operators, their products, the symbolic analysis).
  FitSession(const Mesh& template_mesh, const Sim3& scan_from_template,
             const ShellFitOptions& options, std::shared_ptr<ShellSystem> system);
  // The same with a stretched pose (AlignResult::stretched): the rest shape is the template
  // stretched along its axes, another person's proportions, so the shell holds the face to
  // those instead of pulling it back to the template's. The operators stay the template's own
  // (a stretch keeps its Laplacian coordinates: L (P S') = (L P) S' for any linear map S), so
  // `system` may be any session's on the same template, as for a similarity.
  FitSession(const Mesh& template_mesh, const StretchedSimilarity& rest_pose,
             const ShellFitOptions& options, std::shared_ptr<ShellSystem> system);

  // Fits the template to `scan` (needs triangles). initial_positions (#V by 3, scan frame; may be
  // null) overrides options.initial_positions. Throws InputError when a part of the template
  // keeps no accepted pair (no scan near it).
  FitResult Fit(const Mesh& scan, const Points* initial_positions = nullptr);
  // The same with a prebuilt closest-point index of the scan.
  FitResult Fit(const SurfaceIndex& scan_index, const Points* initial_positions = nullptr);

  // The pairs Fit() finds at rest + displacements (#V by 3, scan frame): closest points with
  // the options' rejection rules. Lets a caller solve Fit()'s first linear problem itself
  // (facefit compare solves it with every backend). `nearby`: see facefit::FindPairs. With
  // stride > 1, the pairs of vertices 0, stride, 2 stride, ... only (normals still of the whole
  // deformed template): a cheaper sample of the misfit (tracking compares starts by it).
  Pairs FindPairs(const SurfaceIndex& scan_index, const Points& displacements,
                  NearbyTriangles* nearby = nullptr, int stride = 1) const;

  // The template in the scan's frame (the rest shape).
  const Mesh& aligned_template() const { return aligned_; }
  // h: RMS distance of the aligned template's vertices from their centroid (scan units).
  double template_size() const { return template_size_; }
  const std::shared_ptr<ShellSystem>& shell_system() const { return system_; }
  const ShellFitOptions& options() const { return options_; }

 private:
  Mesh template_;
  Mesh aligned_;
  ShellFitOptions options_;
  std::vector<bool> template_boundary_;
  double template_size_ = 0.0;
  double setup_seconds_ = 0.0;
  std::shared_ptr<ShellSystem> system_;
};

// FitSession(template_mesh, scan_from_template, options).Fit(scan).
FitResult Fit(const Mesh& template_mesh, const Mesh& scan, const Sim3& scan_from_template,
              const ShellFitOptions& options);

}  // namespace facefit
