#include "facefit/pipeline/figures.h"

#include <glog/logging.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>

#include "facefit/io/image.h"
#include "facefit/io/read_mesh.h"
#include "facefit/io/transform_json.h"
#include "facefit/render/canvas.h"
#include "facefit/render/text.h"
#include "facefit/util/atomic_file.h"

namespace facefit {
namespace fs = std::filesystem;

nlohmann::json AlignResultToJson(const AlignResult& result) {
  nlohmann::json json = Sim3ToJson(result.scan_from_template);
  json["initial_scan_from_template"] = Sim3ToJson(result.initial_scan_from_template);
  json["rms_history"] = result.rms_history;
  nlohmann::json history = nlohmann::json::array();
  for (const SicpIterationReport& it : result.history) {
    history.push_back({{"rms", it.rms},
                       {"accepted", it.accepted},
                       {"pairs", it.pairs},
                       {"scale", it.scale},
                       {"rotation_step_deg", it.rotation_step_deg}});
  }
  json["history"] = history;
  json["iterations"] = result.iterations;
  json["converged"] = result.converged;
  json["warning"] = result.warning;
  json["seconds"] = result.seconds;
  json["index_seconds"] = result.index_seconds;
  json["search_seconds"] = result.search_seconds;
  json["inlier_fraction"] = result.inlier_fraction;
  json["template_radius"] = result.template_radius;
  json["hypotheses"] = result.hypotheses;
  json["stretch"] = StretchJson(result);
  return json;
}

nlohmann::json StretchJson(const AlignResult& result) {
  nlohmann::json axes = nlohmann::json::array();
  nlohmann::json stretches = nlohmann::json::array();
  for (int k = 0; k < 3; ++k) {
    const Eigen::Vector3d axis = result.stretched.axes.col(k);
    axes.push_back({axis.x(), axis.y(), axis.z()});
    stretches.push_back(result.stretched.stretch(k) / result.scan_from_template.scale);
  }
  return {{"axes", axes}, {"stretches", stretches}};
}

nlohmann::json FitResultToJson(const FitResult& result) {
  nlohmann::json stages = nlohmann::json::array();
  for (const StageReport& s : result.stages) {
    stages.push_back({{"stage", s.stage},
                      {"ks", s.ks},
                      {"kb", s.kb},
                      {"kc", s.kc},
                      {"iterations", s.iterations},
                      {"rms", s.rms},
                      {"accepted_fraction", s.accepted_fraction},
                      {"energy", s.energy},
                      {"shell_energy", s.shell_energy},
                      {"fit_energy", s.fit_energy},
                      {"seconds", s.seconds},
                      {"solver_iterations", s.solver_iterations}});
  }
  return {{"stages", stages},
          {"rms", result.rms},
          {"accepted_fraction", result.accepted_fraction},
          {"initial_rms", result.initial_rms},
          {"initial_accepted_fraction", result.initial_accepted_fraction},
          {"energy", result.energy},
          {"iterations", result.iterations},
          {"template_size", result.template_size},
          {"seconds", result.seconds},
          {"setup_seconds", result.setup_seconds},
          {"pair_seconds", result.pair_seconds},
          {"solve_seconds", result.solve_seconds},
          {"factorization_seconds", result.factorization_seconds},
          {"update_seconds", result.update_seconds},
          {"triangular_solve_seconds", result.triangular_solve_seconds},
          {"solver", result.solver},
          {"energy_name", result.energy_name}};
}

namespace {

// `mesh` with positions replaced and normals dropped (they no longer match).
Mesh WithPositions(const Mesh& mesh, const Points& positions) {
  Mesh moved = mesh;
  moved.positions = positions;
  moved.normals.resize(0, 3);
  return moved;
}

std::string FigurePath(const std::string& run_dir, const std::string& name) {
  MakeDirectories((fs::path(run_dir) / "figures").string());
  return (fs::path(run_dir) / "figures" / name).string();
}

}  // namespace

void WriteAlignRun(const std::string& run_dir, const Mesh& template_mesh, const AlignResult& result) {
  MakeDirectories(run_dir);
  WriteFileAtomically((fs::path(run_dir) / "align.json").string(), AlignResultToJson(result).dump(2) + "\n");
  WriteMesh((fs::path(run_dir) / "aligned.obj").string(),
            WithPositions(template_mesh, result.scan_from_template.Apply(template_mesh.positions)));
}

void WriteFitRun(const std::string& run_dir, const FitResult& result, const nlohmann::json& verdict) {
  MakeDirectories(run_dir);
  nlohmann::json fit_json = FitResultToJson(result);
  if (!verdict.is_null()) fit_json["verdict"] = verdict;
  WriteFileAtomically((fs::path(run_dir) / "fit.json").string(), fit_json.dump(2) + "\n");
  WriteMesh((fs::path(run_dir) / "fitted.obj").string(), result.fitted);
  std::string status;
  for (PairStatus pair : result.status) status += PairStatusName(pair) + "\n";
  WriteFileAtomically((fs::path(run_dir) / "pair_status.txt").string(), status);
  for (const StageReport& stage : result.stages) {
    if (stage.positions.rows() != result.fitted.num_vertices()) continue;
    MakeDirectories((fs::path(run_dir) / "stages").string());
    char name[32];
    std::snprintf(name, sizeof(name), "stage_%02d.obj", stage.stage);
    WriteMesh((fs::path(run_dir) / "stages" / name).string(), WithPositions(result.fitted, stage.positions));
  }
}

void WriteRunFlags(const std::string& run_dir,
                   const std::vector<std::pair<std::string, std::string>>& flags) {
  std::string text;
  for (const auto& [name, value] : flags) text += "--" + name + "=" + value + "\n";
  MakeDirectories(run_dir);
  WriteFileAtomically((fs::path(run_dir) / "flags.txt").string(), text);
}

void WriteRunTruth(const std::string& run_dir, const Sim3& true_scan_from_template, double face_width) {
  MakeDirectories(run_dir);
  WriteSim3Json((fs::path(run_dir) / "truth.json").string(), true_scan_from_template,
                {{"face_width", face_width}});
}

std::vector<Figure> MakeAlignFigures(const std::string& run_dir, const Mesh& template_mesh,
                                     const Mesh& scan, const AlignResult& result,
                                     const ViewFrame& template_frame, const PictureOptions& options) {
  Figure figure{"Alignment", "Template over the scan, start and final pose (Figure 1 insets)", {},
                "The template (blue) over the scan (grey) at the pose the SICP iterations started from "
                "and at the final pose. Start RMS " +
                    (result.rms_history.empty() ? std::string("?") : std::to_string(result.rms_history.front())) +
                    ", final " + (result.rms_history.empty() ? std::string("?") : std::to_string(result.rms_history.back())) +
                    " (scan units)."};
  const std::pair<const char*, const Sim3*> poses[] = {{"start", &result.initial_scan_from_template},
                                                       {"final", &result.scan_from_template}};
  for (const auto& [name, pose] : poses) {
    const Mesh moved = WithPositions(template_mesh, pose->Apply(template_mesh.positions));
    const ViewFrame frame = template_frame.Rotated(result.scan_from_template.rotation);
    for (View view : {View::kFront, View::kThreeQuarter}) {
      const std::string file = std::string("align_") + name + "_" + ViewName(view) + ".png";
      WritePng(FigurePath(run_dir, file),
               WithTitle(OverlayPicture(scan, moved, frame, view, options), name));
      figure.images.push_back("figures/" + file);
    }
  }
  return {figure};
}

std::vector<Figure> MakeFitFigures(const std::string& run_dir, const FitResult& result,
                                   const ViewFrame& scan_frame, const PictureOptions& options) {
  if (static_cast<int>(result.status.size()) != result.fitted.num_vertices()) return {};
  struct Reason {
    PairStatus status;
    const char* name;
    Rgb color;
  };
  const Reason reasons[] = {{PairStatus::kAccepted, "accepted", Rgb(0.35, 0.75, 0.35)},
                            {PairStatus::kNormalAngle, "normal angle", Rgb(0.95, 0.60, 0.15)},
                            {PairStatus::kScanBoundary, "scan boundary", Rgb(0.85, 0.20, 0.20)},
                            {PairStatus::kTemplateBoundary, "template boundary", Rgb(0.55, 0.35, 0.75)},
                            {PairStatus::kDistance, "distance", Rgb(0.20, 0.45, 0.90)},
                            {PairStatus::kTrimmed, "trimmed", Rgb(0.40, 0.40, 0.40)}};
  Material material;
  material.source = Material::Source::kVertexColors;
  material.vertex_colors.resize(result.fitted.num_vertices(), 3);
  std::vector<int> counts(std::size(reasons), 0);
  for (int i = 0; i < result.fitted.num_vertices(); ++i) {
    for (size_t r = 0; r < std::size(reasons); ++r) {
      if (reasons[r].status == result.status[i]) {
        material.vertex_colors.row(i) = reasons[r].color.transpose();
        ++counts[r];
      }
    }
  }
  // Legend: a swatch and "name (count)" per reason.
  const int scale = 2, line = 14 * scale, swatch = 10 * scale;
  std::vector<std::string> entries;
  int text_width = 0;
  for (size_t r = 0; r < std::size(reasons); ++r) {
    entries.push_back(std::string(reasons[r].name) + " (" + std::to_string(counts[r]) + ")");
    text_width = std::max(text_width, TextWidth(entries.back(), scale));
  }
  Image legend = MakeImage(3 * swatch / 2 + text_width + 16, line * static_cast<int>(entries.size()) + line / 2,
                           Rgb(1, 1, 1));
  for (size_t r = 0; r < entries.size(); ++r) {
    const int y = line / 2 + static_cast<int>(r) * line;
    FillRect(&legend, 8, y - 2, 8 + swatch, y - 2 + swatch, reasons[r].color);
    DrawText(&legend, 8 + 3 * swatch / 2, y, entries[r], Rgb(0, 0, 0), scale);
  }
  Figure figure{"Fit", "Pairs kept and rejected", {},
                "Why each fitted vertex's final closest-point pair was kept or rejected. Rejected vertices have no "
                "data term: they follow the shell's smooth extension of their neighbours."};
  const RenderOptions render = options.Render();
  for (View view : {View::kFront, View::kThreeQuarter}) {
    const Camera camera = FrameView(result.fitted.positions, scan_frame, ViewYawDeg(view),
                                    static_cast<double>(options.width) / options.height, options.projection, options.margin);
    const std::string file = "pairs_" + ViewName(view) + ".png";
    WritePng(FigurePath(run_dir, file), RenderMesh(result.fitted, material, camera, render));
    figure.images.push_back("figures/" + file);
  }
  WritePng(FigurePath(run_dir, "pairs_legend.png"), legend);
  figure.images.push_back("figures/pairs_legend.png");
  return {figure};
}

}  // namespace facefit
