#pragma once
// Shared helpers for tests: the shared data folder, temporary directories, small analytic meshes.

#include <string>

#include "facefit/mesh/mesh.h"

namespace facefit::testing {

// `../shared/data` beside the checkout, or $FACEFIT_DATA_DIR when set. Empty when absent.
std::string SharedDataDir();

// A fresh empty directory under the system temp dir, unique per call.
std::string MakeTempDir(const std::string& prefix);

// Regular grid of (nx+1) x (ny+1) vertices over [0, width] x [0, height] in the z = 0 plane,
// two triangles per cell, counter-clockwise seen from +z.
Mesh MakeGrid(int nx, int ny, double width, double height);

// UV sphere of the given radius centred at the origin, outward-facing triangles.
Mesh MakeSphere(int stacks, int slices, double radius);

// Runs `command` through the shell, returns its exit code; stdout+stderr into *output if given.
int RunCommand(const std::string& command, std::string* output = nullptr);

// Path of the built facefit executable.
std::string FacefitBinary();

// What a run of the facefit executable gave.
struct Outcome {
  int exit_code = -1;
  std::string output;  // stdout and stderr.
};
// Runs `facefit <arguments>` through the shell.
Outcome RunFacefit(const std::string& arguments);

// The checkout the tests were built from (for its scripts/ and tests/tools/).
std::string SourceDir();

// The whole file's bytes; empty when it cannot be read.
std::string ReadFile(const std::string& path);

}  // namespace facefit::testing

// Skips the test with a clear message when the shared data folder is missing.
#define FACEFIT_REQUIRE_SHARED_DATA()                                                   \
  do {                                                                                  \
    if (::facefit::testing::SharedDataDir().empty()) {                                  \
      GTEST_SKIP() << "needs ../shared/data beside the checkout (or FACEFIT_DATA_DIR); " \
                      "it is absent, so this test did not run";                         \
    }                                                                                   \
  } while (0)
