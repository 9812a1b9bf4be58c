// See run_report.h.
#include "apps/run_report.h"

#include <gflags/gflags.h>

#include <cstdio>
#include <filesystem>

#include "facefit/io/read_mesh.h"
#include "facefit/pipeline/figures.h"
#include "facefit/pipeline/verdict.h"
#include "facefit/util/atomic_file.h"

namespace facefit::app {

std::vector<std::pair<std::string, std::string>> SetFlags() {
  std::vector<gflags::CommandLineFlagInfo> all;
  gflags::GetAllFlags(&all);
  std::vector<std::pair<std::string, std::string>> set;
  for (const gflags::CommandLineFlagInfo& flag : all) {
    // Only facefit's own flags: glog's (logtostderr, set by main) do not redo a run.
    const bool ours = flag.filename.find("apps/") != std::string::npos;
    if (!flag.is_default && ours) set.emplace_back(flag.name, flag.current_value);
  }
  return set;
}

RunSummary WriteRunWithReport(const std::string& run_dir, const Mesh& template_mesh,
                              const Mesh& scan, const AlignResult& align, const FitResult* fit,
                              const nlohmann::json& verdict,
                              const std::vector<std::pair<std::string, std::string>>& flags,
                              const ReportOptions& options) {
  MakeDirectories(run_dir);
  WriteMesh((std::filesystem::path(run_dir) / "template.obj").string(), template_mesh);
  WriteAlignRun(run_dir, template_mesh, align);
  if (fit != nullptr) WriteFitRun(run_dir, *fit, verdict);
  WriteRunFlags(run_dir, flags);
  std::vector<Figure> figures = MakeAlignFigures(run_dir, template_mesh, scan, align,
                                                 options.template_frame, options.pictures);
  if (fit != nullptr) {
    const ViewFrame scan_frame = options.template_frame.Rotated(align.scan_from_template.rotation);
    for (Figure& figure : MakeFitFigures(run_dir, *fit, scan_frame, options.pictures)) {
      figures.push_back(figure);
    }
  }
  WriteFigures(run_dir, figures);
  return WriteRunReport(run_dir, options);
}

nlohmann::json VerdictJson(const Mesh& template_mesh, const AlignResult& align,
                           const FitResult& fit, bool print) {
  const VerdictOptions options;
  const FitVerdict verdict =
      JudgeFit(template_mesh, MakeVerdictTemplate(template_mesh, options, &align.template_mirror),
               align.stretched, fit, align.warning, options);
  if (print) {
    std::string reasons;
    for (const std::string& reason : verdict.reasons) reasons += (reasons.empty() ? ": " : "; ") + reason;
    std::printf("verdict: %s%s\n", verdict.ok ? "ok" : "suspect", reasons.c_str());
  }
  return VerdictToJson(verdict, options);
}

std::string ReportRunDir(const std::string& out_dir, const std::string& output) {
  if (!out_dir.empty()) return out_dir;
  const std::filesystem::path parent = std::filesystem::path(output).parent_path();
  return parent.empty() ? "." : parent.string();
}

void CheckRunDirOutputs(const std::string& run_dir, const std::vector<std::string>& inputs) {
  for (const char* name : {"template.obj", "aligned.obj", "fitted.obj", "align.json", "fit.json",
                           "flags.txt", "figures.json", "pair_status.txt"}) {
    CheckOutputIsNotInput((std::filesystem::path(run_dir) / name).string(), inputs);
  }
}

}  // namespace facefit::app
