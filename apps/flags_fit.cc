// Flags of the shell fit; see flags_fit.h. Every default equals ShellFitOptions' default.
#include "apps/flags_fit.h"

#include <glog/logging.h>

#include <string>

#include "facefit/util/errors.h"
#include "solvers/ceres/loss_registry.h"

DEFINE_string(energy, "paper",
              "Shell energy. Options are: paper|variational (paper: eq. 5, ||(-ks L + kb L^2) "
              "d||^2 + fit; variational: membrane ks d'(-C)d + thin plate kb d'CM^-1Cd + fit).");
DEFINE_string(solver, "closed_form",
              "Solver of the shell fit's iterations and of the alignment's similarity steps "
              "(shared with flags_sicp.cc). Options are: closed_form|ceres.");
DEFINE_string(shell_linear_solver, "cholmod",
              "Closed-form backend. Options are: cholmod|ldlt|cg (cholmod: supernodal, updated "
              "in place when few pair weights change; ldlt: Eigen SimplicialLDLT; cg: conjugate "
              "gradients).");
DEFINE_string(shell_normalization, "local",
              "Unit of the shell operators. Options are: local|mean_edge (local: every vertex's "
              "area in units of its own edge length, well conditioned on any template; "
              "mean_edge: the template scaled to unit mean edge length, as the prototype of "
              "method.md section 8).");
DEFINE_string(shell_mass, "voronoi",
              "Lumped mass for --shell_normalization=mean_edge. Options are: voronoi|barycentric.");
DEFINE_double(ks_start, 50.0, "Stretch coefficient of the first stage (> 0, >= --ks_end).");
DEFINE_double(kb_start, 20.0,
              "Bend coefficient of the first stage (> 0, >= --kb_end; or 0 with --kb_end=0).");
DEFINE_double(kc, 2.0, "Fit coefficient of every stage (> 0).");
DEFINE_double(ks_end, 1.0, "Stretch coefficient of the last stage (> 0, <= --ks_start).");
DEFINE_double(kb_end, 1.0, "Bend coefficient of the last stage (>= 0, <= --kb_start).");
DEFINE_int32(stages, 5,
             "Annealing stages (1..1000); ks and kb decrease geometrically from start to end.");
DEFINE_int32(iterations_per_stage, 8,
             "Fit iterations per stage (1..1000): closest points re-found, then one solve.");
DEFINE_double(iteration_taper, 0.5,
              "Moves fit iterations from the soft stages to the stiff ones, in [0, 1): stage k of "
              "n gets round(N (1 + taper (1 - 2k / (n - 1)))), N = --iterations_per_stage, so "
              "the total stays about n N (0.5 with 5 x 8: 12, 10, 8, 6, 4; 0: N every stage, as "
              "the paper).");
DEFINE_double(fit_factor_reuse_ratio, 8.0,
              "Closed form without a loss: a stage whose ks, kb and kc are all within this ratio "
              "of the last factorised stage's keeps that factor as the preconditioner of "
              "--fit_factor_reuse_cg_steps conjugate-gradient steps per iteration instead of "
              "refactorising (>= 1; the default 8 factorises twice in the default schedule; 1 "
              "refactorises at every stage and solves exactly, as the paper and the Ceres twin "
              "do).");
DEFINE_int32(fit_factor_reuse_cg_steps, 1,
             "Conjugate-gradient steps per fit iteration on a kept factor (>= 1); see "
             "--fit_factor_reuse_ratio.");
DEFINE_bool(fit_factorize_ahead, true,
            "Closed form without a loss: factorise a stage's matrix during the stage before it, "
            "on another thread when there are 2+ cores, so that it costs no wait (true|false).");
DEFINE_int32(anderson_depth, 5,
             "Anderson acceleration of the fit iterations: extrapolate from this many past "
             "iterations, a step kept only when it lowers the fit energy (0..50; 0 disables, the "
             "paper's plain iteration).");
DEFINE_double(fit_reject_normal_angle_deg, 60.0,
              "Reject fit pairs whose template and scan normals differ by more than this "
              "(degrees, (0, 180]; 180 disables).");
DEFINE_bool(fit_reject_scan_boundary, true,
            "Reject fit pairs whose closest point lies on the scan's boundary (holes, outline).");
DEFINE_bool(fit_reject_template_boundary, false,
            "Reject fit pairs at the template's boundary vertices (outline, eye and mouth "
            "openings).");
DEFINE_double(fit_max_distance, 0.1,
              "Reject fit pairs farther than this fraction of the template size (RMS radius of "
              "the aligned template; >= 0, 0 disables).");
DEFINE_double(fit_max_distance_median, 0.0,
              "Reject fit pairs farther than this multiple of the median accepted distance "
              "(>= 0, 0 disables).");
DEFINE_string(fit_rejection_refresh, "stage",
              "When the fit's rejection rules are re-decided. Options are: stage (at each "
              "stage's first iteration, so the stage's solves reuse one factorisation; later "
              "rejections hold their vertex in place)|iteration (every iteration, the paper).");

#define FACEFIT_FIT_LOSS_BAR_NAME(name, description, factory) "|" #name
static constexpr auto kFitLossHelp = facefit::internal::JoinDroppingFirst(
    "Robust loss on the fit residuals |d_i - (c_i - p_i)| (the alignment has its own --loss). "
    "Options are: ",
    FACEFIT_LOSS_TABLE(FACEFIT_FIT_LOSS_BAR_NAME));
#undef FACEFIT_FIT_LOSS_BAR_NAME
DEFINE_string(fit_loss, "none", kFitLossHelp.data());
DEFINE_double(fit_loss_scale, 0.01,
              "Where --fit_loss bends, as a fraction of the template size (> 0).");
DEFINE_int32(irls_iterations, 3,
             "Closed form with a robust --fit_loss: reweighted solves per fit iteration (>= 1).");
DEFINE_double(landmark_weight, 10.0,
              "Weight of each landmark (fit --scan_landmarks) relative to one accepted "
              "closest-point pair (>= 0).");
DEFINE_int32(refine_pose_rounds, 0,
             "Re-estimate the alignment from probe fits before the fit (pipeline/pose_refine.h): "
             "rounds in [0, 20]; 0 fits from the alignment as it is.");
DEFINE_bool(stretched_rest, false,
            "Fit from the alignment's stretched pose (--stretch): the shell's rest shape is the "
            "template with the face's proportions, not its nearest similarity (true|false; "
            "better on whole heads, worse on face-only scans: README, 'The stretched template as "
            "the fit's rest shape').");
DEFINE_int32(refine_pose_probe_stages, 3,
             "Annealing stages of each pose-refinement probe fit (>= 1).");
DEFINE_string(ceres_linear_solver, "sparse_normal_cholesky",
              "--solver=ceres: linear solver. Options are: sparse_normal_cholesky|cgnr|"
              "iterative_schur|sparse_schur|dense_qr|dense_normal_cholesky (dense ones up to "
              "2000 template vertices).");
DEFINE_string(ceres_trust_region, "levenberg_marquardt",
              "--solver=ceres: trust-region strategy. Options are: levenberg_marquardt|dogleg.");
DEFINE_string(ceres_preconditioner, "jacobi",
              "--solver=ceres with cgnr or iterative_schur: preconditioner. Options are: "
              "identity|jacobi|schur_jacobi.");
DEFINE_bool(ceres_dynamic_sparsity, true,
            "--solver=ceres with sparse_normal_cholesky: factorise the Jacobian's scalar pattern, "
            "where x, y and z decouple (true|false).");
DEFINE_int32(ceres_threads, 2, "--solver=ceres: threads (>= 1).");
DEFINE_int32(ceres_max_iterations, 100,
             "--solver=ceres: most trust-region iterations per fit iteration (>= 1).");

namespace facefit::app {
namespace {

MassType ParseMass(const std::string& name) {
  if (name == "voronoi") return MassType::kVoronoi;
  if (name == "barycentric") return MassType::kBarycentric;
  ThrowExpected("--shell_mass", "one of voronoi|barycentric", "'" + name + "'");
}

}  // namespace

ShellFitOptions ShellFitOptionsFromFlags() {
  ShellFitOptions options;
  options.shell.energy = ParseShellEnergy(FLAGS_energy, "--energy");
  options.solver = ParseFitSolver(FLAGS_solver, "--solver");
  options.shell.linear_solver =
      ParseShellLinearSolver(FLAGS_shell_linear_solver, "--shell_linear_solver");
  options.operators.normalization =
      ParseShellNormalization(FLAGS_shell_normalization, "--shell_normalization");
  options.operators.mass_type = ParseMass(FLAGS_shell_mass);
  options.schedule.ks_start = FLAGS_ks_start;
  options.schedule.kb_start = FLAGS_kb_start;
  options.schedule.kc = FLAGS_kc;
  options.schedule.ks_end = FLAGS_ks_end;
  options.schedule.kb_end = FLAGS_kb_end;
  options.schedule.stages = FLAGS_stages;
  options.schedule.iterations_per_stage = FLAGS_iterations_per_stage;
  options.schedule.iteration_taper = FLAGS_iteration_taper;
  options.factor_reuse.max_ratio = FLAGS_fit_factor_reuse_ratio;
  options.factor_reuse.cg_steps = FLAGS_fit_factor_reuse_cg_steps;
  options.factorize_ahead = FLAGS_fit_factorize_ahead;
  options.anderson_depth = FLAGS_anderson_depth;
  options.max_normal_angle_deg = FLAGS_fit_reject_normal_angle_deg;
  options.reject_scan_boundary = FLAGS_fit_reject_scan_boundary;
  options.reject_template_boundary = FLAGS_fit_reject_template_boundary;
  options.max_distance = FLAGS_fit_max_distance;
  options.max_distance_median_multiple = FLAGS_fit_max_distance_median;
  options.rejection_refresh =
      ParseRejectionRefresh(FLAGS_fit_rejection_refresh, "--fit_rejection_refresh");
  options.loss = FLAGS_fit_loss;
  options.loss_scale = FLAGS_fit_loss_scale;
  options.irls_iterations = FLAGS_irls_iterations;
  options.landmark_weight = FLAGS_landmark_weight;
  options.ceres.linear_solver =
      ParseCeresLinearSolver(FLAGS_ceres_linear_solver, "--ceres_linear_solver");
  options.ceres.trust_region =
      ParseCeresTrustRegion(FLAGS_ceres_trust_region, "--ceres_trust_region");
  options.ceres.preconditioner =
      ParseCeresPreconditioner(FLAGS_ceres_preconditioner, "--ceres_preconditioner");
  options.ceres.num_threads = FLAGS_ceres_threads;
  options.ceres.dynamic_sparsity = FLAGS_ceres_dynamic_sparsity;
  options.ceres.max_iterations = FLAGS_ceres_max_iterations;
  options.ceres.progress_to_stdout = VLOG_IS_ON(2);
  try {
    options.Check();
  } catch (const InputError& error) {
    // Field names equal flag names (ks_end, stages, ...); say they came from flags.
    throw InputError(std::string("fit flags: ") + error.what());
  }
  return options;
}

bool StretchedRestFromFlags() { return FLAGS_stretched_rest; }

PoseRefineOptions PoseRefineOptionsFromFlags() {
  PoseRefineOptions options;
  options.rounds = FLAGS_refine_pose_rounds;
  options.probe_stages = FLAGS_refine_pose_probe_stages;
  try {
    options.Check();
  } catch (const InputError& error) {
    throw InputError(std::string("--refine_pose_rounds / --refine_pose_probe_stages: ") +
                     error.what());
  }
  return options;
}

}  // namespace facefit::app
