#pragma once
// The run directory and HTML report of one align (and optionally fit) run, shared by
// `facefit align --report`, `facefit fit --report` and `facefit demo` (layout: render/report.h).
#include <string>
#include <utility>
#include <vector>

#include "facefit/mesh/mesh.h"
#include "facefit/pipeline/align.h"
#include "facefit/pipeline/fit.h"
#include "facefit/render/report.h"
#include <nlohmann/json.hpp>

namespace facefit::app {

// Every facefit flag the user set (command line or flagfile), as name/value pairs for
// D/flags.txt; --flagfile itself is left out because its flags are listed one by one.
std::vector<std::pair<std::string, std::string>> SetFlags();

// Writes the template, the alignment, the fit (when `fit` is not null) with its `verdict`
// (VerdictJson), flags.txt and the figures into `run_dir`, then D/report/index.html. Returns the
// report's summary.
RunSummary WriteRunWithReport(const std::string& run_dir, const Mesh& template_mesh,
                              const Mesh& scan, const AlignResult& align, const FitResult* fit,
                              const nlohmann::json& verdict,
                              const std::vector<std::pair<std::string, std::string>>& flags,
                              const ReportOptions& options);

// The verdict (pipeline/verdict.h, default bounds) on `fit`, which started from
// align.scan_from_template, as JSON; printed as one line ("verdict: ok" or "verdict: suspect:
// reason; reason") when `print`.
nlohmann::json VerdictJson(const Mesh& template_mesh, const AlignResult& align,
                           const FitResult& fit, bool print);

// The run directory of align/fit --report: --out_dir when set, else the folder of `output`.
std::string ReportRunDir(const std::string& out_dir, const std::string& output);

// Throws InputError when a file WriteRunWithReport writes into `run_dir` is one of `inputs`.
void CheckRunDirOutputs(const std::string& run_dir, const std::vector<std::string>& inputs);

}  // namespace facefit::app
