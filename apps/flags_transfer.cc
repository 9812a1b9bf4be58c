#include "apps/flags_transfer.h"

#include <cstdio>

#include "facefit/util/errors.h"

DEFINE_string(transfer_weights, "area",
              "Weight of each triangle's deformation-gradient term: area (its area on the target; "
              "tiny triangles weigh what they cover) or uniform (Sumner and Popovic's sum).");
DEFINE_double(transfer_min_quality, 1e-6,
              "Triangles with |e1 x e2| / longest edge^2 below this (0.87 for an equilateral) on "
              "the source neutral or the target are left out of the transfer: a sliver's gradient "
              "is noise. In [0, 0.5).");
DEFINE_string(rig_unit, "mm",
              "Unit of the rig's coordinates (the target's, i.e. the scan's): mm, cm or m. The "
              ".glb keeps the numbers and scales its node to glTF's metres, so the rig opens at "
              "its true size in Blender and three.js.");

namespace facefit::app {

DeformationTransferOptions TransferOptionsFromFlags() {
  DeformationTransferOptions options;
  if (FLAGS_transfer_weights == "area") {
    options.area_weighted = true;
  } else if (FLAGS_transfer_weights == "uniform") {
    options.area_weighted = false;
  } else {
    ThrowExpected("--transfer_weights", "area|uniform", "'" + FLAGS_transfer_weights + "'");
  }
  options.min_triangle_quality = FLAGS_transfer_min_quality;
  if (!(options.min_triangle_quality >= 0.0 && options.min_triangle_quality < 0.5)) {
    ThrowExpected("--transfer_min_quality", "a value in [0, 0.5)",
                  std::to_string(FLAGS_transfer_min_quality));
  }
  return options;
}

double RigMetresPerUnitFromFlags() {
  if (FLAGS_rig_unit == "mm") return 0.001;
  if (FLAGS_rig_unit == "cm") return 0.01;
  if (FLAGS_rig_unit == "m") return 1.0;
  ThrowExpected("--rig_unit", "mm|cm|m", "'" + FLAGS_rig_unit + "'");
}

void PrintTransferRun(const TransferRun& run, int num_expressions, int num_vertices) {
  std::printf(
      "transfer: %d expressions onto %d vertices (%d triangles in the energy, %d slivers left "
      "out, %d component%s): setup %.3f s, transfer %.3f s (%.0f expressions/s)\n",
      num_expressions, num_vertices, run.kept_triangles, run.skipped_triangles, run.components,
      run.components == 1 ? "" : "s", run.setup_seconds, run.transfer_seconds,
      run.transfer_seconds > 0.0 ? num_expressions / run.transfer_seconds : 0.0);
}

MorphRig MakeRig(const Mesh& base, const ExpressionSet& set, const TransferRun& run,
                 double metres_per_unit) {
  MorphRig rig;
  rig.base = base;
  rig.target_names = set.names;
  rig.targets = run.shapes;
  rig.metres_per_unit = metres_per_unit;
  return rig;
}

}  // namespace facefit::app
