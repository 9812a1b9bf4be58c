// facefit report: collects a run directory's outputs into D/report/index.html.
#include <gflags/gflags.h>

#include <iostream>

#include "apps/command.h"
#include "apps/flags_report.h"
#include "facefit/render/report.h"
#include "facefit/util/errors.h"

DEFINE_string(run_dir, "",
              "Run directory to report on (the --out_dir of align, fit or demo); the report goes "
              "to RUN_DIR/report/index.html. See src/facefit/render/report.h for the files read.");

namespace facefit::app {
namespace {

int RunReport(const std::vector<std::string>& positional) {
  if (!positional.empty()) {
    throw InputError("facefit report takes no positional arguments (found '" + positional[0] + "')");
  }
  if (FLAGS_run_dir.empty()) ThrowExpected("--run_dir", "a run directory", "nothing");
  const RunSummary summary = WriteRunReport(FLAGS_run_dir, ReportOptionsFromFlags());
  std::cout << FormatRunSummary(summary);
  return 0;
}

}  // namespace

FACEFIT_REGISTER_COMMAND("report", "Write a static HTML report of a run directory (pictures, metrics, flags).",
                         "--run_dir=D [--report_colormap=turbo] [flags]",
                         {"cmd_report.cc", "flags_report.cc"}, RunReport);

}  // namespace facefit::app
