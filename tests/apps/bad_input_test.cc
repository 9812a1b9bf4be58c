// The bad-input catalogue across commands: every hostile input or impossible request gets exit
// code 2 and one clear message (or, where the input is valid but the fit cannot succeed, a result
// flagged `converged: false` with a warning), never an abort, a hang or a half-written output.

#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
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

using testing::Outcome;
using testing::RunFacefit;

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
  static const std::string help = RunFacefit("help").output;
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
  ExpectRefused(RunFacefit("synth-scan --out_dir=" + dir + "/o --scanner_rows=1"), "rows");
  ExpectRefused(RunFacefit("synth-scan --out_dir=" + dir + "/o --noise_sigma=nan"), "noise_sigma");
  ExpectRefused(RunFacefit("synth-scan --out_dir=" + dir + "/o --hole_count=-3"), "hole_count");
  EXPECT_FALSE(fs::exists(dir + "/o/scan.ply"));
}

TEST(BadInput, UnknownEnumValueIsRefused) {
  const std::string dir = testing::MakeTempDir("bad_input");
  ExpectRefused(RunFacefit("synth-scan --out_dir=" + dir + "/o --format=stl"), "--format");
  ExpectRefused(RunFacefit("synth-scan --out_dir=" + dir + "/o --unit=furlong"), "unit");
  ExpectRefused(RunFacefit("fit --template=t.obj --scan=s.ply --out_mesh=" + dir +
                           "/f.obj --fit_rejection_refresh=always"),
                "--fit_rejection_refresh");
}

TEST(BadInput, MissingRequiredFlagIsRefused) {
  ExpectRefused(RunFacefit("synth-scan"), "--out_dir");
  ExpectRefused(RunFacefit("synth-template"), "--out_mesh");
  ExpectRefused(RunFacefit("report"), "--run_dir");
}

// --- Outputs -------------------------------------------------------------------------------

TEST(BadInput, UnwritableOutputDirectoryIsRefused) {
  const std::string dir = testing::MakeTempDir("bad_input");
  const std::string out = PathUnderARegularFile(dir);
  ExpectRefused(RunFacefit("synth-scan --out_dir=" + out), out);
  ExpectRefused(RunFacefit("synth-template --resolution=500 --out_mesh=" + out + "/t.obj"), "a_file");
}

TEST(BadInput, OutputOverAnInputIsRefused) {
  const std::string dir = testing::MakeTempDir("bad_input");
  Mesh face = testing::MakeSphere(12, 16, 80.0);
  const std::string mesh = WriteTestMesh(dir, "scan.ply", face);
  const auto size_before = fs::file_size(mesh);
  ExpectRefused(RunFacefit("scan-mesh --mesh=" + mesh + " --out_dir=" + dir), "input");
  EXPECT_EQ(fs::file_size(mesh), size_before) << "the input was modified";
}

// --- Meshes --------------------------------------------------------------------------------

TEST(BadInput, DegenerateMeshToScanIsRefused) {
  const std::string dir = testing::MakeTempDir("bad_input");
  const std::string mesh = WriteTestMesh(dir, "collinear.obj", CollinearMesh());
  ExpectRefused(RunFacefit("scan-mesh --mesh=" + mesh + " --out_dir=" + dir + "/o"), "degenerate");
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
  ExpectRefused(RunFacefit("info " + truncated), "truncated.ply");
  ExpectRefused(RunFacefit("scan-mesh --mesh=" + truncated + " --out_dir=" + dir + "/o"), "truncated.ply");
}

// --- align and fit ---------------------------------------------------------------------------

// An open, curved patch (a stand-in face) over [0, size]^2: no symmetry a similarity could slide
// along, so alignment and fit have one right answer.
Mesh CurvedPatch(int cells, double size) {
  Mesh mesh = testing::MakeGrid(cells, cells, size, size);
  for (int i = 0; i < mesh.num_vertices(); ++i) {
    const double x = mesh.positions(i, 0) / size, y = mesh.positions(i, 1) / size;
    mesh.positions(i, 2) =
        size * (0.15 * std::cos(2 * M_PI * x) * std::cos(M_PI * y) + 0.1 * std::sin(M_PI * x));
  }
  return mesh;
}

Mesh Scaled(Mesh mesh, double factor) {
  mesh.positions *= factor;
  return mesh;
}

nlohmann::json ReadJson(const std::string& path) {
  std::ifstream in(path);
  return nlohmann::json::parse(in);
}

// A template and a scan of the same curved patch (the scan denser), in millimetre-like units.
class AlignFitBadInput : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = testing::MakeTempDir("bad_input_fit");
    template_ = WriteTestMesh(dir_, "template.obj", CurvedPatch(12, 100.0));
    scan_ = WriteTestMesh(dir_, "scan.ply", CurvedPatch(30, 100.0));
    identity_ = (fs::path(dir_) / "identity.json").string();
    WriteSim3Json(identity_, Sim3::Identity());
  }
  std::string Path(const std::string& name) const { return (fs::path(dir_) / name).string(); }
  std::string FitArguments(const std::string& scan, const std::string& out) const {
    return "fit --template=" + template_ + " --scan=" + scan + " --out_mesh=" + out;
  }

  std::string dir_, template_, scan_, identity_;
};

// The fixture itself fits: every refusal below is about the one thing each test changes.
TEST_F(AlignFitBadInput, CleanPairAlignsAndFits) {
  REQUIRE_COMMAND("fit");
  const Outcome outcome = RunFacefit(FitArguments(scan_, Path("fitted.ply")) +
                              " --out_metrics=" + Path("metrics.json"));
  ASSERT_EQ(outcome.exit_code, 0) << outcome.output;
  EXPECT_EQ(ReadMesh(Path("fitted.ply")).num_vertices(), ReadMesh(template_).num_vertices());
}

// Landmarks: a scan file whose count does not match the template's list is exit 2 naming both
// counts; one of the two flags alone is refused; matching files align and fit, and M.json
// records them with the verdict.
TEST_F(AlignFitBadInput, LandmarkCountMismatchIsRefusedWithBothCounts) {
  REQUIRE_COMMAND("fit");
  const Mesh tmpl = ReadMesh(template_);
  const std::vector<int> vertices = {0, 30, 84, 100, 168};
  {
    std::ofstream list(Path("template_landmarks.txt"));
    for (const int v : vertices) list << v << "\n";
    std::ofstream csv(Path("four.csv"));
    for (int k = 0; k < 4; ++k) {
      csv << tmpl.positions(vertices[k], 0) << "," << tmpl.positions(vertices[k], 1) << ","
          << tmpl.positions(vertices[k], 2) << "\n";
    }
    std::ofstream five(Path("five.csv"));
    for (const int v : vertices) {
      five << tmpl.positions(v, 0) << "," << tmpl.positions(v, 1) << "," << tmpl.positions(v, 2) << "\n";
    }
  }
  const std::string fit = FitArguments(scan_, Path("fitted.ply"));
  const Outcome mismatch = RunFacefit(fit + " --scan_landmarks=" + Path("four.csv") +
                                      " --template_landmarks=" + Path("template_landmarks.txt"));
  ExpectRefused(mismatch, "(5)");
  EXPECT_NE(mismatch.output.find("4 landmarks"), std::string::npos) << mismatch.output;
  EXPECT_FALSE(fs::exists(Path("fitted.ply")));
  ExpectRefused(RunFacefit(fit + " --scan_landmarks=" + Path("five.csv")), "--template_landmarks");
  const Outcome ok = RunFacefit(fit + " --scan_landmarks=" + Path("five.csv") + " --template_landmarks=" +
                                Path("template_landmarks.txt") + " --out_metrics=" + Path("m.json"));
  ASSERT_EQ(ok.exit_code, 0) << ok.output;
  const nlohmann::json metrics = ReadJson(Path("m.json"));
  EXPECT_EQ(metrics["landmarks"]["count"], 5);
  EXPECT_TRUE(metrics["verdict"]["status"] == "ok" || metrics["verdict"]["status"] == "suspect");
  EXPECT_TRUE(metrics["verdict"]["reasons"].is_array());
}

TEST_F(AlignFitBadInput, ScanWithoutOverlapIsRefusedOrFlagged) {
  REQUIRE_COMMAND("fit");
  Mesh far = CurvedPatch(30, 100.0);
  far.positions.col(0).array() += 1e4;  // 100 patch widths away; the given pose keeps it there.
  const std::string scan = WriteTestMesh(dir_, "far.ply", far);
  const Outcome outcome = RunFacefit(FitArguments(scan, Path("fitted.ply")) + " --transform=" + identity_);
  ExpectRefused(outcome, "pair");
  EXPECT_FALSE(fs::exists(Path("fitted.ply")));
}

// Units are unknown: a scan 1e6 times larger is a valid input with a sound answer, the same fit
// scaled by 1e6 (alignment scale and RMS).
TEST_F(AlignFitBadInput, ScanMillionTimesLargerGivesTheScaledFit) {
  REQUIRE_COMMAND("fit");
  constexpr double kFactor = 1e6;
  // Two independent alignments of the same shapes agree on the scale to far better than this.
  constexpr double kRelativeTolerance = 1e-3;
  const std::string big = WriteTestMesh(dir_, "big.ply", Scaled(CurvedPatch(30, 100.0), kFactor));
  const Outcome small_fit = RunFacefit(FitArguments(scan_, Path("small.ply")) +
                                " --out_metrics=" + Path("small.json"));
  const Outcome big_fit = RunFacefit(FitArguments(big, Path("big_fit.ply")) +
                              " --out_metrics=" + Path("big.json"));
  ASSERT_EQ(small_fit.exit_code, 0) << small_fit.output;
  ASSERT_EQ(big_fit.exit_code, 0) << big_fit.output;
  const nlohmann::json small = ReadJson(Path("small.json")), large = ReadJson(Path("big.json"));
  const double small_scale = small["alignment"]["scan_from_template"]["scale"].get<double>();
  const double big_scale = large["alignment"]["scan_from_template"]["scale"].get<double>();
  EXPECT_NEAR(big_scale / small_scale / kFactor, 1.0, kRelativeTolerance);
  EXPECT_NEAR(large["rms"].get<double>() / small["rms"].get<double>() / kFactor, 1.0, 0.05)
      << "the fit's RMS should scale with the scan (5%: the fit is iterative)";
  const Mesh fitted = ReadMesh(Path("big_fit.ply"));
  EXPECT_TRUE(fitted.positions.allFinite());
}

// A valid mesh that cannot hold a face: refused, or fitted with converged: false and a warning.
TEST_F(AlignFitBadInput, ScanOfOneTriangleIsRefusedOrFlagged) {
  REQUIRE_COMMAND("align");
  const std::string scan = WriteTestMesh(dir_, "triangle.ply", OneTriangle(100.0));
  const Outcome align = RunFacefit("align --template=" + template_ + " --scan=" + scan +
                            " --out_transform=" + Path("align.json"));
  if (align.exit_code == 2) {
    ExpectRefused(align, "scan");
  } else {
    ASSERT_EQ(align.exit_code, 0) << align.output;
    const nlohmann::json json = ReadJson(Path("align.json"));
    EXPECT_FALSE(json["converged"].get<bool>()) << json.dump(2);
    EXPECT_FALSE(json["warning"].get<std::string>().empty()) << json.dump(2);
    EXPECT_NE(align.output.find("WARNING"), std::string::npos) << align.output;
  }
  REQUIRE_COMMAND("fit");
  const Outcome fit = RunFacefit(FitArguments(scan, Path("fitted.ply")) + " --out_metrics=" +
                          Path("metrics.json"));
  if (fit.exit_code == 2) {
    ExpectRefused(fit, "scan");
  } else {
    ASSERT_EQ(fit.exit_code, 0) << fit.output;
    const nlohmann::json json = ReadJson(Path("metrics.json"));
    EXPECT_FALSE(json["alignment"]["converged"].get<bool>()) << json.dump(2);
    EXPECT_NE(fit.output.find("warning"), std::string::npos) << fit.output;
  }
}

TEST_F(AlignFitBadInput, CollinearTemplateIsRefused) {
  REQUIRE_COMMAND("align");
  const std::string line = WriteTestMesh(dir_, "line.obj", CollinearMesh());
  ExpectRefused(RunFacefit("align --template=" + line + " --scan=" + scan_), "degenerate");
  REQUIRE_COMMAND("fit");
  ExpectRefused(RunFacefit("fit --template=" + line + " --scan=" + scan_ + " --out_mesh=" +
                    Path("fitted.ply")),
                "degenerate");
  ExpectRefused(RunFacefit("fit --template=" + line + " --scan=" + scan_ + " --transform=" + identity_ +
                    " --out_mesh=" + Path("fitted.ply")),
                "degenerate");
  EXPECT_FALSE(fs::exists(Path("fitted.ply")));
}

TEST_F(AlignFitBadInput, ContradictoryScheduleFlagsAreRefused) {
  REQUIRE_COMMAND("fit");
  ExpectRefused(RunFacefit(FitArguments(scan_, Path("f.ply")) + " --ks_start=10 --ks_end=20"), "ks_end");
  ExpectRefused(RunFacefit(FitArguments(scan_, Path("f.ply")) + " --kb_start=1 --kb_end=5"), "kb_end");
  ExpectRefused(RunFacefit(FitArguments(scan_, Path("f.ply")) + " --scale_bounds=2,0.5"), "scale");
  EXPECT_FALSE(fs::exists(Path("f.ply")));
}

TEST_F(AlignFitBadInput, OutOfRangeFlagsAreRefused) {
  REQUIRE_COMMAND("fit");
  const std::string fit = FitArguments(scan_, Path("f.ply"));
  ExpectRefused(RunFacefit(fit + " --stages=0"), "stages");
  ExpectRefused(RunFacefit(fit + " --kc=-1"), "kc");
  ExpectRefused(RunFacefit(fit + " --fit_reject_normal_angle_deg=200"), "normal_angle");
  ExpectRefused(RunFacefit(fit + " --fit_max_distance=nan"), "max_distance");
  ExpectRefused(RunFacefit(fit + " --trim_fraction=1.5"), "trim_fraction");
  ExpectRefused(RunFacefit(fit + " --solver=gauss_seidel"), "solver");
  ExpectRefused(RunFacefit(fit + " --max_iterations=0"), "max_iterations");
  EXPECT_FALSE(fs::exists(Path("f.ply")));
}

TEST_F(AlignFitBadInput, AlignRefusesOutOfRangeAndContradictoryFlags) {
  REQUIRE_COMMAND("align");
  const std::string align = "align --template=" + template_ + " --scan=" + scan_ +
                            " --out_transform=" + Path("align.json");
  ExpectRefused(RunFacefit(align + " --scale_bounds=2,0.5"), "--scale_bounds");
  ExpectRefused(RunFacefit(align + " --max_iterations=0"), "--max_iterations");
  ExpectRefused(RunFacefit(align + " --trim_fraction=1.5"), "--trim_fraction");
  ExpectRefused(RunFacefit(align + " --sample=-1"), "--sample");
  ExpectRefused(RunFacefit(align + " --init=magic"), "--init");
  ExpectRefused(RunFacefit(align + " --init_max_rotation_deg=200"), "--init_max_rotation_deg");
  ExpectRefused(RunFacefit(align + " --reject_normal_angle_deg=0"), "--reject_normal_angle_deg");
  ExpectRefused(RunFacefit(align + " --tolerance=-1"), "--tolerance");
  EXPECT_FALSE(fs::exists(Path("align.json")));
}

TEST_F(AlignFitBadInput, UnwritableOutputsAreRefused) {
  REQUIRE_COMMAND("fit");
  const std::string out = PathUnderARegularFile(dir_);
  ExpectRefused(RunFacefit(FitArguments(scan_, out + "/fitted.ply")), "a_file");
  ExpectRefused(RunFacefit(FitArguments(scan_, Path("fitted.stl"))), "fitted.stl");
  REQUIRE_COMMAND("align");
  ExpectRefused(RunFacefit("align --template=" + template_ + " --scan=" + scan_ +
                    " --out_transform=" + out + "/align.json"),
                "a_file");
}

TEST_F(AlignFitBadInput, OutputOverAnInputIsRefused) {
  REQUIRE_COMMAND("fit");
  const auto scan_size = fs::file_size(scan_), template_size = fs::file_size(template_);
  ExpectRefused(RunFacefit(FitArguments(scan_, scan_)), "input");
  ExpectRefused(RunFacefit(FitArguments(scan_, template_)), "input");
  ExpectRefused(RunFacefit(FitArguments(scan_, Path("f.ply")) + " --out_metrics=" + template_), "input");
  REQUIRE_COMMAND("align");
  ExpectRefused(RunFacefit("align --template=" + template_ + " --scan=" + scan_ + " --out_mesh=" + scan_),
                "input");
  EXPECT_EQ(fs::file_size(scan_), scan_size);
  EXPECT_EQ(fs::file_size(template_), template_size);
}

TEST_F(AlignFitBadInput, BadTransformFileIsRefusedWithItsName) {
  REQUIRE_COMMAND("fit");
  const std::string reflection = Path("reflection.json");
  std::ofstream(reflection) << R"({"scale": 1, "rotation": [[-1, 0, 0], [0, 1, 0], [0, 0, 1]],
                                    "translation": [0, 0, 0]})";
  ExpectRefused(RunFacefit(FitArguments(scan_, Path("f.ply")) + " --transform=" + reflection),
                "reflection.json");
  ExpectRefused(RunFacefit(FitArguments(scan_, Path("f.ply")) + " --transform=" + Path("missing.json")),
                "missing.json");
}

// --- report --------------------------------------------------------------------------------

// A run directory whose fitted mesh is not the template's topology, or whose landmark files
// disagree, is refused rather than reported.
TEST(BadInput, ReportRefusesMeshesThatAreNotTheTemplates) {
  const std::string dir = testing::MakeTempDir("bad_input_report");
  WriteTestMesh(dir, "template.obj", CurvedPatch(12, 100.0));
  WriteTestMesh(dir, "scan.ply", CurvedPatch(30, 100.0));
  WriteTestMesh(dir, "fitted.ply", OneTriangle(100.0));
  ExpectRefused(RunFacefit("report --run_dir=" + dir), "fitted");
  WriteTestMesh(dir, "fitted.ply", CurvedPatch(12, 100.0));
  WriteTestMesh(dir, "ground_truth.ply", OneTriangle(100.0));
  ExpectRefused(RunFacefit("report --run_dir=" + dir), "ground_truth");
  fs::remove(fs::path(dir) / "ground_truth.ply");
  std::ofstream(fs::path(dir) / "template_landmarks.csv") << "1,2,3\n4,5,6\n7,8,9\n";
  std::ofstream(fs::path(dir) / "scan_landmarks.csv") << "1,2,3\n4,5,6\n";
  ExpectRefused(RunFacefit("report --run_dir=" + dir), "landmarks");
}

TEST(BadInput, ReportRefusesAMissingRunDirectoryAndOutOfRangeFlags) {
  const std::string dir = testing::MakeTempDir("bad_input_report");
  ExpectRefused(RunFacefit("report --run_dir=" + PathUnderARegularFile(dir)), "--run_dir");
  WriteTestMesh(dir, "template.obj", CurvedPatch(12, 100.0));
  ExpectRefused(RunFacefit("report --run_dir=" + dir + " --report_image_width=5"), "width");
  ExpectRefused(RunFacefit("report --run_dir=" + dir + " --report_supersample=0"), "supersample");
  EXPECT_FALSE(fs::exists(fs::path(dir) / "report" / "index.html"));
}

// --- demo ----------------------------------------------------------------------------------

TEST(BadInput, DemoRefusesBadFlagsAndAnUnwritableOutputDirectory) {
  REQUIRE_COMMAND("demo");
  const std::string dir = testing::MakeTempDir("bad_input_demo");
  const std::string demo = "demo --demo_real=off --out_dir=";
  ExpectRefused(RunFacefit(demo + dir + "/o --demo_real=maybe"), "--demo_real");
  ExpectRefused(RunFacefit(demo + dir + "/o --report_image_width=5"), "width");
  ExpectRefused(RunFacefit(demo + dir + "/o --demo_template_vertices=10"), "target_vertices");
  ExpectRefused(RunFacefit(demo + dir + "/o --demo_synthetic=false"), "--demo_synthetic");
  // The smallest template: the folder is only refused when the first output is written.
  ExpectRefused(RunFacefit(demo + PathUnderARegularFile(dir) + " --demo_template_vertices=500"), "a_file");
  EXPECT_FALSE(fs::exists(fs::path(dir) / "o" / "index.html"));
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
      const nlohmann::json parsed = nlohmann::json::parse(in);
      EXPECT_FALSE(parsed.is_discarded());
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
