#pragma once
// Tests that need the Node tooling of tests/tools (npm, pinned by its package-lock.json).
#include <cstdlib>
#include <filesystem>
#include <string>

#include "support/test_data.h"

namespace facefit::testing {

// Why the Node tool `package` of tests/tools cannot run ("" when it can): no `node`, or the
// package not installed under tests/tools/node_modules.
inline std::string NodeToolMissing(const std::string& package) {
  if (RunCommand("node --version > /dev/null 2>&1") != 0) {
    return "no `node` on PATH (scripts/install_deps.sh installs Debian's nodejs)";
  }
  if (!std::filesystem::exists(std::filesystem::path(SourceDir()) / "tests/tools/node_modules" /
                               package)) {
    return "tests/tools/node_modules/" + package +
           " is missing (`npm ci` in tests/tools; scripts/install_deps.sh runs it when the npm "
           "registry is reachable)";
  }
  return "";
}

}  // namespace facefit::testing

// Skips the test with `why` unless FACEFIT_REQUIRE_NODE_TOOLS=1 (CI sets it), which fails it: the
// Node tooling (glTF validator, browser check) must run there.
#define FACEFIT_SKIP_WITHOUT_NODE_TOOL(why)                                 \
  do {                                                                      \
    const char* require = std::getenv("FACEFIT_REQUIRE_NODE_TOOLS");        \
    if (require != nullptr && std::string(require) == "1") FAIL() << (why); \
    GTEST_SKIP() << (why);                                                  \
  } while (0)
