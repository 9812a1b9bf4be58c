// The bad-input catalogue across commands: every hostile input or impossible request gets exit
// code 2 and one clear message (or, where the input is valid but the fit cannot succeed, a result
// flagged `converged: false` with a warning), never an abort, a hang or a half-written output.

#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "facefit/io/image.h"
#include "facefit/io/read_mesh.h"
#include "facefit/io/transform_json.h"
#include "support/test_data.h"

namespace facefit {
namespace {

namespace fs = std::filesystem;
using testing::FacefitBinary;

struct Outcome {
  int exit_code = -1;
  std::string output;  // stdout and stderr.
};

Outcome Run(const std::string& arguments) {
  Outcome outcome;
  outcome.exit_code = testing::RunCommand(FacefitBinary() + " " + arguments, &outcome.output);
  return outcome;
}

// Exit 2 with one message that names `subject` (a flag, a file, a field), and no trace of an
// abort, an uncaught exception or a sanitizer report.
void ExpectRefused(const Outcome& outcome, const std::string& subject) {
  EXPECT_EQ(outcome.exit_code, 2) << outcome.output;
  EXPECT_NE(outcome.output.find(subject), std::string::npos)
      << "the message does not name " << subject << ":\n" << outcome.output;
  for (const char* crash : {"Check failed", "terminate called", "Aborted", "Sanitizer",
                            "runtime error", "stack trace"}) {
    EXPECT_EQ(outcome.output.find(crash), std::string::npos) << outcome.output;
  }
  EXPECT_EQ(outcome.output.find("error:"), outcome.output.rfind("error:"))
      << "more than one error message:\n" << outcome.output;
}

// true when `facefit help` lists `command`.
bool HasCommand(const std::string& command) {
  static const std::string help = Run("help").output;
  return help.find("\n  " + command + " ") != std::string::npos;
}

#define REQUIRE_COMMAND(name)                                                              \
  do {                                                                                     \
    if (!HasCommand(name)) GTEST_SKIP() << "facefit " name " does not exist yet";          \
  } while (0)

// Writes a mesh for a test input.
std::string WriteTestMesh(const std::string& dir, const std::string& name, const Mesh& mesh) {
  const std::string path = (fs::path(dir) / name).string();
  WriteMesh(path, mesh);
  return path;
}

// Points on one line: a mesh with only degenerate (zero-area) triangles.
Mesh CollinearMesh() {
  Mesh mesh;
  mesh.positions.resize(5, 3);
  for (int i = 0; i < 5; ++i) mesh.positions.row(i) << 10.0 * i, 5.0 * i, 0.0;
  mesh.triangles.resize(3, 3);
  mesh.triangles << 0, 1, 2, 1, 2, 3, 2, 3, 4;
  return mesh;
}

Mesh OneTriangle(double size) {
  Mesh mesh;
  mesh.positions.resize(3, 3);
  mesh.positions << 0, 0, 0, size, 0, 0, 0, size, 0;
  mesh.triangles.resize(1, 3);
  mesh.triangles << 0, 1, 2;
  return mesh;
}

// A regular file, so that any path "below" it cannot be created (root ignores permissions, so a
// read-only folder would not do in a container).
std::string PathUnderARegularFile(const std::string& dir) {
  const std::string file = (fs::path(dir) / "a_file").string();
  std::ofstream(file) << "not a folder\n";
  return file + "/out";
}

// --- Flags ---------------------------------------------------------------------------------

TEST(BadInput, OutOfRangeScannerFlagIsRefused) {
  const std::string dir = testing::MakeTempDir("bad_input");
  ExpectRefused(Run("synth-scan --out_dir=" + dir + "/o --scanner_rows=1"), "rows");
  ExpectRefused(Run("synth-scan --out_dir=" + dir + "/o --noise_sigma=nan"), "noise_sigma");
  ExpectRefused(Run("synth-scan --out_dir=" + dir + "/o --hole_count=-3"), "hole_count");
  EXPECT_FALSE(fs::exists(dir + "/o/scan.ply"));
}

TEST(BadInput, UnknownEnumValueIsRefused) {
  const std::string dir = testing::MakeTempDir("bad_input");
  ExpectRefused(Run("synth-scan --out_dir=" + dir + "/o --format=stl"), "--format");
  ExpectRefused(Run("synth-scan --out_dir=" + dir + "/o --unit=furlong"), "unit");
}

TEST(BadInput, MissingRequiredFlagIsRefused) {
  ExpectRefused(Run("synth-scan"), "--out_dir");
  ExpectRefused(Run("synth-template"), "--out_mesh");
  ExpectRefused(Run("report"), "--run_dir");
}

// --- Outputs -------------------------------------------------------------------------------

TEST(BadInput, UnwritableOutputDirectoryIsRefused) {
  const std::string dir = testing::MakeTempDir("bad_input");
  const std::string out = PathUnderARegularFile(dir);
  ExpectRefused(Run("synth-scan --out_dir=" + out), out);
  ExpectRefused(Run("synth-template --resolution=500 --out_mesh=" + out + "/t.obj"), "a_file");
}

TEST(BadInput, OutputOverAnInputIsRefused) {
  const std::string dir = testing::MakeTempDir("bad_input");
  Mesh face = testing::MakeSphere(12, 16, 80.0);
  const std::string mesh = WriteTestMesh(dir, "scan.ply", face);
  const auto size_before = fs::file_size(mesh);
  ExpectRefused(Run("scan-mesh --mesh=" + mesh + " --out_dir=" + dir), "input");
  EXPECT_EQ(fs::file_size(mesh), size_before) << "the input was modified";
}

// --- Meshes --------------------------------------------------------------------------------

TEST(BadInput, DegenerateMeshToScanIsRefused) {
  const std::string dir = testing::MakeTempDir("bad_input");
  const std::string mesh = WriteTestMesh(dir, "collinear.obj", CollinearMesh());
  ExpectRefused(Run("scan-mesh --mesh=" + mesh + " --out_dir=" + dir + "/o"), "degenerate");
}

TEST(BadInput, TruncatedMeshIsRefusedWithItsName) {
  const std::string dir = testing::MakeTempDir("bad_input");
  const std::string mesh = WriteTestMesh(dir, "whole.ply", testing::MakeGrid(10, 10, 1.0, 1.0));
  std::string bytes;
  {
    std::ifstream in(mesh, std::ios::binary);
    bytes.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  }
  const std::string truncated = (fs::path(dir) / "truncated.ply").string();
  std::ofstream(truncated, std::ios::binary) << bytes.substr(0, bytes.size() * 2 / 3);
  ExpectRefused(Run("info " + truncated), "truncated.ply");
  ExpectRefused(Run("scan-mesh --mesh=" + truncated + " --out_dir=" + dir + "/o"), "truncated.ply");
}

// --- Killed mid-write ------------------------------------------------------------------------

// Reads a finished output completely; a partial file fails its reader.
void ExpectCompleteOutput(const fs::path& path) {
  const std::string extension = path.extension().string();
  try {
    if (extension == ".ply" || extension == ".obj" || extension == ".wrl" || extension == ".abs") {
      ReadMesh(path.string());
    } else if (extension == ".json") {
      std::ifstream in(path);
      (void)nlohmann::json::parse(in);
    } else if (extension == ".png" || extension == ".ppm") {
      ReadImage(path.string());
    }
  } catch (const std::exception& error) {
    ADD_FAILURE() << path << " is not a complete output: " << error.what();
  }
}

// SIGKILL while the largest output (the scan) is being written: its final name must not exist
// (or hold the complete file, if the rename won the race); only "*.tmp-*" files may be partial.
TEST(BadInput, KilledMidWriteLeavesNoPartialOutput) {
  const std::string dir = testing::MakeTempDir("bad_input_kill");
  // A dense scan (about 55 MB of OBJ) so that writing it takes long enough to be caught.
  const std::vector<std::string> arguments = {
      FacefitBinary(), "synth-scan", "--out_dir=" + dir, "--format=obj", "--scanner_rows=1024",
      "--scanner_cols=1024", "--scanner_pixel_mm=0.35"};
  const pid_t pid = fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    std::vector<char*> argv;
    for (const std::string& argument : arguments) argv.push_back(const_cast<char*>(argument.c_str()));
    argv.push_back(nullptr);
    if (freopen("/dev/null", "w", stdout) == nullptr || freopen("/dev/null", "w", stderr) == nullptr) {
      _exit(126);
    }
    execv(argv[0], argv.data());
    _exit(127);
  }
  const std::string temp_prefix = "scan.obj.tmp-";
  bool killed_while_writing = false;
  bool exited = false;
  int status = 0;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::minutes(5);
  while (std::chrono::steady_clock::now() < deadline) {
    std::error_code error;
    for (const fs::directory_entry& entry : fs::directory_iterator(dir, error)) {
      if (entry.path().filename().string().rfind(temp_prefix, 0) == 0) killed_while_writing = true;
    }
    if (killed_while_writing) {
      kill(pid, SIGKILL);
      break;
    }
    if (waitpid(pid, &status, WNOHANG) == pid) {
      exited = true;
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  if (!exited) {
    if (!killed_while_writing) kill(pid, SIGKILL);
    waitpid(pid, &status, 0);
  }
  ASSERT_TRUE(killed_while_writing)
      << "never saw " << temp_prefix << "* in " << dir << " (exit status " << status
      << "): the scan was not written through AtomicOutputFile, or too fast to catch";
  EXPECT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL) << "status " << status;
  for (const fs::directory_entry& entry : fs::directory_iterator(dir)) {
    if (entry.path().filename().string().find(".tmp-") != std::string::npos) continue;
    SCOPED_TRACE(entry.path().string());
    ExpectCompleteOutput(entry.path());
  }
  fs::remove_all(dir);
}

}  // namespace
}  // namespace facefit
