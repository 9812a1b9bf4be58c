#pragma once
// Flags and outputs of texture reconstruction (eq. 6) and the atlas, shared by `fit
// --texture_dir`, `texture`, `demo` and `bench-texture`: list "flags_texture.cc" in a command's
// flags.
#include <gflags/gflags.h>

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "facefit/geometry/closest_point.h"
#include "facefit/pipeline/fit.h"
#include "facefit/pipeline/texture.h"
#include "facefit/render/report.h"

DECLARE_string(texture_dir);
DECLARE_int32(atlas_size);
DECLARE_double(atlas_sample_spacing);
DECLARE_string(texture_landmarks);
DECLARE_bool(scan_uv_v_down);

namespace facefit::app {

// TextureOptions from --atlas_size and --atlas_sample_spacing; throws InputError naming the flag.
TextureOptions TextureOptionsFromFlags();

// With --scan_uv_v_down, turns the scan's UVs from v-down (v = 0 at the image's top row, as
// glTF and DirectX store them) into facefit's v-up: v -> 1 - v.
void ApplyScanUvFlags(Mesh* scan);

// The atlas samples' rules from the fit's pair rules (lengths: fractions of the template size h,
// scan units).
TextureSampleRules TextureRulesFrom(const ShellFitOptions& options, double template_size);

// One texture step: eq. 6 on `system` with the last stage's coefficients
// `last`, the atlas; writes the outputs into `dir` and prints one summary line (and the
// warnings) unless `print` is false.
struct TextureRun {
  TextureResult result;
  std::vector<std::string> written;
  double write_seconds = 0.0;
};
TextureRun RunTexture(const std::string& dir, const Mesh& fitted,
                      const std::vector<PairStatus>& status, const ScanAppearance& appearance,
                      const SurfaceIndex& scan_index, ShellSystem* system,
                      const StageCoefficients& last, const TextureSampleRules& rules,
                      const TextureOptions& options, bool print = true);

// Counts and times of a run for a metrics JSON (`dir`: where its outputs went).
nlohmann::json TextureRunToJson(const TextureRun& run, const std::string& dir);

// Throws InputError when a file RunTexture writes into `dir` is one of `inputs` or the scan's
// texture image.
void CheckTextureOutputs(const std::string& dir, const std::vector<std::string>& inputs,
                         const Mesh& scan);

// RunTexture on a fit made in this process: its final pairs, its shell system (factorised with
// the last stage), its scan index (built from `scan` only when the fit kept none), the last
// stage's coefficients and `fit_options`' pair rules. `scan` is the mesh `appearance`
// describes. An empty `dir` writes no files.
TextureRun TextureOfFit(const std::string& dir, const FitResult& fit,
                        const ScanAppearance& appearance, const Mesh& scan,
                        const ShellFitOptions& fit_options, const TextureOptions& options,
                        bool print = true);

// The report's Texture section: the fit textured by its atlas (or coloured) and the scan textured,
// front view, the atlas with `landmark_vertices` (template indices; may be empty) drawn at their
// UVs, and the scan's own image. Pictures go to run_dir/figures/.
std::vector<Figure> MakeTextureFigures(const std::string& run_dir, const Mesh& fitted,
                                       const Mesh& scan, const TextureRun& run,
                                       const ScanAppearance& appearance,
                                       const std::vector<int>& landmark_vertices,
                                       const ViewFrame& frame, const PictureOptions& pictures);

// --texture_landmarks read (empty when unset).
std::vector<int> TextureLandmarksFromFlags(int num_vertices);

}  // namespace facefit::app
