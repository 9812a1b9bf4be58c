#pragma once
// Tests that need the Node tooling of tests/tools (npm, pinned by its package-lock.json).
#include <cstdlib>
#include <string>

// Skips the test with `why` unless FACEFIT_REQUIRE_NODE_TOOLS=1 (CI sets it), which fails it: the
// Node tooling (glTF validator, browser check) must run there.
#define FACEFIT_SKIP_WITHOUT_NODE_TOOL(why)                                 \
  do {                                                                      \
    const char* require = std::getenv("FACEFIT_REQUIRE_NODE_TOOLS");        \
    if (require != nullptr && std::string(require) == "1") FAIL() << (why); \
    GTEST_SKIP() << (why);                                                  \
  } while (0)
