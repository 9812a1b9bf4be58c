#pragma once
// The browser check of the report's 3D view: tests/tools/viewer_check.cjs drives Debian's
// chromium headless through playwright-core (pinned in tests/tools/package-lock.json), with every
// request outside file:// blocked, and prints one JSON line of named checks.
#include <nlohmann/json.hpp>
#include <string>

#include "support/node_tools.h"

namespace facefit::testing {

struct ViewerCheck {
  bool ran = false;
  std::string why_not;    // When !ran: what is missing.
  nlohmann::json result;  // When ran: the JSON line ("ok", "checks", "ready_ms", ...).
  std::string output;     // Everything the script printed.
};

// Runs the check on `html` with `options` (viewer_check.cjs flags, e.g. "--hide=scan"), its
// screenshots into `out_dir`.
ViewerCheck RunViewerCheck(const std::string& html, const std::string& out_dir,
                           const std::string& options);

// The scene (window.FACEFIT_SCENE) of a viewer.html, parsed.
nlohmann::json ReadViewerScene(const std::string& path);

// Every check's name, verdict and detail, one per line.
std::string DescribeChecks(const nlohmann::json& result);

}  // namespace facefit::testing

// Runs the browser check and expects every check to pass.
#define FACEFIT_EXPECT_VIEWER_CHECKS(html, out_dir, options)                             \
  do {                                                                                   \
    const ::facefit::testing::ViewerCheck check =                                        \
        ::facefit::testing::RunViewerCheck(html, out_dir, options);                      \
    if (!check.ran)                                                                      \
      FACEFIT_SKIP_WITHOUT_NODE_TOOL("the browser check did not run: " + check.why_not); \
    EXPECT_TRUE(check.result.value("ok", false))                                         \
        << ::facefit::testing::DescribeChecks(check.result) << check.output;             \
    std::printf("%s", ::facefit::testing::DescribeChecks(check.result).c_str());         \
  } while (0)
