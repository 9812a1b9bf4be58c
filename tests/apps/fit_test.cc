// facefit fit on the command line: outputs in template topology and the scan's frame, metrics,
// stage meshes, exit code 2 for contradictory flags; accuracy on a scan with ground truth.

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <regex>

#include "facefit/io/read_mesh.h"
#include "facefit/io/transform_json.h"
#include "support/test_data.h"

namespace facefit {
namespace {

namespace fs = std::filesystem;
using testing::FacefitBinary;
using testing::RunCommand;

// A curved patch (template) and the same patch with a smooth bump, 10x larger, moved (scan),
// with the pose between them in a transform file.
struct PatchCase {
  std::string dir, template_path, scan_path, transform_path;
  Sim3 scan_from_template;
};

PatchCase WritePatchCase() {
  PatchCase c;
  c.dir = testing::MakeTempDir("fit_cli");
  Mesh patch = testing::MakeGrid(16, 16, 16.0, 16.0);
  for (int i = 0; i < patch.num_vertices(); ++i) {
    const double x = patch.positions(i, 0) - 8.0, y = patch.positions(i, 1) - 8.0;
    patch.positions(i, 2) = std::sqrt(400.0 - x * x - y * y) - 20.0;
  }
  patch.uvs = patch.positions.leftCols(2) / 16.0;
  c.template_path = c.dir + "/template.obj";
  WriteMesh(c.template_path, patch);
  c.scan_from_template.scale = 10.0;
  c.scan_from_template.rotation =
      Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitY()).toRotationMatrix();
  c.scan_from_template.translation = Eigen::Vector3d(5, 6, 7);
  Mesh scan = patch;
  scan.uvs.resize(0, 2);
  for (int i = 0; i < scan.num_vertices(); ++i) {
    const double x = scan.positions(i, 0) - 8.0, y = scan.positions(i, 1) - 8.0;
    scan.positions(i, 2) += 2.0 * std::exp(-(x * x + y * y) / 20.0);
  }
  scan.positions = c.scan_from_template.Apply(scan.positions);
  c.scan_path = c.dir + "/scan.ply";
  WriteMesh(c.scan_path, scan);
  c.transform_path = c.dir + "/scan_from_template.json";
  WriteSim3Json(c.transform_path, c.scan_from_template);
  return c;
}

TEST(FitCli, WritesTheFittedTemplateMetricsAndStages) {
  const PatchCase c = WritePatchCase();
  const std::string out_mesh = c.dir + "/fitted.obj", metrics = c.dir + "/metrics.json";
  std::string out;
  ASSERT_EQ(
      RunCommand(FacefitBinary() + " fit --template=" + c.template_path + " --scan=" + c.scan_path +
                     " --transform=" + c.transform_path + " --out_mesh=" + out_mesh +
                     " --out_metrics=" + metrics + " --save_stages=" + c.dir + "/stages --stages=3",
                 &out),
      0)
      << out;
  const Mesh template_mesh = ReadMesh(c.template_path);
  const Mesh fitted = ReadMesh(out_mesh);
  ASSERT_EQ(fitted.num_vertices(), template_mesh.num_vertices());
  EXPECT_EQ(fitted.triangles, template_mesh.triangles);
  EXPECT_TRUE(fitted.uvs.isApprox(template_mesh.uvs, 1e-12)) << "template UVs must be kept";
  // In the scan's frame and units: near the scan, far from the template's own frame.
  const Mesh scan = ReadMesh(c.scan_path);
  const Eigen::RowVector3d scan_centroid = scan.positions.colwise().mean();
  EXPECT_LT((fitted.positions.colwise().mean() - scan_centroid).norm(), 10.0);

  std::ifstream metrics_file(metrics);
  const nlohmann::json m = nlohmann::json::parse(metrics_file);
  ASSERT_EQ(m["stages"].size(), 3u);
  for (const char* key : {"ks", "kb", "kc", "rms", "accepted_fraction", "energy", "seconds"}) {
    EXPECT_TRUE(m["stages"][0].contains(key)) << key;
  }
  EXPECT_EQ(m["energy_name"], "paper");
  EXPECT_NE(m["solver"].get<std::string>().find("closed_form"), std::string::npos);
  EXPECT_LT(m["rms"].get<double>(), m["initial_rms"].get<double>());
  EXPECT_GT(m["peak_memory_mb"].get<double>(), 0.0);
  for (int k = 0; k < 3; ++k) {
    const std::string stage = c.dir + "/stages/stage_0" + std::to_string(k) + ".ply";
    ASSERT_TRUE(fs::exists(stage)) << stage;
    EXPECT_TRUE(ReadMesh(stage).has_colors()) << "stage meshes carry the distance colour map";
  }
  EXPECT_TRUE(fs::exists(c.dir + "/stages/colorbar.png"));
}

TEST(FitCli, ContradictoryOrMissingFlagsAreExit2) {
  const PatchCase c = WritePatchCase();
  const std::string base = FacefitBinary() + " fit --template=" + c.template_path +
                           " --scan=" + c.scan_path + " --transform=" + c.transform_path;
  std::string out;
  EXPECT_EQ(RunCommand(base + " --out_mesh=" + c.dir + "/f.obj --ks_end=100", &out), 2) << out;
  EXPECT_NE(out.find("ks_end"), std::string::npos) << out;
  EXPECT_EQ(RunCommand(base + " --out_mesh=" + c.dir + "/f.obj --stages=0", &out), 2) << out;
  EXPECT_NE(out.find("stages"), std::string::npos) << out;
  EXPECT_EQ(RunCommand(base + " --out_mesh=" + c.dir + "/f.obj --energy=elastic", &out), 2);
  EXPECT_NE(out.find("paper|variational"), std::string::npos) << out;
  EXPECT_EQ(RunCommand(base, &out), 2) << "no --out_mesh";
  EXPECT_EQ(RunCommand(base + " --out_mesh=" + c.scan_path, &out), 2) << "output over an input";
  EXPECT_NE(out.find("scan.ply"), std::string::npos) << out;
}

TEST(FitCli, CeresAndClosedFormGiveTheSameFit) {
  const PatchCase c = WritePatchCase();
  const std::string base = FacefitBinary() + " fit --template=" + c.template_path +
                           " --scan=" + c.scan_path + " --transform=" + c.transform_path +
                           " --stages=2 --iterations_per_stage=2";
  std::string out;
  ASSERT_EQ(RunCommand(base + " --out_mesh=" + c.dir + "/closed.obj", &out), 0) << out;
  ASSERT_EQ(RunCommand(base + " --solver=ceres --out_mesh=" + c.dir + "/ceres.obj", &out), 0)
      << out;
  const Mesh closed = ReadMesh(c.dir + "/closed.obj"), ceres = ReadMesh(c.dir + "/ceres.obj");
  // The same linear problems, solved to 1e-12 relative cost change by Ceres; OBJ keeps shortest
  // round-trip decimals, so 1e-6 of the patch size (160 scan units) is ample.
  EXPECT_LT((closed.positions - ceres.positions).cwiseAbs().maxCoeff(), 1e-6 * 160.0);
}

// On a virtual scan of an ICT expression (same frame as the neutral template, so the case's
// ground_truth.json is the exact pose), the fit lands near the true vertices.
TEST(FitCli, LandsNearTheTruthOnAScannedIctExpression) {
  FACEFIT_REQUIRE_SHARED_DATA();
  const std::string data = testing::SharedDataDir();
  const std::string dir = testing::MakeTempDir("fit_cli_ict");
  std::string out;
  ASSERT_EQ(
      RunCommand(FacefitBinary() + " scan-mesh --mesh=" + data +
                     "/ict-face/expressions/browInnerUp_L.obj --out_dir=" + dir + "/case --seed=5",
                 &out),
      0)
      << out;
  ASSERT_EQ(RunCommand(FacefitBinary() + " fit --template=" + data + "/ict-face/neutral.obj" +
                           " --scan=" + dir + "/case/scan.ply --transform=" + dir +
                           "/case/ground_truth.json --out_mesh=" + dir + "/fitted.ply",
                       &out),
            0)
      << out;
  const Mesh fitted = ReadMesh(dir + "/fitted.ply");
  const Mesh truth = ReadMesh(dir + "/case/ground_truth.ply");
  ASSERT_EQ(fitted.num_vertices(), truth.num_vertices());
  std::ifstream visible_file(dir + "/case/ground_truth_visible.txt");
  double sum = 0.0;
  int count = 0;
  for (int i = 0, flag = 0; i < truth.num_vertices() && visible_file >> flag; ++i) {
    if (flag == 1) {
      sum += (fitted.positions.row(i) - truth.positions.row(i)).norm();
      ++count;
    }
  }
  ASSERT_GT(count, 1000);
  // The scan is in mm. With the default schedule we measured 0.31 mm mean error over the
  // measured vertices, against 0.37 mm for the aligned, undeformed template (this expression moves
  // the brows only). 1 mm catches a broken fit (several mm); beating the aligned template
  // catches a fit that does nothing useful.
  const double mean_error = sum / count;
  EXPECT_LT(mean_error, 1.0);
  const Mesh neutral = ReadMesh(data + "/ict-face/neutral.obj");
  const Sim3 pose = ReadSim3Json(dir + "/case/ground_truth.json");
  const Points aligned = pose.Apply(neutral.positions);
  std::ifstream again(dir + "/case/ground_truth_visible.txt");
  double aligned_sum = 0.0;
  for (int i = 0, flag = 0; i < truth.num_vertices() && again >> flag; ++i) {
    if (flag == 1) aligned_sum += (aligned.row(i) - truth.positions.row(i)).norm();
  }
  EXPECT_LT(mean_error, aligned_sum / count);
}

// --report: the run directory beside the output holds the run's files and a page whose links all
// resolve; the flags the user set are recorded so the run can be redone.
TEST(FitCli, ReportWritesTheRunDirectoryAndAPageWhoseLinksExist) {
  const PatchCase c = WritePatchCase();
  const std::string run = c.dir + "/run";
  fs::create_directories(run);
  std::string out;
  ASSERT_EQ(RunCommand(FacefitBinary() + " fit --template=" + c.template_path + " --scan=" +
                           c.scan_path + " --transform=" + c.transform_path + " --out_mesh=" + run +
                           "/out.ply --stages=2 --report --report_image_width=120 "
                           "--report_image_height=140",
                       &out),
            0)
      << out;
  for (const char* name : {"align.json", "fit.json", "fitted.obj", "template.obj", "flags.txt"}) {
    EXPECT_TRUE(fs::is_regular_file(fs::path(run) / name)) << name;
  }
  const std::string flags = testing::ReadFile(run + "/flags.txt");
  EXPECT_NE(flags.find("--stages=2"), std::string::npos) << flags;
  const fs::path page = fs::path(run) / "report" / "index.html";
  ASSERT_TRUE(fs::is_regular_file(page)) << out;
  const std::string html = testing::ReadFile(page);
  const std::regex link("(?:src|href)=\"([^\"#][^\"]*)\"");
  int links = 0;
  for (auto it = std::sregex_iterator(html.begin(), html.end(), link); it != std::sregex_iterator();
       ++it, ++links) {
    EXPECT_TRUE(fs::is_regular_file(page.parent_path() / (*it)[1].str())) << (*it)[1];
  }
  EXPECT_GT(links, 10);
}

// The run directory's files never replace an input: a template named like the run's own copy.
TEST(FitCli, ReportRefusesARunDirectoryHoldingAnInputsName) {
  const PatchCase c = WritePatchCase();
  std::string out;
  EXPECT_EQ(RunCommand(FacefitBinary() + " fit --template=" + c.template_path + " --scan=" +
                           c.scan_path + " --transform=" + c.transform_path + " --out_mesh=" +
                           c.dir + "/out.ply --report",
                       &out),
            2)
      << out;
  EXPECT_NE(out.find("template.obj"), std::string::npos) << out;
}

}  // namespace
}  // namespace facefit
