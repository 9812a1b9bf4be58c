// facefit demo: the whole pipeline on a synthetic face in under a minute, then a report.
//
//   1. a template (the synthetic face model's mean face) and a scan of another face with scalp,
//      hair, ears, neck, shoulders, holes, noise and colour, in centimetres under a random
//      rotation and translation (so scan_from_template is a true similarity, scale 0.1);
//   2. Align (SICP behind a global search), 3. Fit (thin shell, annealed);
//   4. the scan's texture on the fit (eq. 6) and baked into the template's UV layout (texture/),
//      measured against the person's true colours;
//   5. a personal rig: the face model's expressions made for the template carried onto the fit
//      by deformation transfer (rig.glb), measured against the scanned person wearing them;
//   6. the run directory (render/report.h's convention) and its HTML report, and the headline
//      numbers against the known truth.
// With the shared data folder present, the same is done on MeshMonk's real demoFace scan.
#include <gflags/gflags.h>
#include <glog/logging.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <iostream>
#include <sstream>

#include "apps/command.h"
#include "apps/flags_common.h"
#include "apps/flags_fit.h"
#include "apps/flags_report.h"
#include "apps/flags_sicp.h"
#include "apps/flags_texture.h"
#include "apps/run_report.h"
#include "facefit/io/gltf.h"
#include "facefit/io/image.h"
#include "facefit/io/read_mesh.h"
#include "facefit/pipeline/align.h"
#include "facefit/pipeline/expressions.h"
#include "facefit/pipeline/fit.h"
#include "facefit/pipeline/texture.h"
#include "facefit/render/plot.h"
#include "facefit/render/report.h"
#include "facefit/synth/face_model.h"
#include "facefit/synth/synth_case.h"
#include "facefit/util/atomic_file.h"
#include "facefit/util/errors.h"
#include "facefit/util/stopwatch.h"
#include "solvers/closed_form/umeyama.h"

DEFINE_int32(demo_template_vertices, 6000,
             "Vertices of the demo's synthetic template (500..200000); more is slower.");
DEFINE_string(demo_real, "auto",
              "Also fit MeshMonk's real demoFace scan with its Template.obj. Options are: "
              "auto (when the data folder has them)|on (fail without them)|off.");
DEFINE_bool(demo_synthetic, true,
            "Run the synthetic face (true) or only the real scan (false, needs the data folder).");
DEFINE_string(data_dir, "",
              "The shared data folder (holding meshmonk/); empty looks for ../shared/data from "
              "the current directory.");

namespace facefit::app {
namespace {
namespace fs = std::filesystem;

std::string Seconds(double seconds) {
  char buffer[32];
  std::snprintf(buffer, sizeof(buffer), "%.2f s", seconds);
  return buffer;
}

// What a run adds to its report after the fit (figures written into the run directory).
using AfterFit = std::function<std::vector<Figure>(const AlignResult&, const FitResult&)>;

// Align, fit and report one run; `run_dir` already holds the scan side (scan, truth). Returns
// the report's summary.
RunSummary AlignFitReport(const std::string& run_dir, const Mesh& template_mesh, const Mesh& scan,
                          const std::vector<std::pair<std::string, std::string>>& flags,
                          ReportOptions report_options, const AfterFit& after_fit = nullptr) {
  const SicpOptions sicp = SicpOptionsFromFlags();
  std::cout << "  align (SICP, init=" << ToString(sicp.init) << ") ..." << std::flush;
  const AlignResult align = Align(template_mesh, scan, sicp);
  std::cout << " " << align.iterations << " iterations, RMS "
            << (align.rms_history.empty() ? 0.0 : align.rms_history.back()) << ", scale "
            << align.scan_from_template.scale << ", " << Seconds(align.seconds)
            << (align.warning.empty() ? "" : " WARNING: " + align.warning) << std::endl;
  ShellFitOptions fit_options = ShellFitOptionsFromFlags();
  fit_options.keep_stage_positions = true;  // Figure 2 shows every stage.
  std::cout << "  fit (thin shell, " << fit_options.schedule.stages << " stages) ..." << std::flush;
  const FitResult fit = Fit(template_mesh, scan, align.scan_from_template, fit_options);
  std::cout << " RMS " << fit.rms << ", " << static_cast<int>(100 * fit.accepted_fraction + 0.5)
            << " % of vertices matched, " << Seconds(fit.seconds) << std::endl;
  if (after_fit) {
    const std::vector<Figure> figures = after_fit(align, fit);
    report_options.extra_figures.insert(report_options.extra_figures.end(), figures.begin(),
                                        figures.end());
  }

  const Stopwatch stopwatch;
  const RunSummary summary =
      WriteRunWithReport(run_dir, template_mesh, scan, align, &fit,
                         VerdictJson(template_mesh, align, fit, /*print=*/true), flags,
                         report_options);
  std::cout << "  report " << Seconds(stopwatch.Seconds()) << std::endl;
  return summary;
}

// Step 5: the face model's expressions (made for the template, the mean face) transferred onto
// the fit, written as D/rig.glb with step 4's atlas, and compared with the scanned person
// wearing each of them (the model's expression on that identity, in the scan's frame: exact
// ground truth). Returns the report's figure: four of the expressions, front view.
std::vector<Figure> TransferOntoFit(const std::string& run_dir, const FaceModel& model,
                                    const FaceIdentity& identity, const ScanCase& scan_case,
                                    double mm_per_unit, const ReportOptions& options,
                                    const AlignResult& align, const FitResult& fit,
                                    const Image& atlas) {
  ExpressionSet set;
  for (const std::string& name : ExpressionNames()) {
    set.names.push_back(name);
    set.shapes.push_back(model.Generate(FaceIdentity::Mean(), {{name, 1.0}}));
  }
  const TransferRun run =
      TransferExpressions(model.template_mesh(), set, fit.fitted, DeformationTransferOptions());
  // The person's neutral maps onto the ground truth by the case's similarity (exactly).
  const Points person = model.Generate(identity);
  const int n = static_cast<int>(person.rows());
  Sim3 scan_from_person;
  CHECK(EstimateSimilarityPointToPoint(person, scan_case.ground_truth.positions,
                                       Eigen::VectorXd::Ones(n), ScaleBounds(), true,
                                       &scan_from_person));
  CHECK_LT((scan_from_person.Apply(person) - scan_case.ground_truth.positions).cwiseAbs().maxCoeff(),
           1e-9 * scan_from_person.scale * (person.colwise().maxCoeff() - person.colwise().minCoeff()).norm())
      << "the case's identity is not the seed's";
  const auto mean_error = [&](const Points& a, const Points& b) {
    return (a - b).rowwise().norm().mean() * mm_per_unit;
  };
  const double neutral_error = mean_error(fit.fitted.positions, scan_case.ground_truth.positions);
  double transferred_error = 0.0;
  for (size_t e = 0; e < set.names.size(); ++e) {
    const Points wearing = scan_from_person.Apply(model.Generate(identity, {{set.names[e], 1.0}}));
    transferred_error += mean_error(run.shapes[e], wearing) / set.names.size();
  }
  MorphRig rig;
  rig.base = fit.fitted;
  rig.target_names = set.names;
  rig.targets = run.shapes;
  rig.metres_per_unit = 0.001 * mm_per_unit;
  rig.texture = atlas;
  WriteRigGlb((fs::path(run_dir) / "rig.glb").string(), rig);
  std::cout << "  rig: " << set.names.size() << " expressions transferred onto the fit in "
            << Seconds(run.setup_seconds + run.transfer_seconds) << "; against the person wearing them "
            << transferred_error << " mm mean (the neutral fit: " << neutral_error << " mm); "
            << (fs::path(run_dir) / "rig.glb").string() << std::endl;

  Figure figure;
  figure.section = "Expressions";
  figure.title = "Expressions of the template transferred onto the fit (rig.glb)";
  const ViewFrame frame = options.template_frame.Rotated(align.scan_from_template.rotation);
  fs::create_directories(fs::path(run_dir) / "figures");
  for (const char* name : {"jaw_open", "smile_left", "brow_raise", "pucker"}) {
    const size_t e = std::find(set.names.begin(), set.names.end(), name) - set.names.begin();
    if (e == set.names.size()) continue;
    Mesh wearing = fit.fitted;
    wearing.positions = run.shapes[e];
    wearing.colors.resize(0, 3);
    wearing.normals.resize(0, 3);
    const std::string image = std::string("figures/expression_") + name + ".png";
    WritePng((fs::path(run_dir) / image).string(),
             ShadedPicture(wearing, frame, View::kFront, options.pictures));
    figure.images.push_back(image);
  }
  std::ostringstream caption;
  caption.precision(3);
  caption << "jaw_open, smile_left, brow_raise, pucker: deformation transfer (method.md section 4) "
             "of the face model's expressions, made for the template, onto this fit. Against the "
             "scanned person wearing them (exact ground truth), the "
          << set.names.size() << " expressions are " << transferred_error
          << " mm off on average; the neutral fit is " << neutral_error
          << " mm off. rig.glb holds the fit with every expression as a named morph target.";
  figure.caption = caption.str();
  return {figure};
}

// Step 4: the scan's texture reconstructed on the fit (eq. 6, the fit's factorisation) and baked
// into the template's UV layout, in D/texture/; its colour error against the person's true
// colours on the vertices the scan measured. Returns the report's Texture figures.
std::vector<Figure> TextureOntoFit(const std::string& run_dir, const ScanCase& scan_case,
                                   const ReportOptions& options, const AlignResult& align,
                                   const FitResult& fit, Image* atlas) {
  // The written case (scan.ply naming scan_texture.png) is what a user would texture from.
  const Mesh scan = ReadMesh((fs::path(run_dir) / "scan.ply").string());
  const ScanAppearance appearance(scan, "scan.ply", TextureOptionsFromFlags());
  const TextureRun run = TextureOfFit((fs::path(run_dir) / "texture").string(), fit, appearance,
                                      scan, ShellFitOptionsFromFlags(), TextureOptionsFromFlags());
  const std::vector<bool> measured(scan_case.ground_truth_visible.begin(),
                                   scan_case.ground_truth_visible.end());
  std::cout << "  texture: " << run.result.num_targets
            << " vertices coloured from the scan's image, atlas " << run.result.atlas.width
            << "^2 in " << Seconds(run.result.seconds) << "; against the person's true colours "
            << MeanColorError(run.result.colors, scan_case.ground_truth.colors, measured)
            << " of 255 mean on the " << std::count(measured.begin(), measured.end(), true)
            << " measured vertices" << std::endl;
  *atlas = run.result.atlas;
  return MakeTextureFigures(run_dir, fit.fitted, scan, run, appearance, {},
                            options.template_frame.Rotated(align.scan_from_template.rotation),
                            options.pictures);
}

std::string DataDir() {
  if (!FLAGS_data_dir.empty()) {
    if (!fs::is_directory(FLAGS_data_dir)) {
      ThrowExpected("--data_dir", "an existing folder", "'" + FLAGS_data_dir + "'");
    }
    return FLAGS_data_dir;
  }
  return fs::is_directory("../shared/data") ? "../shared/data" : "";
}

// Links to the run reports, one page.
void WriteIndex(const std::string& out_dir, const std::vector<std::pair<std::string, std::string>>& runs) {
  std::ostringstream html;
  html << HtmlPageStart("facefit demo") << "<h1>facefit demo</h1>\n<ul>\n";
  for (const auto& [dir, description] : runs) {
    html << "<li><a href=\"" << dir << "/report/index.html\">" << description << "</a>";
    if (fs::is_regular_file(fs::path(out_dir) / dir / "report" / "viewer.html")) {
      html << " (<a href=\"" << dir << "/report/viewer.html\">3D view</a>)";
    }
    html << "</li>\n";
  }
  html << "</ul>\n" << HtmlPageEnd();
  WriteFileAtomically((fs::path(out_dir) / "index.html").string(), html.str());
}

int RunDemo(const std::vector<std::string>& positional) {
  if (!positional.empty()) {
    throw InputError("facefit demo takes no positional arguments (found '" + positional[0] + "')");
  }
  if (FLAGS_demo_real != "auto" && FLAGS_demo_real != "on" && FLAGS_demo_real != "off") {
    ThrowExpected("--demo_real", "one of auto|on|off", "'" + FLAGS_demo_real + "'");
  }
  // Every input is checked before any work starts.
  const std::string out_dir = FLAGS_out_dir.empty() ? "demo_out" : FLAGS_out_dir;
  const ReportOptions report_options = ReportOptionsFromFlags();
  const std::string data_dir = FLAGS_demo_real == "off" ? "" : DataDir();
  const fs::path meshmonk = fs::path(data_dir) / "meshmonk";
  const bool have_real = !data_dir.empty() && fs::is_regular_file(meshmonk / "Template.obj") &&
                         fs::is_regular_file(meshmonk / "demoFace.obj");
  if (FLAGS_demo_real == "on" && !have_real) {
    ThrowExpected("--demo_real=on", "meshmonk/Template.obj and meshmonk/demoFace.obj in the data folder",
                  data_dir.empty() ? "no data folder" : "'" + data_dir + "' without them");
  }
  if (!FLAGS_demo_synthetic && !have_real) {
    ThrowExpected("--demo_synthetic=false", "the real scan to run instead (see --demo_real)", "no real scan");
  }
  TemplateOptions template_options;
  template_options.target_vertices = FLAGS_demo_template_vertices;
  try {
    template_options.Check();
  } catch (const InputError& error) {
    throw InputError(std::string("--demo_template_vertices: ") + error.what());
  }
  MakeDirectories(out_dir);
  const Stopwatch stopwatch;
  std::vector<std::pair<std::string, std::string>> runs;
  std::cout << "facefit demo -> " << out_dir << std::endl;

  // 1. A synthetic template and scan with known truth.
  if (FLAGS_demo_synthetic) {
    const std::string synth_dir = (fs::path(out_dir) / "synthetic").string();
    std::cout << "[1/2] synthetic face (seed " << FLAGS_seed
              << "): template, scan with scalp, hair, neck, shoulders, holes, noise and colour, "
                 "in cm under a random pose"
              << std::endl;
    const FaceModel model(template_options);
    CaseOptions case_options;
    case_options.unit = "cm";
    const ScanCase scan_case = MakeSynthScanCase(model, SynthFaceOptions(), case_options, FLAGS_seed);
    // The case folder (scan.ply, ground_truth.*, case.json) is the run directory.
    WriteScanCase(synth_dir, scan_case, "ply");
    std::cout << "  template " << model.num_vertices() << " vertices; scan "
              << scan_case.scan.num_vertices() << " vertices; true scale "
              << scan_case.scan_from_template.scale << ", rotation "
              << RotationAngleDeg(Eigen::Matrix3d::Identity(), scan_case.scan_from_template.rotation)
              << " deg" << std::endl;
    const std::vector<std::pair<std::string, std::string>> synth_flags = {
        {"seed", std::to_string(FLAGS_seed)},
        {"demo_template_vertices", std::to_string(FLAGS_demo_template_vertices)},
        {"template", (fs::path(synth_dir) / "template.obj").string()},
        {"scan", (fs::path(synth_dir) / "scan.ply").string()}};
    const FaceIdentity identity = SynthIdentity(SynthFaceOptions(), FLAGS_seed);
    const double mm_per_unit = 1.0 / case_options.ScanUnitsPerMm();
    const AfterFit texture_and_rig = [&](const AlignResult& align, const FitResult& fit) {
      Image atlas;
      std::vector<Figure> figures =
          TextureOntoFit(synth_dir, scan_case, report_options, align, fit, &atlas);
      for (const Figure& figure : TransferOntoFit(synth_dir, model, identity, scan_case,
                                                  mm_per_unit, report_options, align, fit, atlas)) {
        figures.push_back(figure);
      }
      return figures;
    };
    const RunSummary synthetic = AlignFitReport(synth_dir, model.template_mesh(), scan_case.scan,
                                                synth_flags, report_options, texture_and_rig);
    runs.emplace_back("synthetic", "Synthetic face, seed " + std::to_string(FLAGS_seed) + " (ground truth known)");
    std::cout << FormatRunSummary(synthetic) << std::flush;
  } else {
    std::cout << "[1/2] synthetic face skipped (--demo_synthetic=false)" << std::endl;
  }

  // 2. Real data, when present.
  if (have_real) {
    const std::string real_dir = (fs::path(out_dir) / "meshmonk").string();
    MakeDirectories(real_dir);
    std::cout << "[2/2] real scan: MeshMonk demoFace.obj with MeshMonk Template.obj (mm, no ground truth)"
              << std::endl;
    const std::string template_path = fs::absolute(meshmonk / "Template.obj").string();
    const std::string scan_path = fs::absolute(meshmonk / "demoFace.obj").string();
    const Mesh template_mesh = ReadMesh(template_path);
    const Mesh scan = ReadMesh(scan_path);
    ReportOptions real_options = report_options;
    real_options.unit = "mm";  // MeshMonk's data is in millimetres (shared/data/README.md).
    const RunSummary real = AlignFitReport(real_dir, template_mesh, scan,
                                           {{"template", template_path}, {"scan", scan_path}}, real_options);
    runs.emplace_back("meshmonk", "MeshMonk demoFace (real scan)");
    std::cout << FormatRunSummary(real) << std::flush;
  } else {
    std::cout << "[2/2] real scan skipped ("
              << (FLAGS_demo_real == "off" ? "--demo_real=off" : "no ../shared/data/meshmonk; see --data_dir")
              << ")" << std::endl;
  }
  WriteIndex(out_dir, runs);
  std::cout << "demo done in " << Seconds(stopwatch.Seconds()) << ": open "
            << (fs::path(out_dir) / "index.html").string() << std::endl;
  return 0;
}

}  // namespace

FACEFIT_REGISTER_COMMAND(
    "demo",
    "Run the whole pipeline on a synthetic face (and a real one when present), with a report.",
    "[--out_dir=demo_out] [--seed=1] [--demo_real=auto|on|off]",
    {"cmd_demo.cc", "flags_report.cc", "flags_fit.cc", "flags_sicp.cc", "flags_loss.cc",
     "flags_texture.cc", "out_dir", "seed"},
    RunDemo);

}  // namespace facefit::app
