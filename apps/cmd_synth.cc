// facefit synth-template, synth-scan, scan-mesh, synth-sequence: synthetic faces and scans with
// exact ground truth (src/facefit/synth). bench-scan: speed and exactness of the virtual scanner.

#include <gflags/gflags.h>
#include <glog/logging.h>

#include <cstdio>
#include <filesystem>
#include <iostream>

#include "apps/command.h"
#include "apps/flags_common.h"
#include "facefit/io/read_mesh.h"
#include "facefit/synth/distractors.h"
#include "facefit/synth/face_model.h"
#include "facefit/synth/scanner.h"
#include "facefit/synth/skin_texture.h"
#include "facefit/synth/synth_case.h"
#include "facefit/util/atomic_file.h"
#include "facefit/util/errors.h"
#include "facefit/util/stopwatch.h"

// Faces.
DEFINE_int32(resolution, 8000,
             "Approximate vertex count of the synthetic face template, in [500, 200000] (about 1.9 mm "
             "spacing at 8000; 1000 and 40000 are handy for benchmarks).");
DEFINE_string(
    expression, "",
    "Expression weights: NAME:W,... for synth-scan (W in [0, 1]); NAME:W0:W1:...,... for "
    "synth-sequence (weights at evenly spaced keys from the first frame to the last, "
    "linear between them: jaw_open:0:1:0 opens and closes the jaw). Names are: "
    "jaw_open|smile_left|smile_right|brow_raise|frown|blink|blink_left|blink_right|pucker|"
    "cheek_puff (left = the subject's left, +x). Empty = neutral.");
DEFINE_bool(mean_identity, false, "Scan the mean face instead of the random identity drawn from --seed.");
DEFINE_string(color, "skin",
              "Face colour. Options are: skin (procedural skin, brows, lips) | checker (a checkerboard on "
              "the face's UVs).");
DEFINE_bool(eyes, true, "Eyeballs behind the eye openings of synthetic faces (a scan sees them).");
DEFINE_string(mesh, "", "scan-mesh: the face mesh to scan (.obj, .ply, .wrl, .abs), any unit.");
DEFINE_string(mesh_unit, "auto",
              "Unit of --mesh. Options are: auto (guessed from its size) | mm | cm | m.");
DEFINE_string(mesh_frame, "normal",
              "Orientation of --mesh. Options are: normal (forward = mean normal, up = +y made "
              "orthogonal) | axes (+y up, +z forward, the template convention).");
// Scanner.
DEFINE_int32(scanner_rows, 480, "Range image rows, in [8, 8192] (FRGC: 480).");
DEFINE_int32(scanner_cols, 640, "Range image columns, in [8, 8192] (FRGC: 640).");
DEFINE_double(scanner_pixel_mm, 0.7,
              "Pixel footprint (mm) at the working distance, in (0, 100]; sets the focal length.");
DEFINE_double(scanner_distance_mm, 1000.0, "Camera to front of the face (mm), in [50, 100000].");
DEFINE_double(grazing_angle_deg, 75.0,
              "Drop pixels whose ray meets the surface more than this far from its normal "
              "(degrees), in (0, 90].");
DEFINE_double(noise_sigma, 0.2, "Standard deviation of the depth noise along the ray (mm), in [0, 100].");
DEFINE_int32(hole_count, 3, "Number of random holes on the face, in [0, 1000].");
DEFINE_double(hole_radius, 5.0, "Radius of each hole (mm on the face), in [0, 1000].");
DEFINE_double(spike_fraction, 0.0,
              "Fraction of measured pixels that are spikes (depth wrong by --spike_min_mm to "
              "--spike_max_mm along the ray, either sign; labelled 'spike', 8), in [0, 0.2]. "
              "0 = none.");
DEFINE_double(spike_min_mm, 3.0, "Smallest spike displacement (mm), in (0, 1000].");
DEFINE_double(spike_max_mm, 60.0, "Largest spike displacement (mm), in [--spike_min_mm, 1000].");
DEFINE_int32(spike_cluster_pixels, 4,
             "Spikes come in clusters of 1 to this many neighbouring pixels, in [1, 25].");
// Distractors.
DEFINE_bool(scalp, true, "Scalp, temples and back of the head joined to the face's outline.");
DEFINE_bool(hair, true, "A hair cap over the scalp (noisier, with dropout).");
DEFINE_bool(ears, true, "Ears at the sides of the head.");
DEFINE_bool(neck, true, "A neck below the chin.");
DEFINE_bool(shoulders, true, "Shoulders and upper chest.");
DEFINE_bool(background, false, "A wall behind the head.");
DEFINE_double(background_gap_mm, 500.0, "Wall distance behind the front of the face (mm), in [10, 100000].");
DEFINE_double(hair_dropout, 0.3, "Fraction of hair pixels without a measurement, in [0, 1].");
// Pose and units.
DEFINE_double(max_rotation_deg, 30.0,
              "The head turns by a uniform angle in [0, this] about a random axis (degrees), in [0, 180].");
DEFINE_double(max_translation_mm, 20.0,
              "The face's centre moves by a uniform offset in [-this, this] per axis (mm), in [0, 10000].");
DEFINE_string(unit, "mm", "Unit of the scan's coordinates. Options are: mm|cm|m.");
DEFINE_double(scale_ratio, 1.0,
              "Extra factor on the scan's coordinates, in [0.001, 1000] (with --unit, template/scan "
              "scale ratios from 0.001 to 1000 and beyond).");
// Output.
DEFINE_string(format, "ply", "Scan file format. Options are: ply|obj|abs|wrl (abs: FRGC, photo as .ppm).");
DEFINE_bool(preview, false, "Also write preview.png: a shaded picture of the range image.");
DEFINE_int32(num_frames, 10, "synth-sequence: number of frames, in [1, 100000].");
DEFINE_double(head_motion_deg, 0.0,
              "synth-sequence: head motion, degrees in [0, 45]: yaw A sin(2 pi t), pitch A/2 "
              "sin(4 pi t) over the sequence (t from 0 to 1), so it starts and ends at rest.");
// Benchmark.
DEFINE_int32(bench_scan_vertices, 50000,
             "bench-scan: vertices of the face scanned (about twice as many triangles).");
DEFINE_int32(bench_scan_repeats, 5, "bench-scan: timed repetitions (the median is reported), >= 1.");
DEFINE_int32(bench_scan_brute_rays, 600,
             "bench-scan: rays cast by brute force (every triangle) as the exactness and speed baseline.");

namespace facefit::app {
namespace {

namespace fs = std::filesystem;

// Side (texels) of the template's texture image.
constexpr int kTemplateTextureSize = 512;

void RequireNoPositional(const std::string& command, const std::vector<std::string>& positional) {
  if (!positional.empty()) ThrowExpected("facefit " + command, "no positional arguments", positional[0]);
}

void RequireOutDir(const std::string& command) {
  if (FLAGS_out_dir.empty()) ThrowExpected("--out_dir", "an output folder for " + command, "nothing");
}

CaseOptions CaseOptionsFromFlags() {
  CaseOptions options;
  options.scanner.rows = FLAGS_scanner_rows;
  options.scanner.cols = FLAGS_scanner_cols;
  options.scanner.pixel_size_mm = FLAGS_scanner_pixel_mm;
  options.scanner.distance_mm = FLAGS_scanner_distance_mm;
  options.scanner.grazing_angle_deg = FLAGS_grazing_angle_deg;
  options.scanner.noise_sigma_mm = FLAGS_noise_sigma;
  options.scanner.hole_count = FLAGS_hole_count;
  options.scanner.hole_radius_mm = FLAGS_hole_radius;
  options.scanner.spike_fraction = FLAGS_spike_fraction;
  options.scanner.spike_min_mm = FLAGS_spike_min_mm;
  options.scanner.spike_max_mm = FLAGS_spike_max_mm;
  options.scanner.spike_cluster_pixels = FLAGS_spike_cluster_pixels;
  options.distractors.scalp = FLAGS_scalp;
  options.distractors.hair = FLAGS_hair;
  options.distractors.ears = FLAGS_ears;
  options.distractors.neck = FLAGS_neck;
  options.distractors.shoulders = FLAGS_shoulders;
  options.distractors.background = FLAGS_background;
  options.distractors.background_gap_mm = FLAGS_background_gap_mm;
  options.distractors.hair_dropout = FLAGS_hair_dropout;
  options.max_rotation_deg = FLAGS_max_rotation_deg;
  options.max_translation_mm = FLAGS_max_translation_mm;
  options.unit = FLAGS_unit;
  options.scale_ratio = FLAGS_scale_ratio;
  options.Check();
  return options;
}

// `flags` and those every scanning command takes: CaseOptionsFromFlags' flags, the face colour
// and the case's output.
std::vector<std::string> WithCaseFlags(std::vector<std::string> flags) {
  for (const char* name :
       {"color", "scanner_rows", "scanner_cols", "scanner_pixel_mm", "scanner_distance_mm",
        "grazing_angle_deg", "noise_sigma", "hole_count", "hole_radius", "spike_fraction",
        "spike_min_mm", "spike_max_mm", "spike_cluster_pixels", "scalp", "hair", "ears", "neck",
        "shoulders", "background", "background_gap_mm", "hair_dropout", "max_rotation_deg",
        "max_translation_mm", "unit", "scale_ratio", "format", "out_dir", "seed"}) {
    flags.push_back(name);
  }
  return flags;
}

TemplateOptions TemplateOptionsFromFlags() {
  TemplateOptions options;
  options.target_vertices = FLAGS_resolution;
  options.Check();
  return options;
}

void CheckFormat() {
  const std::vector<std::string>& formats = ScanFormats();
  if (std::find(formats.begin(), formats.end(), FLAGS_format) == formats.end()) {
    ThrowExpected("--format", "ply|obj|abs|wrl", "'" + FLAGS_format + "'");
  }
}

nlohmann::json CommandJson(const std::string& name) {
  std::vector<gflags::CommandLineFlagInfo> flags;
  gflags::GetAllFlags(&flags);
  nlohmann::json values = nlohmann::json::object();
  for (const auto& flag : flags) {
    if (fs::path(flag.filename).filename() == "cmd_synth.cc" || flag.name == "seed" ||
        flag.name == "out_dir") {
      values[flag.name] = flag.current_value;
    }
  }
  return {{"name", name}, {"flags", values}};
}

void PrintCaseReport(const std::string& dir, const ScanCase& scan_case) {
  const nlohmann::json& counts = scan_case.parameters["counts"];
  std::cout << dir << ": scan " << counts["scan_vertices"] << " vertices, " << counts["scan_triangles"]
            << " triangles (" << scan_case.unit << "); face " << counts["valid_pixels_by_label"]["face"]
            << " pixels, " << counts["template_vertices_visible"] << "/" << counts["template_vertices"]
            << " template vertices measured; rotation "
            << scan_case.parameters["pose"]["rotation_deg"].get<double>() << " deg, scale "
            << scan_case.scan_from_template.scale << "\n";
  VLOG(1) << "case parameters:\n" << scan_case.parameters.dump(2);
}

void WriteCase(const std::string& command, ScanCase* scan_case, const RangeImage& preview_image) {
  scan_case->parameters["command"] = CommandJson(command);
  WriteScanCase(FLAGS_out_dir, *scan_case, FLAGS_format);
  if (FLAGS_preview) {
    WritePng((fs::path(FLAGS_out_dir) / "preview.png").string(), ShadeRangeImage(preview_image));
  }
  PrintCaseReport(FLAGS_out_dir, *scan_case);
}

int RunSynthTemplate(const std::vector<std::string>& positional) {
  RequireNoPositional("synth-template", positional);
  if (FLAGS_out_mesh.empty()) ThrowExpected("--out_mesh", "an output mesh path (.obj or .ply)", "nothing");
  const std::string format = MeshFormatOf(FLAGS_out_mesh);
  if (format != "obj" && format != "ply") {
    ThrowExpected("--out_mesh", "a path ending in .obj or .ply", "'" + FLAGS_out_mesh + "'");
  }
  const FaceModel model(TemplateOptionsFromFlags());
  Mesh mesh = model.template_mesh();
  const fs::path out(FLAGS_out_mesh);
  const std::string stem = (out.parent_path() / out.stem()).string();
  if (!out.parent_path().empty()) MakeDirectories(out.parent_path().string());
  // The mean skin as per-vertex colours and as a texture in the template's UV layout.
  const SkinParameters skin;
  mesh.colors.resize(mesh.num_vertices(), 3);
  for (int i = 0; i < mesh.num_vertices(); ++i) {
    mesh.colors.row(i) = SkinColor(model.surface_coordinates().row(i).transpose(), skin).transpose();
  }
  const std::string texture = stem + "_texture.png";
  WritePng(texture, RenderUvTexture(
                        [&skin](const Eigen::Vector2d& uv) {
                          return SkinColor(FaceModel::SurfaceCoordinatesOfUv(uv), skin);
                        },
                        kTemplateTextureSize));
  mesh.texture_path = texture;
  WriteMesh(FLAGS_out_mesh, mesh);
  const std::string landmarks = stem + ".landmarks.txt";
  WriteNamedLandmarks(landmarks, model.landmarks());
  std::cout << FLAGS_out_mesh << ": face template, " << mesh.num_vertices() << " vertices, "
            << mesh.num_triangles() << " triangles (mm, +y up, +z forward); " << landmarks << ": "
            << model.landmarks().size() << " landmarks; " << texture << "\n";
  return 0;
}

SynthFaceOptions SynthFaceOptionsFromFlags(bool with_expression) {
  SynthFaceOptions face;
  face.mean_identity = FLAGS_mean_identity;
  if (with_expression) face.expression = ParseExpressionWeights(FLAGS_expression, "--expression");
  face.color = ParseFaceColorMode(FLAGS_color, "--color");
  face.eyeballs = FLAGS_eyes;
  return face;
}

int RunSynthScan(const std::vector<std::string>& positional) {
  RequireNoPositional("synth-scan", positional);
  RequireOutDir("synth-scan");
  CheckFormat();
  const CaseOptions options = CaseOptionsFromFlags();
  const SynthFaceOptions face = SynthFaceOptionsFromFlags(true);
  const Stopwatch template_stopwatch;
  const FaceModel model(TemplateOptionsFromFlags());
  const double template_seconds = template_stopwatch.Seconds();
  const Stopwatch scan_stopwatch;
  ScanCase scan_case = MakeSynthScanCase(model, face, options, FLAGS_seed);
  VLOG(1) << "template " << template_seconds << " s, scene + scan " << scan_stopwatch.Seconds()
          << " s";
  WriteCase("synth-scan", &scan_case, scan_case.range_image);
  return 0;
}

int RunScanMesh(const std::vector<std::string>& positional) {
  RequireNoPositional("scan-mesh", positional);
  RequireOutDir("scan-mesh");
  CheckFormat();
  if (FLAGS_mesh.empty()) ThrowExpected("--mesh", "a face mesh to scan", "nothing");
  for (const std::string& name : std::vector<std::string>{"scan." + FLAGS_format, "ground_truth.ply"}) {
    CheckOutputIsNotInput((fs::path(FLAGS_out_dir) / name).string(), {FLAGS_mesh});
  }
  const CaseOptions options = CaseOptionsFromFlags();
  MeshFrameOptions frame;
  frame.unit = FLAGS_mesh_unit;
  frame.frame = FLAGS_mesh_frame;
  const Mesh mesh = ReadMesh(FLAGS_mesh);
  FaceScene scene = MeshFaceScene(mesh, frame, ParseFaceColorMode(FLAGS_color, "--color"), SynthSkin(FLAGS_seed));
  scene.description["path"] = FLAGS_mesh;
  ScanCase scan_case = MakeScanCase(scene, options, FLAGS_seed);
  WriteCase("scan-mesh", &scan_case, scan_case.range_image);
  return 0;
}

int RunSynthSequence(const std::vector<std::string>& positional) {
  RequireNoPositional("synth-sequence", positional);
  RequireOutDir("synth-sequence");
  CheckFormat();
  const CaseOptions options = CaseOptionsFromFlags();
  const SynthFaceOptions face = SynthFaceOptionsFromFlags(false);
  const ExpressionRamps ramps = ParseExpressionRamps(FLAGS_expression, "--expression");
  const FaceModel model(TemplateOptionsFromFlags());
  const Stopwatch stopwatch;
  WriteSynthSequence(FLAGS_out_dir, model, face, ramps, FLAGS_num_frames, FLAGS_fps,
                     FLAGS_head_motion_deg, options, FLAGS_seed, FLAGS_format,
                     CommandJson("synth-sequence"));
  std::cout << FLAGS_out_dir << ": " << FLAGS_num_frames << " frames at " << FLAGS_fps << " fps ("
            << stopwatch.Seconds() << " s)\n";
  return 0;
}

template <typename Function>
double MedianSeconds(int repeats, Function function) {
  std::vector<double> seconds;
  for (int run = 0; run < repeats; ++run) {
    const Stopwatch stopwatch;
    function();
    seconds.push_back(stopwatch.Seconds());
  }
  std::nth_element(seconds.begin(), seconds.begin() + seconds.size() / 2, seconds.end());
  return seconds[seconds.size() / 2];
}

// Brute force: the nearest ray-triangle intersection over every triangle (Moller-Trumbore).
double BruteForceDepth(const Mesh& mesh, const Eigen::Vector3d& ray) {
  double best = std::numeric_limits<double>::infinity();
  for (int f = 0; f < mesh.num_triangles(); ++f) {
    const Eigen::Vector3d a = mesh.positions.row(mesh.triangles(f, 0)).transpose();
    const Eigen::Vector3d e1 = mesh.positions.row(mesh.triangles(f, 1)).transpose() - a;
    const Eigen::Vector3d e2 = mesh.positions.row(mesh.triangles(f, 2)).transpose() - a;
    const Eigen::Vector3d p = ray.cross(e2);
    const double det = e1.dot(p);
    if (det == 0.0) continue;
    const double u = -a.dot(p) / det;
    if (u < 0.0 || u > 1.0) continue;
    const Eigen::Vector3d q = (-a).cross(e1);
    const double v = ray.dot(q) / det;
    if (v < 0.0 || u + v > 1.0) continue;
    const double t = e2.dot(q) / det;
    if (t > 0.0 && t < best) best = t;
  }
  return best;
}

int RunBenchScan(const std::vector<std::string>& positional) {
  RequireNoPositional("bench-scan", positional);
  if (FLAGS_bench_scan_vertices < 500 || FLAGS_bench_scan_vertices > 200000) {
    ThrowExpected("--bench_scan_vertices", "a count in [500, 200000]", std::to_string(FLAGS_bench_scan_vertices));
  }
  if (FLAGS_bench_scan_repeats < 1) ThrowExpected("--bench_scan_repeats", ">= 1", std::to_string(FLAGS_bench_scan_repeats));
  if (FLAGS_bench_scan_brute_rays < 1) {
    ThrowExpected("--bench_scan_brute_rays", ">= 1", std::to_string(FLAGS_bench_scan_brute_rays));
  }
  TemplateOptions template_options;
  template_options.target_vertices = FLAGS_bench_scan_vertices;
  const Stopwatch build_stopwatch;
  const FaceModel model(template_options);
  const double build_seconds = build_stopwatch.Seconds();
  CaseOptions options;
  const SynthFaceOptions face;
  const FaceScene scene = SynthFaceScene(model, RandomIdentity(1), {}, face.color, SynthSkin(1), true);
  const RangeCamera camera = options.scanner.Camera();
  // The face alone, frontal, the nose tip at the working distance.
  SceneSurface face_surface;
  face_surface.mesh.positions = scene.face.positions;
  face_surface.mesh.positions.col(2).array() -= scene.measures.front_z + options.scanner.distance_mm;
  face_surface.mesh.positions.col(1).array() += 10.0;  // The face's centre on the optical axis.
  face_surface.mesh.triangles = scene.face.triangles;
  RayHits hits;
  const double cast_seconds =
      MedianSeconds(FLAGS_bench_scan_repeats, [&] { hits = CastRays({face_surface}, camera); });
  int face_hits = 0;
  for (int s : hits.surface) face_hits += s >= 0;
  ScanCase scan_case;
  const double case_seconds =
      MedianSeconds(FLAGS_bench_scan_repeats, [&] { scan_case = MakeScanCase(scene, options, 1); });
  // Baseline and exactness: brute force on pixels spread over the face's hits.
  std::vector<int> sample;
  for (int pixel = 0; pixel < hits.num_pixels() && static_cast<int>(sample.size()) < FLAGS_bench_scan_brute_rays;
       pixel += std::max(1, face_hits / FLAGS_bench_scan_brute_rays)) {
    if (hits.surface[pixel] >= 0) sample.push_back(pixel);
  }
  double max_difference = 0.0;
  const Stopwatch brute_stopwatch;
  for (int pixel : sample) {
    const double t = BruteForceDepth(face_surface.mesh, camera.RayDirection(pixel / camera.cols, pixel % camera.cols));
    max_difference = std::max(max_difference, std::abs(t - hits.depth[pixel]) / hits.depth[pixel]);
  }
  const double brute_per_ray = brute_stopwatch.Seconds() / sample.size();
  const double cast_per_pixel = cast_seconds / hits.num_pixels();
  std::printf("%-44s %14s\n", "quantity", "value");
  std::printf("%-44s %14d\n", "face mesh vertices", model.num_vertices());
  std::printf("%-44s %14d\n", "face mesh triangles", model.template_mesh().num_triangles());
  std::printf("%-44s %14.3f\n", "template build (s)", build_seconds);
  std::printf("%-44s %14s\n", "image (rows x cols)",
              (std::to_string(camera.rows) + " x " + std::to_string(camera.cols)).c_str());
  std::printf("%-44s %14d\n", "pixels hitting the face", face_hits);
  std::printf("%-44s %14.4f\n", "exact cast, face only (s, median)", cast_seconds);
  std::printf("%-44s %14.4f\n", "full case: scene + scan + mesh (s, median)", case_seconds);
  std::printf("%-44s %14d\n", "full case scan triangles",
              scan_case.parameters["counts"]["scan_triangles"].get<int>());
  std::printf("%-44s %14.1f\n", "cast per pixel (ns)", 1e9 * cast_per_pixel);
  std::printf("%-44s %14.1f\n", "brute-force baseline per ray (ns)", 1e9 * brute_per_ray);
  std::printf("%-44s %14.0f\n", "speed-up over brute force (x)", brute_per_ray / cast_per_pixel);
  std::printf("%-44s %14.2e\n", "max relative depth difference vs brute force", max_difference);
  std::printf("%-44s %14zu\n", "brute-force rays compared", sample.size());
  return 0;
}

}  // namespace

FACEFIT_REGISTER_COMMAND("synth-template", "Write the synthetic neutral face template (+ landmarks)",
                         "--out_mesh=T.obj [--resolution=N]",
                         {"resolution", "out_mesh"}, RunSynthTemplate);

FACEFIT_REGISTER_COMMAND(
    "synth-scan", "Scan a random synthetic face; write scan + exact ground truth",
    "--out_dir=D [--seed=S] [--format=ply|obj|abs|wrl] [--expression=NAME:W,...] [flags]",
    WithCaseFlags({"resolution", "expression", "mean_identity", "eyes", "preview"}),
    RunSynthScan);

FACEFIT_REGISTER_COMMAND(
    "scan-mesh", "Scan any face mesh with the virtual scanner; write scan + ground truth",
    "--mesh=M.obj --out_dir=D [--seed=S] [--mesh_unit=auto] [--format=ply] [flags]",
    WithCaseFlags({"mesh", "mesh_unit", "mesh_frame", "preview"}),
    RunScanMesh);

FACEFIT_REGISTER_COMMAND(
    "synth-sequence", "Scan a synthetic face over time (4D) with ramping expressions",
    "--out_dir=D --num_frames=N [--fps=25] --expression=NAME:W0:W1,... [--seed=S] [flags]",
    WithCaseFlags({"resolution", "expression", "mean_identity", "eyes", "num_frames", "fps",
                   "head_motion_deg"}),
    RunSynthSequence);

FACEFIT_REGISTER_COMMAND("bench-scan", "Time the virtual scanner against a brute-force ray caster",
                         "[--bench_scan_vertices=50000] [--bench_scan_repeats=5]",
                         {"bench_scan_vertices", "bench_scan_repeats", "bench_scan_brute_rays"},
                         RunBenchScan);

}  // namespace facefit::app
