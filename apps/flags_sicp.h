#pragma once
// Flags of the SICP alignment (src/facefit/pipeline/align.h), shared by every command that
// aligns: list "flags_sicp.cc", "flags_loss.cc" and "solver" (defined in flags_fit.cc, shared
// with the shell fit) in a command's flags and call SicpOptionsFromFlags().
#include <gflags/gflags.h>

#include "facefit/pipeline/align.h"

DECLARE_string(init);
DECLARE_double(init_max_rotation_deg);
DECLARE_bool(estimate_scale);
DECLARE_string(residual);
DECLARE_int32(max_iterations);
DECLARE_double(tolerance);
DECLARE_string(scale_bounds);
DECLARE_double(trim_fraction);
DECLARE_double(reject_normal_angle_deg);
DECLARE_bool(reject_boundary);
DECLARE_double(reject_distance);
DECLARE_bool(symmetric);
DECLARE_bool(mirror);
DECLARE_bool(stretch);
DECLARE_double(stretch_max_ratio);
DECLARE_int32(stretch_sample);
DECLARE_int32(sample);

namespace facefit::app {

// SicpOptions from the flags above, --solver, --loss, --loss_scale and --seed; throws InputError
// naming the flag for a bad value (through SicpOptions::Check()).
SicpOptions SicpOptionsFromFlags();

}  // namespace facefit::app
