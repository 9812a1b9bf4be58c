#pragma once
// The annealing schedule of the shell fit (paper section 3.2): start stiff (ks = 50, kb = 20,
// kc = 2), so the first, poor closest-point correspondences cannot tear the template, then lower
// ks and kb geometrically toward their final values, re-finding correspondences at every
// iteration. Stage k of n uses
//
//   ks_k = ks_start (ks_end / ks_start)^(k / (n - 1)),  likewise kb;  kc fixed,
//
// so the first stage has the start values and the last the end values; a single stage (n = 1)
// uses the end values (a plain one-shot fit at the final stiffness).
// The coefficients are dimensionless: see solvers/closed_form/shell_system.h for the unit.

#include <vector>

namespace facefit {

struct ScheduleOptions {
  // Stretch coefficient of the first and the last stage; 0 < ks_end <= ks_start. Defaults 50
  // and 1 (the paper).
  double ks_start = 50.0;
  double ks_end = 1.0;
  // Bend coefficient of the first and the last stage; 0 < kb_end <= kb_start, or both 0 (no
  // bending). Defaults 20 and 1 (the paper).
  double kb_start = 20.0;
  double kb_end = 1.0;
  // Fit coefficient of every stage, > 0. Default 2 (the paper).
  double kc = 2.0;
  // Number of stages, in [1, 1000]. Default 5 (the paper's; configs/paper.flags).
  int stages = 5;
  // Fit iterations (correspondences re-found, then one shell solve) per stage on average (see
  // iteration_taper), in [1, 1000].
  // Default 8 (the paper: 5): the fit converges like ICP, and iterations within a stage lower
  // the vertex error more than stages do (README, "Kept factors"); with ShellFitOptions' kept
  // factors 5 x 8 costs what 5 x 5 with exact solves did.
  int iterations_per_stage = 8;
  // Moves iterations from the soft stages to the stiff ones, in [0, 1): stage k of n gets
  // round(N (1 + taper (1 - 2 k / (n - 1)))) iterations (at least 1), N = iterations_per_stage,
  // so the total stays about n N. Default 0.5 (5 x 8: 12, 10, 8, 6, 4): a stiff stage's
  // closest-point iterations still slide the whole template into place when a uniform schedule
  // moves on, and what it leaves the softer stages keep as tangential error (README, "The
  // tapered schedule"). 0 gives every stage N, as the paper (configs/paper.flags).
  double iteration_taper = 0.5;

  // The first stage's stretch coefficient over the last's, >= 1 once Check() passes.
  double stiffness_ratio() const { return ks_start / ks_end; }

  // Throws InputError naming the field when a value is out of range or contradicts another
  // (ks_end > ks_start, ...).
  void Check() const;
};

struct StageCoefficients {
  double ks = 0.0;
  double kb = 0.0;
  double kc = 0.0;
  int iterations = 0;
};

// One entry per stage, in order. Calls options.Check().
std::vector<StageCoefficients> AnnealingSchedule(const ScheduleOptions& options);

}  // namespace facefit
