#pragma once
// Flags and outputs of deformation transfer and rigs, shared by `transfer`, `rig` and `bench-transfer`: list
// "flags_transfer.cc" in a command's flags.
#include <gflags/gflags.h>

#include "facefit/io/gltf.h"
#include "facefit/pipeline/expressions.h"
#include "solvers/closed_form/deformation_transfer.h"

DECLARE_string(transfer_weights);
DECLARE_double(transfer_min_quality);
DECLARE_string(rig_unit);

namespace facefit::app {

// DeformationTransferOptions from --transfer_weights and --transfer_min_quality; throws
// InputError naming the flag for a bad value.
DeformationTransferOptions TransferOptionsFromFlags();

// glTF's metres per unit of the rig's coordinates, from --rig_unit.
double RigMetresPerUnitFromFlags();

// The one-line summary of a transfer: counts, setup and transfer times, expressions per second.
void PrintTransferRun(const TransferRun& run, int num_expressions, int num_vertices);

// A rig of `base` wearing each transferred expression, named by the set.
MorphRig MakeRig(const Mesh& base, const ExpressionSet& set, const TransferRun& run,
                 double metres_per_unit);

}  // namespace facefit::app
