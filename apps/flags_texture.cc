#include "apps/flags_texture.h"

#include <cstdio>
#include <filesystem>
#include <memory>
#include <sstream>

#include "facefit/io/landmarks.h"
#include "facefit/render/canvas.h"
#include "facefit/render/mesh_pictures.h"
#include "facefit/util/atomic_file.h"
#include "facefit/util/errors.h"
#include "facefit/util/stopwatch.h"

DEFINE_string(
    texture_dir, "",
    "fit: also reconstruct the texture (eq. 6, reusing the fit's factorisation) into this "
    "folder (created when missing): textured.obj + .mtl (UVs into the scan's image), "
    "atlas.png + atlas.obj + .mtl (the scan's texture in the template's UV layout), "
    "colors.ply (per-vertex colours). The scan needs vertex colours or UVs and an image. "
    "Optional.");
DEFINE_int32(atlas_size, 1024, "Side of the square texture atlas in texels, in [64, 8192].");
DEFINE_double(atlas_sample_spacing, 8.0,
              "Closest points on the scan are found on a lattice of this many texels inside each "
              "template UV triangle (the image is still sampled at every texel), in [1, 64].");
DEFINE_string(texture_landmarks, "",
              "Template vertex indices (one per line, e.g. ict-face/landmarks68.txt) drawn on the "
              "report's atlas picture, to see that eyes, brows and lips land on the layout's. "
              "Optional.");

DEFINE_bool(scan_uv_v_down, false,
            "The scan's texture coordinates have v pointing down (v = 0 at the image's top row, as "
            "glTF and DirectX store them, e.g. an OBJ converted from glTF such as the Lee "
            "Perry-Smith head), not OBJ's v up: flip them on load (v -> 1 - v). A texture that "
            "lands upside down on the face (lips on the chin, brows on the eyes) means this.");

namespace facefit::app {
namespace fs = std::filesystem;

void ApplyScanUvFlags(Mesh* scan) {
  if (FLAGS_scan_uv_v_down && scan->has_uvs())
    scan->uvs.col(1) = (1.0 - scan->uvs.col(1).array()).matrix();
}

TextureOptions TextureOptionsFromFlags() {
  TextureOptions options;
  options.atlas_size = FLAGS_atlas_size;
  options.atlas_sample_spacing = FLAGS_atlas_sample_spacing;
  try {
    options.Check();
  } catch (const InputError& error) {
    // The fields set here are named as their flags (atlas_size, ...): say they came from flags.
    throw InputError(std::string("--") + error.what());
  }
  return options;
}

TextureSampleRules TextureRulesFrom(const ShellFitOptions& options, double template_size) {
  TextureSampleRules rules;
  rules.max_distance = options.max_distance * template_size;
  rules.max_normal_angle_deg = options.max_normal_angle_deg;
  rules.reject_scan_boundary = options.reject_scan_boundary;
  return rules;
}

TextureRun RunTexture(const std::string& dir, const Mesh& fitted,
                      const std::vector<PairStatus>& status, const ScanAppearance& appearance,
                      const SurfaceIndex& scan_index, ShellSystem* system,
                      const StageCoefficients& last, const TextureSampleRules& rules,
                      const TextureOptions& options, bool print) {
  TextureRun run;
  run.result = ReconstructTexture(fitted, status, scan_index, appearance, system, last.ks, last.kb,
                                  last.kc, rules, options);
  const Stopwatch stopwatch;
  if (!dir.empty()) run.written = WriteTextureOutputs(dir, fitted, run.result, appearance);
  run.write_seconds = stopwatch.Seconds();
  const TextureResult& r = run.result;
  if (!print) return run;
  if (!r.warning.empty()) std::printf("texture warning: %s\n", r.warning.c_str());
  if (!r.atlas_warning.empty())
    std::printf("texture warning: no atlas: %s\n", r.atlas_warning.c_str());
  std::printf(
      "texture: %s, %d of %d vertices with a target, %d UV chart%s solved (%d of the scan's "
      "triangles straddle a seam); %.3f s (solve %.3f, atlas %.3f: %d samples, %.1f%% of the "
      "charts' texels from the scan)%s%s\n",
      appearance.has_image() ? "from the scan's image" : "from the scan's vertex colours",
      r.num_targets, fitted.num_vertices(), r.num_charts_solved,
      r.num_charts_solved == 1 ? "" : "s", appearance.num_straddling_triangles(), r.seconds,
      r.solve_seconds, r.atlas_seconds, r.atlas_samples, 100.0 * r.atlas_scan_fraction,
      dir.empty() ? "" : ", written to ", dir.c_str());
  return run;
}

TextureRun TextureOfFit(const std::string& dir, const FitResult& fit,
                        const ScanAppearance& appearance, const Mesh& scan,
                        const ShellFitOptions& fit_options, const TextureOptions& options,
                        bool print) {
  const std::shared_ptr<const SurfaceIndex> scan_index =
      fit.scan_index != nullptr ? fit.scan_index : std::make_shared<const SurfaceIndex>(scan);
  const StageReport& last = fit.stages.back();
  return RunTexture(dir, fit.fitted, fit.status, appearance, *scan_index, fit.shell_system.get(),
                    {last.ks, last.kb, last.kc, last.iterations},
                    TextureRulesFrom(fit_options, fit.template_size), options, print);
}

nlohmann::json TextureRunToJson(const TextureRun& run, const std::string& dir) {
  const TextureResult& r = run.result;
  nlohmann::json json = {{"dir", dir},
                         {"targets", r.num_targets},
                         {"charts_solved", r.num_charts_solved},
                         {"atlas_size", r.atlas.width},
                         {"atlas_samples", r.atlas_samples},
                         {"atlas_scan_fraction", r.atlas_scan_fraction},
                         {"seconds", r.seconds},
                         {"solve_seconds", r.solve_seconds},
                         {"atlas_seconds", r.atlas_seconds},
                         {"write_seconds", run.write_seconds},
                         {"files", run.written}};
  if (!r.warning.empty()) json["warning"] = r.warning;
  if (!r.atlas_warning.empty()) json["atlas_warning"] = r.atlas_warning;
  return json;
}

void CheckTextureOutputs(const std::string& dir, const std::vector<std::string>& inputs,
                         const Mesh& scan) {
  std::vector<std::string> all = inputs;
  if (!scan.texture_path.empty()) all.push_back(scan.texture_path);
  for (const char* name : {"textured.obj", "textured.mtl", "colors.ply", "atlas.png", "atlas.obj",
                           "atlas.mtl", "scan_texture.png"}) {
    CheckOutputIsNotInput((fs::path(dir) / name).string(), all);
  }
}

namespace {

// Box-filtered copy no wider or taller than `side` (report pictures stay small).
Image Shrink(const Image& image, int side) {
  const int factor = std::max(1, (std::max(image.width, image.height) + side - 1) / side);
  if (factor == 1 && image.channels == 3) return image;
  Image out(std::max(1, image.width / factor), std::max(1, image.height / factor), 3);
  for (int y = 0; y < out.height; ++y) {
    for (int x = 0; x < out.width; ++x) {
      double sum[3] = {0, 0, 0};
      for (int dy = 0; dy < factor; ++dy) {
        for (int dx = 0; dx < factor; ++dx) {
          const std::uint8_t* p = image.at(x * factor + dx, y * factor + dy);
          for (int k = 0; k < 3; ++k) sum[k] += p[image.channels >= 3 ? k : 0];
        }
      }
      for (int k = 0; k < 3; ++k)
        out.at(x, y)[k] = static_cast<std::uint8_t>(sum[k] / (factor * factor) + 0.5);
    }
  }
  return out;
}

}  // namespace

std::vector<Figure> MakeTextureFigures(const std::string& run_dir, const Mesh& fitted,
                                       const Mesh& scan, const TextureRun& run,
                                       const ScanAppearance& appearance,
                                       const std::vector<int>& landmark_vertices,
                                       const ViewFrame& frame, const PictureOptions& pictures) {
  const TextureResult& r = run.result;
  MakeDirectories((fs::path(run_dir) / "figures").string());
  const auto save = [&](const std::string& name, const Image& image) {
    WritePng((fs::path(run_dir) / name).string(), image);
    return name;
  };
  Figure figure;
  figure.section = "Texture";
  figure.title = "Texture reconstruction (eq. 6) and the atlas in the template's UV layout";
  Mesh plain_scan = scan;
  plain_scan.normals.resize(0, 3);
  if (appearance.has_image()) {
    figure.images.push_back(
        save("figures/texture_scan.png",
             TexturedPicture(plain_scan, appearance.image(), frame, View::kFront, pictures)));
  } else {
    figure.images.push_back(save("figures/texture_scan.png",
                                 ShadedPicture(plain_scan, frame, View::kFront, pictures, true)));
  }
  if (!r.atlas.empty()) {
    figure.images.push_back(save("figures/texture_fit_atlas.png",
                                 TexturedPicture(fitted, r.atlas, frame, View::kFront, pictures)));
    figure.images.push_back(
        save("figures/texture_fit_three_quarter.png",
             TexturedPicture(fitted, r.atlas, frame, View::kThreeQuarter, pictures)));
  } else {
    Mesh colored = fitted;
    colored.colors = r.colors;
    figure.images.push_back(save("figures/texture_fit_colors.png",
                                 ShadedPicture(colored, frame, View::kFront, pictures, true)));
  }
  std::ostringstream caption;
  caption.precision(3);
  caption << "The scan as captured; the fit textured by its atlas, front and three-quarter. "
          << r.num_targets << " of " << fitted.num_vertices()
          << " template vertices took a colour from the scan ("
          << (appearance.has_image() ? "its image" : "its vertex colours")
          << "); the others are filled by the shell "
          << "terms of eq. 6. " << 100.0 * r.atlas_scan_fraction
          << " % of the atlas's chart texels were sampled from the "
          << "scan. Texture step " << r.seconds << " s.";
  figure.caption = caption.str();

  std::vector<Figure> figures = {figure};
  if (!r.atlas.empty()) {
    Figure layout;
    layout.section = "Texture";
    layout.title = "The atlas (atlas.png) beside the scan's own texture";
    Image atlas = Shrink(r.atlas, 512);
    const std::vector<int> vertex_uv = FirstCornerUvs(fitted);
    for (int v : landmark_vertices) {
      if (vertex_uv[v] < 0) continue;
      DrawDisc(&atlas, fitted.uvs(vertex_uv[v], 0) * atlas.width,
               (1.0 - fitted.uvs(vertex_uv[v], 1)) * atlas.height, 3.0, Rgb(0.1, 0.9, 0.2));
    }
    layout.images.push_back(save("figures/texture_atlas.png", atlas));
    if (appearance.has_image())
      layout.images.push_back(
          save("figures/texture_scan_image.png", Shrink(appearance.image(), 512)));
    layout.caption = landmark_vertices.empty()
                         ? "Every fit of this template shares this layout, so atlases of different "
                           "people line up texel by texel."
                         : "Green: the template's landmarks at their UVs; the scan's eyes, brows "
                           "and lips must lie under "
                           "the template's eye, brow and lip landmarks. Every fit of this template "
                           "shares this layout.";
    figures.push_back(layout);
  }
  return figures;
}

std::vector<int> TextureLandmarksFromFlags(int num_vertices) {
  if (FLAGS_texture_landmarks.empty()) return {};
  std::vector<int> vertices = ReadVertexIndexList(FLAGS_texture_landmarks);
  CheckIndicesInRange(vertices, num_vertices, FLAGS_texture_landmarks);
  return vertices;
}

}  // namespace facefit::app
