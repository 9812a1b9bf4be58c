#pragma once
// The robust-loss flags of the alignment (--loss, --loss_scale), shared by every command that
// aligns (facefit align, facefit fit): list "flags_loss.cc" in a command's flags. Their valid
// values come from the one loss table (solvers/ceres/loss_registry.h).
#include <gflags/gflags.h>

DECLARE_string(loss);
DECLARE_double(loss_scale);
