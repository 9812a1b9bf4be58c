// facefit rig: a personal blendshape rig from one neutral scan. Aligns and fits the template
// (as `facefit fit` does, same flags), carries every expression made for the template onto the
// fit by deformation transfer, and writes one glTF 2.0 binary: the fitted neutral as the base
// mesh, each expression a named morph target, the template's UVs and, when the scan has colours
// or a texture, its texture baked into them (the atlas of pipeline/texture.h).

#include <gflags/gflags.h>

#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "apps/command.h"
#include "apps/flags_common.h"
#include "apps/flags_fit.h"
#include "apps/flags_report.h"
#include "apps/flags_sicp.h"
#include "apps/flags_texture.h"
#include "apps/flags_transfer.h"
#include "apps/run_report.h"
#include "facefit/io/gltf.h"
#include "facefit/io/read_mesh.h"
#include "facefit/pipeline/align.h"
#include "facefit/pipeline/expressions.h"
#include "facefit/pipeline/fit.h"
#include "facefit/pipeline/pose_refine.h"
#include "facefit/pipeline/texture.h"
#include "facefit/util/atomic_file.h"
#include "facefit/util/errors.h"

DEFINE_string(expressions, "",
              "Expressions made for --template: a folder (every mesh file in it, in name order) "
              "or a comma-separated list of files, each with the template's vertices and "
              "triangles; a morph target is named by its file's stem.");
DEFINE_string(out, "", "The rig: a glTF 2.0 binary (.glb), written atomically.");

namespace facefit::app {
namespace {

int RunRig(const std::vector<std::string>& positional) {
  if (!positional.empty()) ThrowExpected("facefit rig", "flags only", "'" + positional[0] + "'");
  if (FLAGS_template.empty()) ThrowExpected("--template", "a template mesh path", "nothing");
  if (FLAGS_scan.empty()) ThrowExpected("--scan", "a scan mesh path", "nothing");
  if (FLAGS_expressions.empty()) ThrowExpected("--expressions", "a folder or mesh files", "nothing");
  if (FLAGS_out.empty()) ThrowExpected("--out", "an output .glb path", "nothing");
  if (std::filesystem::path(FLAGS_out).extension() != ".glb") {
    ThrowExpected("--out", "a path ending in .glb", "'" + FLAGS_out + "'");
  }
  const std::vector<std::string> files = ExpressionFiles(FLAGS_expressions);
  std::vector<std::string> inputs = files;
  inputs.push_back(FLAGS_template);
  inputs.push_back(FLAGS_scan);
  CheckOutputIsNotInput(FLAGS_out, inputs);
  CheckOutputFolderExists(FLAGS_out);
  if (!FLAGS_out_mesh.empty()) {
    CheckOutputIsNotInput(FLAGS_out_mesh, inputs);
    MeshFormatOf(FLAGS_out_mesh);
    CheckOutputFolderExists(FLAGS_out_mesh);
  }
  const std::string run_dir = FLAGS_report ? ReportRunDir(FLAGS_out_dir, FLAGS_out) : "";
  if (FLAGS_report) CheckRunDirOutputs(run_dir, inputs);
  const ReportOptions report_options = ReportOptionsFromFlags();
  const DeformationTransferOptions transfer_options = TransferOptionsFromFlags();
  const double metres_per_unit = RigMetresPerUnitFromFlags();
  const ShellFitOptions fit_options = ShellFitOptionsFromFlags();
  const SicpOptions sicp_options = SicpOptionsFromFlags();
  const PoseRefineOptions refine_options = PoseRefineOptionsFromFlags();

  const Mesh template_mesh = ReadMesh(FLAGS_template);
  const ExpressionSet set = ReadExpressions(files, template_mesh, FLAGS_template);
  const TextureOptions texture_options = TextureOptionsFromFlags();
  Mesh scan = ReadMesh(FLAGS_scan);
  ApplyScanUvFlags(&scan);
  // The atlas is part of the rig whenever the scan can give one; --texture_dir asks for it (and
  // the texture files), so there a scan without colours is an error.
  std::unique_ptr<ScanAppearance> appearance;
  if (!FLAGS_texture_dir.empty()) {
    appearance = std::make_unique<ScanAppearance>(scan, FLAGS_scan, texture_options);
    CheckTextureOutputs(FLAGS_texture_dir, inputs, scan);
  } else if (scan.has_colors() || scan.has_uvs()) {
    try {
      appearance = std::make_unique<ScanAppearance>(scan, FLAGS_scan, texture_options);
    } catch (const InputError& error) {
      std::printf("rig: no texture: %s\n", error.what());
    }
  }
  std::printf("facefit rig: template %s (%d vertices, %zu expressions), scan %s (%d vertices)\n",
              FLAGS_template.c_str(), template_mesh.num_vertices(), set.names.size(),
              FLAGS_scan.c_str(), scan.num_vertices());

  AlignResult align = Align(template_mesh, scan, sicp_options);
  std::printf("alignment: SICP, %d iterations, scale %.6g, %.3f s%s\n", align.iterations,
              align.scan_from_template.scale, align.seconds, align.converged ? "" : " (not converged)");
  if (!align.warning.empty()) std::printf("alignment warning: %s\n", align.warning.c_str());
  const RefinedFitResult run =
      RefineAndFit(template_mesh, scan, align.scan_from_template, fit_options, refine_options);
  if (refine_options.rounds > 0) align.scan_from_template = run.refinement.scan_from_template;
  const FitResult& fit = run.fit;
  std::printf("fit: %d iterations, %.3f s, rms %.4g, %.1f%% paired\n", fit.iterations, fit.seconds,
              fit.rms, 100.0 * fit.accepted_fraction);
  const nlohmann::json verdict = VerdictJson(template_mesh, align, fit, /*print=*/true);

  const TransferRun transfer = TransferExpressions(template_mesh, set, fit.fitted, transfer_options);
  PrintTransferRun(transfer, static_cast<int>(set.shapes.size()), fit.fitted.num_vertices());
  MorphRig rig = MakeRig(fit.fitted, set, transfer, metres_per_unit);
  if (appearance != nullptr) {
    rig.texture =
        TextureOfFit(FLAGS_texture_dir, fit, *appearance, scan, fit_options, texture_options)
            .result.atlas;
  }
  WriteRigGlb(FLAGS_out, rig);
  std::printf("wrote %s (%zu morph targets)", FLAGS_out.c_str(), set.names.size());
  if (!FLAGS_out_mesh.empty()) {
    WriteMesh(FLAGS_out_mesh, fit.fitted);
    std::printf(", %s", FLAGS_out_mesh.c_str());
  }
  std::printf("\n");
  if (FLAGS_report) {
    // The report finds the rig through --out in flags.txt and gives it a slider per target.
    const RunSummary summary = WriteRunWithReport(run_dir, template_mesh, scan, align, &fit,
                                                  verdict, SetFlags(), report_options);
    std::printf("%s", FormatRunSummary(summary).c_str());
  }
  return 0;
}

}  // namespace

FACEFIT_REGISTER_COMMAND(
    "rig", "A personal blendshape rig (.glb) from one neutral scan: fit, then transfer",
    "--template=T.obj --scan=S.ply --expressions=DIR --out=R.glb [--out_mesh=F.obj] "
    "[--rig_unit=mm] [--texture_dir=D] [--report [--out_dir=D]] [fit flags]",
    {"cmd_rig.cc", "flags_transfer.cc", "flags_fit.cc", "flags_sicp.cc", "flags_loss.cc",
     "flags_texture.cc", "flags_report.cc", "template", "scan", "out_mesh", "out_dir"},
    RunRig);

}  // namespace facefit::app
