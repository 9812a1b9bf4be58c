// facefit transfer: carry expressions made for a source neutral onto a target of the same
// topology (a fitted face) by deformation transfer (method.md section 4), one factorisation for
// all of them. Writes one mesh per expression and, optionally, a glTF rig of them.

#include <gflags/gflags.h>

#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "apps/command.h"
#include "apps/flags_common.h"
#include "apps/flags_transfer.h"
#include "facefit/io/gltf.h"
#include "facefit/io/read_mesh.h"
#include "facefit/pipeline/expressions.h"
#include "facefit/util/atomic_file.h"
#include "facefit/util/errors.h"

DEFINE_string(source_neutral, "", "The neutral the expressions were made for (.obj, .ply, ...).");
DEFINE_string(source_expressions, "",
              "The expressions: a folder (every mesh file in it, in name order) or a comma-"
              "separated list of files; each has the source neutral's vertices and triangles. "
              "An output is named by its file's stem.");
DEFINE_string(target, "",
              "The face to carry them onto: the source's topology (a fit's output), any frame "
              "and unit.");
DEFINE_string(out_glb, "",
              "Also write a glTF 2.0 binary rig: the target as the base mesh, one named morph "
              "target per expression (extras.targetNames), the target's UVs. Optional.");

namespace facefit::app {

namespace {

int RunTransfer(const std::vector<std::string>& positional) {
  if (!positional.empty()) ThrowExpected("facefit transfer", "flags only", "'" + positional[0] + "'");
  if (FLAGS_source_neutral.empty()) ThrowExpected("--source_neutral", "a mesh path", "nothing");
  if (FLAGS_source_expressions.empty()) {
    ThrowExpected("--source_expressions", "a folder or comma-separated mesh files", "nothing");
  }
  if (FLAGS_target.empty()) ThrowExpected("--target", "a mesh path", "nothing");
  if (FLAGS_out_dir.empty()) ThrowExpected("--out_dir", "an output folder", "nothing");
  const DeformationTransferOptions options = TransferOptionsFromFlags();
  const double metres_per_unit = RigMetresPerUnitFromFlags();

  const std::vector<std::string> files = ExpressionFiles(FLAGS_source_expressions);
  std::vector<std::string> inputs = files;
  inputs.push_back(FLAGS_source_neutral);
  inputs.push_back(FLAGS_target);
  for (const std::string& file : files) {
    CheckOutputIsNotInput(
        (std::filesystem::path(FLAGS_out_dir) / (ExpressionName(file) + ".obj")).string(), inputs);
  }
  if (!FLAGS_out_glb.empty()) {
    CheckOutputIsNotInput(FLAGS_out_glb, inputs);
    CheckOutputFolderExists(FLAGS_out_glb);
  }

  const Mesh source_neutral = ReadMesh(FLAGS_source_neutral);
  const Mesh target = ReadMesh(FLAGS_target);
  CheckSameTopology(target, FLAGS_target, source_neutral, FLAGS_source_neutral);
  const ExpressionSet set = ReadExpressions(files, source_neutral, FLAGS_source_neutral);
  const TransferRun run = TransferExpressions(source_neutral, set, target, options);
  PrintTransferRun(run, static_cast<int>(set.shapes.size()), target.num_vertices());

  MakeDirectories(FLAGS_out_dir);
  Mesh out = target;
  out.normals.resize(0, 3);  // The target's normals do not fit the expression.
  for (size_t e = 0; e < set.names.size(); ++e) {
    out.positions = run.shapes[e];
    WriteMesh((std::filesystem::path(FLAGS_out_dir) / (set.names[e] + ".obj")).string(), out);
  }
  std::printf("wrote %zu meshes in %s", set.names.size(), FLAGS_out_dir.c_str());
  if (!FLAGS_out_glb.empty()) {
    WriteRigGlb(FLAGS_out_glb, MakeRig(target, set, run, metres_per_unit));
    std::printf(", %s", FLAGS_out_glb.c_str());
  }
  std::printf("\n");
  return 0;
}

}  // namespace

FACEFIT_REGISTER_COMMAND(
    "transfer", "Carry expressions onto a fitted face (deformation transfer)",
    "--source_neutral=N.obj --source_expressions=DIR_OR_FILES --target=F.obj --out_dir=D "
    "[--out_glb=R.glb [--rig_unit=mm]]",
    {"cmd_transfer.cc", "flags_transfer.cc", "out_dir"}, RunTransfer);

}  // namespace facefit::app
