#pragma once
// The Khronos glTF Validator (npm gltf-validator, pinned in tests/tools/package-lock.json; installed by
// scripts/install_deps.sh with `npm ci`), run under Node on a file the test wrote.
#include <string>

#include "support/node_tools.h"

namespace facefit::testing {

struct GltfValidation {
  bool ran = false;
  std::string why_not;  // When !ran: what is missing.
  std::string report;   // When ran: the JSON line of tests/tools/validate_gltf.cjs.
  int errors = -1;      // numErrors of the report.
  int warnings = -1;
};

GltfValidation ValidateGltf(const std::string& path);

}  // namespace facefit::testing

// Validates `path`, expecting 0 errors. When Node or the validator is missing the test is skipped
// with the reason, unless FACEFIT_REQUIRE_NODE_TOOLS=1 (CI sets it), which makes it fail.
#define FACEFIT_EXPECT_VALID_GLTF(path)                                                           \
  do {                                                                                            \
    const ::facefit::testing::GltfValidation validation = ::facefit::testing::ValidateGltf(path); \
    if (!validation.ran) {                                                                        \
      FACEFIT_SKIP_WITHOUT_NODE_TOOL("the glTF validator did not run: " + validation.why_not);    \
    }                                                                                             \
    EXPECT_EQ(validation.errors, 0) << validation.report;                                         \
  } while (0)
