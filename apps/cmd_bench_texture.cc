// facefit bench-texture: texture reconstruction (eq. 6) and the atlas measured three ways.
//   synthetic  synth-scan faces with known colour (the procedural skin, ground_truth.ply's
//              colours and ground_truth_texture.png in the template's UV layout), written as OBJ
//              + MTL + PNG (the image path) and as PLY (vertex colours), with and without holes;
//              fitted with the fit flags from the true pose (the texture step's own error, which
//              the goals judge) and from facefit's alignment (a misaligned fit puts colours
//              where it puts vertices), then textured. Per case: the fit's mean
//              vertex error (mm; a colour lands where the fit puts its vertex), the per-vertex
//              colour error (mean absolute over R, G, B, 0-255) on the vertices the scan measured
//              and on all, the atlas PSNR against the true texture inside the template triangles
//              whose three vertices the scan measured, and the texture step's time as a fraction
//              of the align + fit time of the same case.
//   speed      the ICT template (9.4k vertices) on a ~100k-point scan of the ICT face (shared
//              data): align + fit, then the texture step with a 1024 atlas, its compute and write
//              times against the fit's.
//   real       the ICT template fitted onto the Lee Perry-Smith head (shared data: a
//              photogrammetry scan with a JPEG texture), its atlas baked; mean atlas colour at
//              the template's 68 landmarks by group against the skin beside them: brows darker
//              than the forehead, eyes darker than the cheeks, lips redder than the forehead, if
//              the scan's features landed on the template's.
//              The run's report (with the atlas and the landmarks drawn on it) goes to
//              --bench_texture_out_dir.

#include <gflags/gflags.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "apps/command.h"
#include "apps/flags_common.h"
#include "apps/flags_fit.h"
#include "apps/flags_report.h"
#include "apps/flags_sicp.h"
#include "apps/flags_texture.h"
#include "apps/run_report.h"
#include "facefit/io/landmarks.h"
#include "facefit/io/read_mesh.h"
#include "facefit/pipeline/align.h"
#include "facefit/pipeline/fit.h"
#include "facefit/pipeline/texture.h"
#include "facefit/synth/face_model.h"
#include "facefit/synth/synth_case.h"
#include "facefit/util/atomic_file.h"
#include "facefit/util/errors.h"
#include "facefit/util/stopwatch.h"

DEFINE_int32(bench_texture_cases, 3,
             "Synthetic faces (seeds 1..N), each in 4 variants, in [1, 50].");
DEFINE_string(bench_texture_sets, "synthetic,speed,real",
              "Sections to run, comma-separated: synthetic, speed, real (speed and real need the "
              "shared data).");
DEFINE_string(bench_texture_data_dir, "../shared/data",
              "Folder holding ict-face/ and lee-perry-smith/.");
DEFINE_string(bench_texture_out_dir, "bench_texture_out",
              "Scratch folder for the cases and the real scan's run directory with its report.");

namespace facefit::app {
namespace {
namespace fs = std::filesystem;

constexpr double kColorGoal = 3.0;  // Mean colour error on measured vertices, of 255.
constexpr double kPsnrGoal = 30.0;  // Atlas PSNR inside the covered charts, dB.
constexpr double kTimeGoal = 0.10;  // Texture step / fit time on a 100k-point scan.

std::string DataPath(const std::string& relative) {
  return DataPathIn(FLAGS_bench_texture_data_dir, "--bench_texture_data_dir", relative);
}

// Align with the SICP flags and fit with the fit flags, timed.
struct TimedFit {
  AlignResult align;
  FitResult fit;
  double seconds = 0.0;
};

// `exact_pose` (may be null) replaces the alignment, as fit --transform does.
TimedFit AlignAndFit(const Mesh& template_mesh, const Mesh& scan, const ShellFitOptions& options,
                     const Sim3* exact_pose = nullptr) {
  TimedFit out;
  const Stopwatch stopwatch;
  if (exact_pose != nullptr) {
    out.align.scan_from_template = out.align.initial_scan_from_template = *exact_pose;
    out.align.converged = true;
  } else {
    out.align = Align(template_mesh, scan, SicpOptionsFromFlags());
  }
  out.fit = Fit(template_mesh, scan, out.align.scan_from_template, options);
  out.seconds = stopwatch.Seconds();
  return out;
}

bool RunSynthetic(const ShellFitOptions& options) {
  std::printf(
      "synthetic: synth-scan faces (procedural skin), fitted from the true pose (the texture "
      "step's own "
      "error; the goals) and from facefit's alignment (what a user gets), atlas at the true "
      "texture's size\n");
  std::printf("%-8s %-6s %-5s %-5s %8s %6s %7s %9s %9s %9s %8s %8s %8s\n", "case", "source",
              "holes", "pose", "scan_pts", "meas%", "fit_mm", "col_meas", "col_all", "psnr_dB",
              "fit_s", "tex_s", "tex/fit");
  const FaceModel model;
  const int n = model.num_vertices();
  std::vector<double> measured_errors, psnrs, ratios;
  for (int k = 0; k < FLAGS_bench_texture_cases; ++k) {
    const std::uint64_t seed = 1 + k;
    for (const bool holes : {true, false}) {
      CaseOptions case_options;
      if (!holes) case_options.scanner.hole_count = 0;
      const ScanCase scan_case = MakeSynthScanCase(model, SynthFaceOptions(), case_options, seed);
      std::vector<bool> measured(n), all(n, true);
      int num_measured = 0;
      for (int i = 0; i < n; ++i)
        num_measured += measured[i] = scan_case.ground_truth_visible[i] != 0;
      // Atlas texels inside template triangles whose three vertices the scan measured.
      std::vector<bool> covered(model.template_mesh().num_triangles());
      for (int t = 0; t < static_cast<int>(covered.size()); ++t) {
        covered[t] = true;
        for (int c = 0; c < 3; ++c)
          covered[t] = covered[t] && measured[model.template_mesh().triangles(t, c)];
      }
      TextureOptions texture_options = TextureOptionsFromFlags();
      texture_options.atlas_size = scan_case.ground_truth_texture.width;
      const std::vector<bool> mask =
          UvTriangleMask(model.template_mesh(), texture_options.atlas_size, covered);
      for (const std::string format : {"obj", "ply"}) {
        const std::string dir =
            (fs::path(FLAGS_bench_texture_out_dir) / "synthetic" /
             ("seed_" + std::to_string(seed) + (holes ? "_holes" : "") + "_" + format))
                .string();
        WriteScanCase(dir, scan_case, format);
        const std::string scan_path = (fs::path(dir) / ("scan." + format)).string();
        Mesh scan = ReadMesh(scan_path);
        if (format == "ply") {  // The PLY names the photo too; this variant tests vertex colours.
          scan.uvs.resize(0, 2);
          scan.texture_path.clear();
        }
        const ScanAppearance appearance(scan, scan_path, TextureOptions());
        for (const bool exact : {true, false}) {
          const TimedFit f = AlignAndFit(model.template_mesh(), scan, options,
                                         exact ? &scan_case.scan_from_template : nullptr);
          const TextureRun run =
              TextureOfFit(dir + (exact ? "/texture_exact" : "/texture"), f.fit, appearance, scan,
                           options, texture_options, /*print=*/false);
          const Points& truth = scan_case.ground_truth.colors;
          const double measured_error = MeanColorError(run.result.colors, truth, measured);
          const double psnr = MaskedPsnr(run.result.atlas, scan_case.ground_truth_texture, mask);
          const double ratio = run.result.seconds / f.seconds;
          const double fit_mm =
              (f.fit.fitted.positions - scan_case.ground_truth.positions).rowwise().norm().mean() /
              case_options.ScanUnitsPerMm();
          std::printf(
              "%-8s %-6s %-5s %-5s %8d %5.1f%% %7.2f %9.2f %9.2f %9.2f %8.3f %8.3f %7.1f%%\n",
              ("seed_" + std::to_string(seed)).c_str(), format == "obj" ? "image" : "colors",
              holes ? "yes" : "no", exact ? "exact" : "sicp", scan.num_vertices(),
              100.0 * num_measured / n, fit_mm, measured_error,
              MeanColorError(run.result.colors, truth, all), psnr, f.seconds, run.result.seconds,
              100.0 * ratio);
          if (exact) {
            measured_errors.push_back(measured_error);
            psnrs.push_back(psnr);
          }
          ratios.push_back(ratio);
        }
      }
    }
  }
  const double worst_error = *std::max_element(measured_errors.begin(), measured_errors.end());
  const double worst_psnr = *std::min_element(psnrs.begin(), psnrs.end());
  std::printf(
      "  from the true pose: worst colour error on measured vertices %.2f of 255 (goal <= %.0f): "
      "%s\n",
      worst_error, kColorGoal, worst_error <= kColorGoal ? "met" : "NOT met");
  std::printf(
      "  from the true pose: worst atlas PSNR inside the covered charts %.2f dB (goal >= %.0f): "
      "%s\n",
      worst_psnr, kPsnrGoal, worst_psnr >= kPsnrGoal ? "met" : "NOT met");
  std::sort(ratios.begin(), ratios.end());
  std::printf("  texture step / (align +) fit: median %.1f%%, worst %.1f%%\n",
              100.0 * ratios[ratios.size() / 2], 100.0 * ratios.back());
  return worst_error <= kColorGoal && worst_psnr >= kPsnrGoal;
}

bool RunSpeed(const ShellFitOptions& options) {
  const Mesh template_mesh = ReadMesh(DataPath("ict-face/neutral.obj"));
  const FaceScene scene = MeshFaceScene(ReadMesh(DataPath("ict-face/neutral.obj")),
                                        MeshFrameOptions(), FaceColorMode::kSkin, SynthSkin(200));
  // The default scanner sees ~100k points of the face, head and shoulders (bench-fit's speed case).
  const ScanCase scan_case = MakeScanCase(scene, CaseOptions(), 200);
  const std::string dir = (fs::path(FLAGS_bench_texture_out_dir) / "speed").string();
  WriteScanCase(dir, scan_case, "obj");
  const Stopwatch load_stopwatch;
  const std::string scan_path = dir + "/scan.obj";
  const Mesh scan = ReadMesh(scan_path);
  const ScanAppearance appearance(scan, scan_path, TextureOptions());
  const double load_seconds = load_stopwatch.Seconds();
  const TimedFit f = AlignAndFit(template_mesh, scan, options);
  const TextureRun run = TextureOfFit(dir + "/texture", f.fit, appearance, scan, options,
                                      TextureOptionsFromFlags(), /*print=*/false);
  const double ratio = run.result.seconds / f.seconds;
  std::vector<bool> measured(template_mesh.num_vertices());
  for (size_t i = 0; i < measured.size(); ++i) measured[i] = scan_case.ground_truth_visible[i] != 0;
  std::printf(
      "\nspeed: ICT template (%d vertices) on %d scan points, atlas %d^2 (%d lattice samples)\n",
      template_mesh.num_vertices(), scan.num_vertices(), run.result.atlas.width,
      run.result.atlas_samples);
  std::printf(
      "  load %.3f s; align + fit %.3f s; texture %.3f s (solve %.3f, atlas %.3f) = %.1f%% of the "
      "fit "
      "(goal <= %.0f%%): %s; writing the outputs %.3f s more (PNG encoding)\n",
      load_seconds, f.seconds, run.result.seconds, run.result.solve_seconds,
      run.result.atlas_seconds, 100.0 * ratio, 100.0 * kTimeGoal,
      ratio <= kTimeGoal ? "met" : "NOT met", run.write_seconds);
  std::printf("  colour error on measured vertices %.2f of 255\n",
              MeanColorError(run.result.colors, scan_case.ground_truth.colors, measured));
  return ratio <= kTimeGoal;
}

// Mean atlas colour within `radius` texels of each of `vertices`' UVs moved by `offset` (UV units).
Eigen::Vector3d MeanAtlasColor(const Image& atlas, const Mesh& mesh,
                               const std::vector<int>& vertices, int radius,
                               const Eigen::Vector2d& offset = Eigen::Vector2d::Zero()) {
  const std::vector<int> vertex_uv = FirstCornerUvs(mesh);
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  int count = 0;
  for (int v : vertices) {
    const int cx = static_cast<int>((mesh.uvs(vertex_uv[v], 0) + offset.x()) * atlas.width);
    const int cy = static_cast<int>((1.0 - mesh.uvs(vertex_uv[v], 1) - offset.y()) * atlas.height);
    for (int y = std::max(0, cy - radius); y <= std::min(atlas.height - 1, cy + radius); ++y) {
      for (int x = std::max(0, cx - radius); x <= std::min(atlas.width - 1, cx + radius); ++x) {
        if ((x - cx) * (x - cx) + (y - cy) * (y - cy) > radius * radius) continue;
        for (int c = 0; c < 3; ++c) sum[c] += atlas.at(x, y)[c] / 255.0;
        ++count;
      }
    }
  }
  return sum / std::max(1, count);
}

bool RunReal(const ShellFitOptions& options) {
  const std::string template_path = DataPath("ict-face/neutral.obj");
  const std::string scan_path = DataPath("lee-perry-smith/LeePerrySmith.obj");
  const std::vector<int> landmarks = ReadVertexIndexList(DataPath("ict-face/landmarks68.txt"));
  const Mesh template_mesh = ReadMesh(template_path);
  Mesh scan = ReadMesh(scan_path);
  // The file stores glTF's v-down UVs (it was converted from three.js's glTF): --scan_uv_v_down.
  scan.uvs.col(1) = (1.0 - scan.uvs.col(1).array()).matrix();
  const ScanAppearance appearance(scan, scan_path, TextureOptions());
  const std::string run_dir = (fs::path(FLAGS_bench_texture_out_dir) / "lee_perry_smith").string();
  MakeDirectories(run_dir);
  std::printf("\nreal: ICT template onto the Lee Perry-Smith head (%d vertices, %s)\n",
              scan.num_vertices(), fs::path(scan.texture_path).filename().string().c_str());
  const TimedFit f = AlignAndFit(template_mesh, scan, options);
  const TextureRun run = TextureOfFit(run_dir + "/texture", f.fit, appearance, scan, options,
                                      TextureOptionsFromFlags(), /*print=*/false);
  const nlohmann::json verdict = VerdictJson(template_mesh, f.align, f.fit, /*print=*/true);
  ReportOptions report_options = ReportOptionsFromFlags();
  report_options.title = "facefit bench-texture: Lee Perry-Smith";
  const std::vector<Figure> figures =
      MakeTextureFigures(run_dir, f.fit.fitted, scan, run, appearance, landmarks,
                         report_options.template_frame.Rotated(f.align.scan_from_template.rotation),
                         report_options.pictures);
  report_options.extra_figures = figures;
  WriteRunWithReport(run_dir, template_mesh, scan, f.align, &f.fit, verdict,
                     {{"template", template_path}, {"scan", scan_path}}, report_options);
  // iBUG 68 groups: 17-26 brows, 36-47 eyes, 48-67 lips. A landmark marks a feature's edge (the
  // brow's top, the lid's rim), so a disc of 3% of the atlas around it holds the feature; each
  // is compared with the skin next to it in the template's layout (v up is up on the face): the
  // forehead above the brows, the cheeks below the eyes; lips with the forehead (a beard's
  // cheeks are not skin-coloured).
  const auto group = [&](int lo, int hi) {
    std::vector<int> out;
    for (int l = lo; l <= hi && l < static_cast<int>(landmarks.size()); ++l)
      out.push_back(landmarks[l]);
    return out;
  };
  const Image& atlas = run.result.atlas;
  const int radius = std::max(2, atlas.width / 32);
  const Eigen::Vector3d brows = MeanAtlasColor(atlas, f.fit.fitted, group(17, 26), radius);
  const Eigen::Vector3d forehead =
      MeanAtlasColor(atlas, f.fit.fitted, group(17, 26), radius, {0.0, 0.06});
  const Eigen::Vector3d eyes = MeanAtlasColor(atlas, f.fit.fitted, group(36, 47), radius);
  const Eigen::Vector3d cheeks =
      MeanAtlasColor(atlas, f.fit.fitted, group(36, 47), radius, {0.0, -0.08});
  const Eigen::Vector3d lips = MeanAtlasColor(atlas, f.fit.fitted, group(48, 67), radius);
  const auto luminance = [](const Eigen::Vector3d& c) {
    return 0.299 * c[0] + 0.587 * c[1] + 0.114 * c[2];
  };
  const auto redness = [](const Eigen::Vector3d& c) { return c[0] - 0.5 * (c[1] + c[2]); };
  std::printf("  %-9s %9s %8s\n", "region", "luminance", "redness");
  const std::pair<const char*, const Eigen::Vector3d*> rows[] = {{"brows", &brows},
                                                                 {"forehead", &forehead},
                                                                 {"eyes", &eyes},
                                                                 {"cheeks", &cheeks},
                                                                 {"lips", &lips}};
  for (const auto& [name, color] : rows) {
    std::printf("  %-9s %9.3f %8.3f\n", name, luminance(*color), redness(*color));
  }
  const bool ok = luminance(brows) < luminance(forehead) && luminance(eyes) < luminance(cheeks) &&
                  redness(lips) > redness(forehead);
  std::printf(
      "  brows darker than the forehead, eyes darker than the cheeks, lips redder than the "
      "forehead: "
      "%s; report %s/report/index.html\n",
      ok ? "yes" : "NO", run_dir.c_str());
  return ok;
}

int RunBenchTexture(const std::vector<std::string>& positional) {
  if (!positional.empty())
    ThrowExpected("facefit bench-texture", "flags only", "'" + positional[0] + "'");
  if (FLAGS_bench_texture_cases < 1 || FLAGS_bench_texture_cases > 50) {
    ThrowExpected("--bench_texture_cases", "an integer in [1, 50]",
                  std::to_string(FLAGS_bench_texture_cases));
  }
  const std::vector<std::string> sets =
      SplitList(FLAGS_bench_texture_sets, "--bench_texture_sets", {"synthetic", "speed", "real"});
  const ShellFitOptions options = ShellFitOptionsFromFlags();
  const auto has = [&](const char* name) {
    return std::find(sets.begin(), sets.end(), name) != sets.end();
  };
  bool ok = true;
  if (has("synthetic")) ok = RunSynthetic(options) && ok;
  if (has("speed")) ok = RunSpeed(options) && ok;
  if (has("real")) ok = RunReal(options) && ok;
  std::printf("\nbench-texture: %s\n", ok ? "every goal met" : "some goal NOT met (see above)");
  return 0;
}

}  // namespace

FACEFIT_REGISTER_COMMAND(
    "bench-texture",
    "Benchmark texture reconstruction: colour error, atlas PSNR, time against the fit, a real head",
    "[--bench_texture_sets=synthetic,speed,real] [--bench_texture_cases=3]",
    {"cmd_bench_texture.cc", "flags_fit.cc", "flags_sicp.cc", "flags_loss.cc", "flags_texture.cc",
     "flags_report.cc"},
    RunBenchTexture);

}  // namespace facefit::app
