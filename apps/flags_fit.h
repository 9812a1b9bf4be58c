#pragma once
// Flags of the shell fit (src/facefit/pipeline/fit.h), shared by every command that fits: list
// "flags_fit.cc" in a command's flags and call ShellFitOptionsFromFlags().
#include <gflags/gflags.h>

#include "facefit/pipeline/fit.h"
#include "facefit/pipeline/pose_refine.h"

DECLARE_string(energy);
DECLARE_string(solver);
DECLARE_string(shell_linear_solver);
DECLARE_string(shell_normalization);
DECLARE_string(shell_mass);
DECLARE_double(ks_start);
DECLARE_double(kb_start);
DECLARE_double(kc);
DECLARE_double(ks_end);
DECLARE_double(kb_end);
DECLARE_int32(stages);
DECLARE_int32(iterations_per_stage);
DECLARE_int32(anderson_depth);
DECLARE_double(fit_reject_normal_angle_deg);
DECLARE_bool(fit_reject_scan_boundary);
DECLARE_bool(fit_reject_template_boundary);
DECLARE_double(fit_max_distance);
DECLARE_double(fit_max_distance_median);
DECLARE_string(fit_rejection_refresh);
DECLARE_string(fit_loss);
DECLARE_double(fit_loss_scale);
DECLARE_int32(irls_iterations);
DECLARE_double(landmark_weight);
DECLARE_int32(refine_pose_rounds);
DECLARE_int32(refine_pose_probe_stages);
DECLARE_string(ceres_linear_solver);
DECLARE_string(ceres_trust_region);
DECLARE_string(ceres_preconditioner);
DECLARE_bool(ceres_dynamic_sparsity);
DECLARE_int32(ceres_threads);
DECLARE_int32(ceres_max_iterations);

namespace facefit::app {

// ShellFitOptions from the flags above; throws InputError naming the flag for a bad value or a
// contradiction (ks_end > ks_start, stages < 1, ...).
ShellFitOptions ShellFitOptionsFromFlags();
// PoseRefineOptions from --refine_pose_rounds and --refine_pose_probe_stages.
PoseRefineOptions PoseRefineOptionsFromFlags();
// --stretched_rest (ScanFitOptions::stretched_rest).
bool StretchedRestFromFlags();

}  // namespace facefit::app
