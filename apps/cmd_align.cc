// facefit align: the SICP similarity that moves a face template onto a range scan
// (src/facefit/pipeline/align.h).

#include <gflags/gflags.h>
#include <glog/logging.h>

#include <filesystem>
#include <iomanip>
#include <iostream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "apps/command.h"
#include "apps/flags_common.h"
#include "apps/flags_report.h"
#include "apps/flags_sicp.h"
#include "apps/run_report.h"
#include "facefit/io/read_mesh.h"
#include "facefit/io/transform_json.h"
#include "facefit/pipeline/align.h"
#include "facefit/pipeline/figures.h"
#include "facefit/util/atomic_file.h"
#include "facefit/util/errors.h"

DEFINE_string(out_transform, "",
              "Output JSON of the alignment: scale, rotation (3x3 row-major), translation of "
              "scan_from_template (p_scan = scale R p_template + t, scan units), rms_history, "
              "iterations, converged, seconds, warning. Written atomically.");

namespace facefit::app {
namespace {

// The template moved into the scan's frame, vertex order and every attribute kept.
Mesh MovedTemplate(const Mesh& template_mesh, const Sim3& scan_from_template) {
  Mesh moved = template_mesh;
  moved.positions = scan_from_template.Apply(template_mesh.positions);
  if (moved.has_normals()) moved.normals = scan_from_template.Rotate(template_mesh.normals);
  return moved;
}

nlohmann::json ResultJson(const AlignResult& result) {
  nlohmann::json extra;
  extra["transform"] = "scan_from_template";
  extra["rms_history"] = result.rms_history;
  extra["iterations"] = result.iterations;
  extra["converged"] = result.converged;
  extra["seconds"] = result.seconds;
  extra["warning"] = result.warning;
  extra["inlier_fraction"] = result.inlier_fraction;
  extra["initial"] = Sim3ToJson(result.initial_scan_from_template);
  extra["stretch"] = StretchJson(result);
  return extra;
}

void PrintReport(const AlignResult& result) {
  const Sim3& pose = result.scan_from_template;
  std::ostringstream out;
  out << std::setprecision(6) << "align: scale " << pose.scale << ", rotation "
      << std::setprecision(4) << RotationAngleDeg(Eigen::Matrix3d::Identity(), pose.rotation)
      << " deg, RMS ";
  if (result.rms_history.empty()) {
    out << "n/a";
  } else {
    out << std::setprecision(4) << result.rms_history.front() << " -> " << result.rms_history.back()
        << " (scan units)";
  }
  out << ", " << result.iterations << " iterations, " << std::setprecision(3) << result.seconds
      << " s, inliers " << std::setprecision(3) << result.inlier_fraction << ", stretches "
      << (result.stretched.stretch / pose.scale).transpose() << ", converged "
      << (result.converged ? "yes" : "no") << "\n";
  std::cout << out.str();
  if (!result.warning.empty()) std::cerr << "align: WARNING: " << result.warning << "\n";
  VLOG(1) << "align: start scale " << result.initial_scan_from_template.scale << ", rotation "
          << RotationAngleDeg(Eigen::Matrix3d::Identity(),
                              result.initial_scan_from_template.rotation)
          << " deg; " << result.hypotheses << " hypotheses; index " << result.index_seconds
          << " s, search " << result.search_seconds << " s";
  for (size_t k = 0; k < result.history.size(); ++k) {
    const SicpIterationReport& it = result.history[k];
    VLOG(1) << "  iteration " << k << ": rms " << it.rms << ", pairs " << it.accepted << "/"
            << it.pairs << ", scale " << it.scale << ", rotation step " << it.rotation_step_deg
            << " deg";
  }
}

int RunAlign(const std::vector<std::string>& positional) {
  if (!positional.empty()) {
    ThrowExpected("facefit align", "no positional arguments", "'" + positional[0] + "'");
  }
  if (FLAGS_template.empty()) ThrowExpected("--template", "a mesh file", "nothing");
  if (FLAGS_scan.empty()) ThrowExpected("--scan", "a mesh file", "nothing");
  const SicpOptions options = SicpOptionsFromFlags();
  const std::vector<std::string> inputs = {FLAGS_template, FLAGS_scan};
  if (!FLAGS_out_mesh.empty()) CheckOutputIsNotInput(FLAGS_out_mesh, inputs);
  if (!FLAGS_out_transform.empty()) CheckOutputIsNotInput(FLAGS_out_transform, inputs);
  if (!FLAGS_out_mesh.empty()) MeshFormatOf(FLAGS_out_mesh);  // Refuse a bad extension early.
  for (const std::string& output : {FLAGS_out_mesh, FLAGS_out_transform}) {
    if (!output.empty()) CheckOutputFolderExists(output);
  }
  if (FLAGS_report && FLAGS_out_dir.empty() && FLAGS_out_transform.empty() && FLAGS_out_mesh.empty()) {
    ThrowExpected("--report", "--out_dir (or an output whose folder becomes the run directory)",
                  "no output");
  }
  const std::string run_dir =
      FLAGS_report ? ReportRunDir(FLAGS_out_dir, FLAGS_out_transform.empty() ? FLAGS_out_mesh
                                                                            : FLAGS_out_transform)
                   : "";
  if (FLAGS_report) CheckRunDirOutputs(run_dir, inputs);
  const ReportOptions report_options = ReportOptionsFromFlags();

  const Mesh template_mesh = ReadMesh(FLAGS_template);
  const Mesh scan = ReadMesh(FLAGS_scan);
  const AlignResult result = Align(template_mesh, scan, options);
  PrintReport(result);
  if (!FLAGS_out_transform.empty()) {
    WriteSim3Json(FLAGS_out_transform, result.scan_from_template, ResultJson(result));
  }
  if (!FLAGS_out_mesh.empty()) {
    WriteMesh(FLAGS_out_mesh, MovedTemplate(template_mesh, result.scan_from_template));
  }
  if (FLAGS_report) {
    WriteRunWithReport(run_dir, template_mesh, scan, result, nullptr, nlohmann::json(), SetFlags(),
                       report_options);
    std::cout << "report: " << (std::filesystem::path(run_dir) / "report" / "index.html").string()
              << "\n";
  }
  return 0;
}

}  // namespace

FACEFIT_REGISTER_COMMAND("align", "Similarity (scale, rotation, translation) of a template onto a scan (SICP)",
                         "--template=T.obj --scan=S.ply [--out_mesh=A.obj] [--out_transform=X.json] "
                         "[--report [--out_dir=D]] [--flagfile=configs/paper.flags]",
                         {"cmd_align.cc", "template", "scan", "out_mesh", "out_dir", "seed",
                          "flags_sicp.cc", "flags_loss.cc", "flags_report.cc", "solver"},
                         RunAlign);

}  // namespace facefit::app
