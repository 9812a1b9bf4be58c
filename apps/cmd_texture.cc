// facefit texture: texture reconstruction (eq. 6) and the atlas for a fit made earlier.

#include <gflags/gflags.h>

#include <cstdio>
#include <string>
#include <vector>

#include "apps/command.h"
#include "apps/flags_common.h"
#include "apps/flags_fit.h"
#include "apps/flags_texture.h"
#include "facefit/io/read_mesh.h"
#include "facefit/pipeline/fit.h"
#include "facefit/pipeline/schedule.h"
#include "facefit/pipeline/texture.h"
#include "facefit/util/errors.h"

DEFINE_string(
    fitted, "",
    "The fitted template (facefit fit's --out_mesh: template topology and UVs, "
    "the scan's frame and units). Unlike fit --texture_dir, which reuses the fit's "
    "factorisation on the aligned template, this rebuilds the shell system on the fitted "
    "surface (F.obj does not record the aligned template), takes the last stage's ks, kb, "
    "kc from the schedule flags and F.obj's size as h for the pair rules; the pairs are the "
    "fitted vertices' closest points under the same rules in both. Pass the fit's "
    "--flagfile for the same rules.");

namespace facefit::app {
namespace {

int RunTextureCommand(const std::vector<std::string>& positional) {
  if (!positional.empty())
    ThrowExpected("facefit texture", "flags only", "'" + positional[0] + "'");
  if (FLAGS_fitted.empty())
    ThrowExpected("--fitted", "a fitted mesh path (facefit fit's --out_mesh)", "nothing");
  if (FLAGS_scan.empty()) ThrowExpected("--scan", "the scan the fit was made on", "nothing");
  if (FLAGS_out_dir.empty()) ThrowExpected("--out_dir", "an output folder", "nothing");
  const TextureOptions texture_options = TextureOptionsFromFlags();
  const ShellFitOptions fit_options = ShellFitOptionsFromFlags();
  const Mesh fitted = ReadMesh(FLAGS_fitted);
  Mesh scan = ReadMesh(FLAGS_scan);
  ApplyScanUvFlags(&scan);
  const ScanAppearance appearance(scan, FLAGS_scan, texture_options);
  CheckTextureOutputs(FLAGS_out_dir, {FLAGS_fitted, FLAGS_scan}, scan);
  std::printf("facefit texture: fit %s (%d vertices), scan %s (%d vertices)\n",
              FLAGS_fitted.c_str(), fitted.num_vertices(), FLAGS_scan.c_str(), scan.num_vertices());
  // The fit's rest shape (the aligned template) is not in F.obj; the fitted surface stands in.
  FitSession session(fitted, Sim3::Identity(), fit_options);
  const SurfaceIndex scan_index(scan);
  const Pairs pairs = session.FindPairs(scan_index, Points::Zero(fitted.num_vertices(), 3));
  RunTexture(FLAGS_out_dir, fitted, pairs.status, appearance, scan_index,
             session.shell_system().get(), AnnealingSchedule(fit_options.schedule).back(),
             TextureRulesFrom(fit_options, session.template_size()), texture_options);
  return 0;
}

}  // namespace

FACEFIT_REGISTER_COMMAND(
    "texture",
    "Texture a fit made earlier: eq. 6 and the atlas in the template's UV layout (see --fitted for "
    "how it differs from fit --texture_dir)",
    "--fitted=F.obj --scan=S --out_dir=D [--atlas_size=1024] [--flagfile=the fit's flags]",
    {"cmd_texture.cc", "flags_texture.cc", "flags_fit.cc", "flags_loss.cc", "scan", "out_dir"},
    RunTextureCommand);

}  // namespace facefit::app
