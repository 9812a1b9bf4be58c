// facefit fit: align the template to a scan (SICP, unless --transform gives the pose) and deform
// it onto the scan with the thin-shell model (paper section 3.2). Writes the fitted template
// (template topology and UVs, scan frame and units) and a metrics JSON.

#include <gflags/gflags.h>
#include <glog/logging.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "apps/command.h"
#include "apps/flags_common.h"
#include "apps/flags_fit.h"
#include "apps/flags_report.h"
#include "apps/flags_sicp.h"
#include "apps/flags_texture.h"
#include "apps/run_report.h"
#include "apps/scan_fit.h"
#include "facefit/io/landmarks.h"
#include "facefit/io/read_mesh.h"
#include "facefit/io/transform_json.h"
#include "facefit/pipeline/align.h"
#include "facefit/pipeline/figures.h"
#include "facefit/pipeline/fit.h"
#include "facefit/pipeline/texture.h"
#include "facefit/render/colormap.h"
#include "facefit/util/atomic_file.h"
#include "facefit/util/errors.h"

DEFINE_string(transform, "",
              "scan_from_template as JSON (scale, rotation, translation; io/transform_json.h). "
              "When given, the alignment is skipped and this pose is used.");
DEFINE_string(scan_landmarks, "",
              "Landmarks of the scan (scan frame and units): .bnd (BU-3DFE/BU-4DFE 'index x y "
              "z' lines) or .csv ('x,y,z' lines). With --template_landmarks: their similarity "
              "starts the alignment (no start search) and they pull the fit as soft constraints "
              "(--landmark_weight). Optional.");
DEFINE_string(template_landmarks, "",
              "The template's vertex indices (0-based, one per line, '#' comments; e.g. "
              "ict-face/landmarks68.txt), one per row of --scan_landmarks, in the same order. "
              "track: one per row of the landmark file beside a frame (its path with .bnd or "
              ".csv).");
DEFINE_string(out_metrics, "",
              "Metrics JSON: per stage ks, kb, kc, RMS of the accepted pairs, accepted fraction, "
              "energy, seconds; totals; solver and energy used; the alignment. Optional.");
DEFINE_string(save_stages, "",
              "Directory (created when missing) for every stage's fitted template as PLY with a "
              "distance-to-scan colour map (stage_NN.ply, the paper's Figure 2) and its colour "
              "bar (colorbar.png). Optional.");

namespace facefit::app {
namespace {

// Colour-map top for the stage pictures: the 95th percentile of the aligned template's
// distances to the scan, so the first stage starts red and the fit's progress shows as blue.
double DistanceColorTop(const Eigen::VectorXd& distance) {
  std::vector<double> sorted(distance.data(), distance.data() + distance.size());
  std::sort(sorted.begin(), sorted.end());
  const double top = sorted.empty() ? 0.0 : sorted[static_cast<size_t>(0.95 * (sorted.size() - 1))];
  return top > 0.0 ? top : 1.0;
}

void SaveStages(const std::string& dir, const FitResult& fit) {
  MakeDirectories(dir);
  const double top = DistanceColorTop(fit.initial_distance);
  for (const StageReport& stage : fit.stages) {
    Mesh mesh = fit.fitted;
    mesh.positions = stage.positions;
    mesh.normals.resize(0, 3);
    mesh.colors = MapValues(stage.distance, 0.0, top, Colormap::kTurbo);
    char name[32];
    std::snprintf(name, sizeof(name), "stage_%02d.ply", stage.stage);
    WriteMesh((std::filesystem::path(dir) / name).string(), mesh);
  }
  ColorBarOptions bar;
  bar.label = "distance to scan (scan units)";
  WritePng((std::filesystem::path(dir) / "colorbar.png").string(),
           ColorBar(Colormap::kTurbo, 0.0, top, bar));
}

int RunFit(const std::vector<std::string>& positional) {
  if (!positional.empty()) ThrowExpected("facefit fit", "flags only", "'" + positional[0] + "'");
  if (FLAGS_template.empty()) ThrowExpected("--template", "a template mesh path", "nothing");
  if (FLAGS_scan.empty()) ThrowExpected("--scan", "a scan mesh path", "nothing");
  if (FLAGS_out_mesh.empty()) ThrowExpected("--out_mesh", "an output mesh path", "nothing");
  std::vector<std::string> inputs = {FLAGS_template, FLAGS_scan};
  if (!FLAGS_transform.empty()) inputs.push_back(FLAGS_transform);
  if (FLAGS_scan_landmarks.empty() != FLAGS_template_landmarks.empty()) {
    ThrowExpected("--scan_landmarks / --template_landmarks", "both or neither",
                  FLAGS_scan_landmarks.empty() ? "only --template_landmarks" : "only --scan_landmarks");
  }
  for (const std::string* path : {&FLAGS_scan_landmarks, &FLAGS_template_landmarks}) {
    if (!path->empty()) inputs.push_back(*path);
  }
  CheckOutputIsNotInput(FLAGS_out_mesh, inputs);
  if (!FLAGS_out_metrics.empty()) CheckOutputIsNotInput(FLAGS_out_metrics, inputs);
  MeshFormatOf(FLAGS_out_mesh);  // Refuse an unknown output extension before the work.
  CheckOutputFolderExists(FLAGS_out_mesh);
  if (!FLAGS_out_metrics.empty()) CheckOutputFolderExists(FLAGS_out_metrics);
  const std::string run_dir = FLAGS_report ? ReportRunDir(FLAGS_out_dir, FLAGS_out_mesh) : "";
  if (FLAGS_report) CheckRunDirOutputs(run_dir, inputs);
  ReportOptions report_options = ReportOptionsFromFlags();
  const TextureOptions texture_options = TextureOptionsFromFlags();

  ShellFitOptions fit_options = ShellFitOptionsFromFlags();
  fit_options.keep_stage_positions = !FLAGS_save_stages.empty() || FLAGS_report;
  ScanFitOptions options;
  options.sicp = SicpOptionsFromFlags();
  options.refine = PoseRefineOptionsFromFlags();
  options.stretched_rest = StretchedRestFromFlags();

  const Mesh template_mesh = ReadMesh(FLAGS_template);
  Mesh scan = ReadMesh(FLAGS_scan);
  ApplyScanUvFlags(&scan);
  // The scan's colours or image are checked before the fit's time is spent.
  std::unique_ptr<ScanAppearance> appearance;
  std::vector<int> texture_landmarks;
  if (!FLAGS_texture_dir.empty()) {
    appearance = std::make_unique<ScanAppearance>(scan, FLAGS_scan, texture_options);
    CheckTextureOutputs(FLAGS_texture_dir, inputs, scan);
    texture_landmarks = TextureLandmarksFromFlags(template_mesh.num_vertices());
  }
  std::printf("facefit fit: template %s (%d vertices), scan %s (%d vertices)\n",
              FLAGS_template.c_str(), template_mesh.num_vertices(), FLAGS_scan.c_str(),
              scan.num_vertices());

  std::unique_ptr<Sim3> given_pose;
  if (!FLAGS_transform.empty()) given_pose = std::make_unique<Sim3>(ReadSim3Json(FLAGS_transform));
  options.fit = fit_options;
  options.given_pose = given_pose.get();
  options.given_pose_source = FLAGS_transform;
  if (!FLAGS_scan_landmarks.empty()) {
    const std::vector<int> template_landmarks = ReadVertexIndexList(FLAGS_template_landmarks);
    CheckIndicesInRange(template_landmarks, template_mesh.num_vertices(), FLAGS_template_landmarks);
    UseScanLandmarks(template_mesh, template_landmarks, FLAGS_scan_landmarks, &options);
  }
  const ScanFit result = AlignAndFitScan(template_mesh, scan, options);
  const AlignResult& align = result.align;
  const Sim3& scan_from_template = align.scan_from_template;
  const FitResult& fit = result.run.fit;
  const nlohmann::json& verdict = result.verdict;

  std::unique_ptr<TextureRun> texture;
  if (appearance != nullptr) {
    texture = std::make_unique<TextureRun>(
        TextureOfFit(FLAGS_texture_dir, fit, *appearance, scan, options.fit, texture_options));
    if (FLAGS_report) {
      const std::vector<Figure> figures =
          MakeTextureFigures(run_dir, fit.fitted, scan, *texture, *appearance, texture_landmarks,
                             report_options.template_frame.Rotated(scan_from_template.rotation),
                             report_options.pictures);
      report_options.extra_figures.insert(report_options.extra_figures.end(), figures.begin(),
                                          figures.end());
    }
  }
  WriteMesh(FLAGS_out_mesh, fit.fitted);
  std::printf("wrote %s", FLAGS_out_mesh.c_str());
  if (!FLAGS_save_stages.empty()) {
    SaveStages(FLAGS_save_stages, fit);
    std::printf(", %s/stage_*.ply", FLAGS_save_stages.c_str());
  }
  if (!FLAGS_out_metrics.empty()) {
    nlohmann::json metrics =
        ScanFitMetrics(result, options, FLAGS_template, FLAGS_scan, template_mesh, scan);
    if (texture != nullptr) metrics["texture"] = TextureRunToJson(*texture, FLAGS_texture_dir);
    if (!options.fit.landmark_vertices.empty()) {
      metrics["landmarks"] = {{"scan", FLAGS_scan_landmarks},
                              {"template", FLAGS_template_landmarks},
                              {"count", options.fit.landmark_vertices.size()},
                              {"weight", options.fit.landmark_weight}};
    }
    WriteFileAtomically(FLAGS_out_metrics, metrics.dump(2) + "\n");
    std::printf(", %s", FLAGS_out_metrics.c_str());
  }
  std::printf("\n");
  if (FLAGS_report) {
    WriteRunWithReport(run_dir, template_mesh, scan, align, &fit, verdict, SetFlags(),
                       report_options);
    std::printf("report: %s\n",
                (std::filesystem::path(run_dir) / "report" / "index.html").string().c_str());
  }
  return 0;
}

}  // namespace

FACEFIT_REGISTER_COMMAND(
    "fit", "Align (SICP) and fit the template onto a scan (thin shell)",
    "--template=T.obj --scan=S.ply --out_mesh=F.obj [--out_metrics=M.json] "
    "[--transform=X.json] [--save_stages=DIR] [--texture_dir=D] [--report [--out_dir=D]] "
    "[--flagfile=configs/paper.flags]",
    {"cmd_fit.cc", "flags_fit.cc", "flags_sicp.cc", "flags_loss.cc", "flags_report.cc",
     "flags_texture.cc", "template", "scan", "out_mesh", "out_dir"},
    RunFit);

}  // namespace facefit::app
