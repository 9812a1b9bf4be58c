#include "facefit/render/report.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <filesystem>
#include <fstream>
#include <regex>
#include <set>
#include <sstream>

#include "facefit/io/image.h"
#include "facefit/io/read_mesh.h"
#include "facefit/io/transform_json.h"
#include "facefit/util/atomic_file.h"
#include "facefit/util/errors.h"
#include "support/node_tools.h"
#include "support/test_data.h"
#include "support/viewer_check.h"

namespace facefit {
namespace {
namespace fs = std::filesystem;

std::string ReadText(const fs::path& path) {
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

// Every src="..." and href="..." of the page, except in-page anchors.
std::vector<std::string> Links(const std::string& html) {
  std::vector<std::string> links;
  const std::regex pattern("(?:src|href)=\"([^\"]*)\"");
  for (auto it = std::sregex_iterator(html.begin(), html.end(), pattern); it != std::sregex_iterator(); ++it) {
    const std::string link = (*it)[1];
    if (!link.empty() && link[0] != '#') links.push_back(link);
  }
  return links;
}

int DistinctColors(const Image& image) {
  std::set<int> colors;
  for (int y = 0; y < image.height; ++y) {
    for (int x = 0; x < image.width; ++x) {
      const std::uint8_t* p = image.at(x, y);
      colors.insert((p[0] << 16) | (p[1] << 8) | p[2]);
    }
  }
  return static_cast<int>(colors.size());
}

// A cap of the unit sphere facing +z (a stand-in face): a grid over [-0.6, 0.6]^2 lifted onto
// the sphere, with UVs.
Mesh SphereCap(int n) {
  Mesh mesh = testing::MakeGrid(n, n, 1.2, 1.2);
  mesh.uvs.resize(mesh.num_vertices(), 2);
  for (int i = 0; i < mesh.num_vertices(); ++i) {
    const double x = mesh.positions(i, 0) - 0.6, y = mesh.positions(i, 1) - 0.6;
    mesh.uvs.row(i) << mesh.positions(i, 0) / 1.2, mesh.positions(i, 1) / 1.2;
    mesh.positions.row(i) << x, y, std::sqrt(1.0 - x * x - y * y);
  }
  return mesh;
}

// A run directory in the convention of report.h, with known errors: the alignment is off the
// truth by 2 degrees and 1 % of scale; the fitted face is 0.01 off the ground truth everywhere.
struct SyntheticRun {
  std::string dir;
  double vertex_error = 0.01;
  double rotation_error_deg = 2.0;
  double scale_error_percent = 1.0;
  double landmark_error = 0.02;
};

SyntheticRun MakeRun(const std::string& name) {
  SyntheticRun run;
  run.dir = testing::MakeTempDir(name);
  Mesh scan = testing::MakeSphere(40, 60, 1.0);
  scan.colors.resize(scan.num_vertices(), 3);
  for (int i = 0; i < scan.num_vertices(); ++i) {
    scan.colors.row(i) << 0.5 + 0.5 * scan.positions(i, 0), 0.6, 0.5 - 0.4 * scan.positions(i, 1);
  }
  WriteMesh(run.dir + "/scan.ply", scan);
  Mesh fitted = SphereCap(20);
  WriteMesh(run.dir + "/fitted.obj", fitted);
  Mesh truth = fitted;
  truth.positions.col(2).array() += run.vertex_error;
  WriteMesh(run.dir + "/ground_truth.obj", truth);
  Mesh aligned = fitted;
  aligned.positions *= 1.15;
  WriteMesh(run.dir + "/aligned.obj", aligned);
  MakeDirectories(run.dir + "/stages");
  for (int k = 0; k < 4; ++k) {
    Mesh stage = fitted;
    stage.positions = fitted.positions * (1.0 + 0.15 * (3 - k) / 4.0);
    WriteMesh(run.dir + "/stages/stage_0" + std::to_string(k) + ".obj", stage);
  }
  Sim3 estimated;
  estimated.scale = 1.0;
  Sim3 true_pose;
  true_pose.scale = 1.0 / (1.0 + run.scale_error_percent / 100.0);
  true_pose.rotation = Eigen::AngleAxisd(run.rotation_error_deg * M_PI / 180.0, Eigen::Vector3d::UnitY()).toRotationMatrix();
  nlohmann::json align = Sim3ToJson(estimated);
  align["rms_history"] = {0.3, 0.2, 0.12, 0.08, 0.07, 0.069};
  align["iterations"] = 6;
  align["converged"] = true;
  align["seconds"] = 0.25;
  WriteFileAtomically(run.dir + "/align.json", align.dump(2));
  nlohmann::json truth_json = Sim3ToJson(true_pose);
  truth_json["face_width"] = 1.0;
  WriteFileAtomically(run.dir + "/truth.json", truth_json.dump(2));
  nlohmann::json fit = {{"seconds", 1.5}, {"stages", nlohmann::json::array()}};
  for (int k = 0; k < 4; ++k) {
    fit["stages"].push_back({{"ks", 50.0 / (k + 1)}, {"kb", 20.0 / (k + 1)}, {"kc", 2.0},
                             {"rms", 0.1 / (k + 1)}, {"accepted_fraction", 0.9}, {"seconds", 0.3}});
  }
  WriteFileAtomically(run.dir + "/fit.json", fit.dump(2));
  WriteFileAtomically(run.dir + "/flags.txt", "--ks=50\n--kb=20\n--seed=7\n");
  // Landmarks at template vertices; the scan's are the fitted vertices moved by 0.02 along z.
  Mesh template_mesh = fitted;
  template_mesh.positions *= 0.5;
  WriteMesh(run.dir + "/template.obj", template_mesh);
  std::string template_csv, scan_csv;
  for (int v : {0, 57, 220, 400}) {
    const Eigen::Vector3d t = template_mesh.positions.row(v).transpose();
    const Eigen::Vector3d s = fitted.positions.row(v).transpose() + Eigen::Vector3d(0, 0, run.landmark_error);
    template_csv += std::to_string(t.x()) + "," + std::to_string(t.y()) + "," + std::to_string(t.z()) + "\n";
    scan_csv += std::to_string(s.x()) + "," + std::to_string(s.y()) + "," + std::to_string(s.z()) + "\n";
  }
  WriteFileAtomically(run.dir + "/template_landmarks.csv", template_csv);
  WriteFileAtomically(run.dir + "/scan_landmarks.csv", scan_csv);
  return run;
}

ReportOptions SmallPictures() {
  ReportOptions options;
  options.pictures.width = 160;
  options.pictures.height = 180;
  options.pictures.supersample = 1;
  options.stage_width = 120;
  options.stage_height = 140;
  return options;
}

TEST(Report, HtmlReferencesOnlyFilesThatExist) {
  const SyntheticRun run = MakeRun("report-links");
  const RunSummary summary = WriteRunReport(run.dir, SmallPictures());
  ASSERT_TRUE(fs::is_regular_file(summary.report_path));
  const std::string html = ReadText(summary.report_path);
  const std::vector<std::string> links = Links(html);
  EXPECT_GT(links.size(), 20u);
  for (const std::string& link : links) {
    EXPECT_FALSE(link.find("://") != std::string::npos) << "external link " << link;
    EXPECT_TRUE(fs::is_regular_file(fs::path(run.dir) / "report" / link)) << "missing " << link;
  }
  // No script, no external style sheet.
  EXPECT_EQ(html.find("<script"), std::string::npos);
  EXPECT_EQ(html.find("<link"), std::string::npos);
  // The flags and the tables made it in.
  EXPECT_NE(html.find("seed"), std::string::npos);
  EXPECT_NE(html.find("accepted_fraction"), std::string::npos);
  EXPECT_NE(html.find("Figure 2"), std::string::npos);
}

TEST(Report, HeadlineNumbersMatchTheKnownErrors) {
  const SyntheticRun run = MakeRun("report-metrics");
  const RunSummary summary = WriteRunReport(run.dir, SmallPictures());
  constexpr double kTolerance = 1e-6;  // The files hold shortest round-trip decimals.
  ASSERT_TRUE(summary.has_vertex_error);
  EXPECT_NEAR(summary.vertex_error.mean, run.vertex_error, kTolerance);
  EXPECT_NEAR(summary.vertex_error.p95, run.vertex_error, kTolerance);
  ASSERT_TRUE(summary.has_alignment_error);
  EXPECT_NEAR(summary.alignment_error.rotation_deg, run.rotation_error_deg, kTolerance);
  EXPECT_NEAR(summary.alignment_error.scale_percent, run.scale_error_percent, kTolerance);
  EXPECT_DOUBLE_EQ(summary.face_width, 1.0);
  EXPECT_DOUBLE_EQ(summary.align_seconds, 0.25);
  EXPECT_DOUBLE_EQ(summary.fit_seconds, 1.5);
  ASSERT_TRUE(summary.has_scan_distance);
  // The fitted cap lies on the unit sphere the scan approximates (chord error of a 40x60 sphere).
  EXPECT_LT(summary.fitted_to_scan.max, 5e-3);
  ASSERT_TRUE(summary.has_landmark_error);
  // The CSV holds 6 decimals (std::to_string), so positions are off by up to 5e-7 per axis.
  constexpr double kCsvTolerance = 2e-6;
  EXPECT_NEAR(summary.landmark_error.mean, run.landmark_error, kCsvTolerance);
  EXPECT_NEAR(summary.landmark_error.max, run.landmark_error, kCsvTolerance);
  EXPECT_EQ(summary.landmark_error.count, 4);
  const nlohmann::json metrics = nlohmann::json::parse(ReadText(fs::path(run.dir) / "report" / "metrics.json"));
  EXPECT_NEAR(metrics["vertex_error"]["mean"].get<double>(), run.vertex_error, kTolerance);
}

TEST(Report, PicturesAreRealImages) {
  const SyntheticRun run = MakeRun("report-images");
  const RunSummary summary = WriteRunReport(run.dir, SmallPictures());
  int pngs = 0;
  for (const Figure& figure : summary.figures) {
    for (const std::string& image : figure.images) {
      if (fs::path(image).extension() != ".png") continue;
      const Image png = ReadImage((fs::path(run.dir) / image).string());
      // Shaded meshes, colour maps and plots all have far more than a handful of colours.
      EXPECT_GT(DistinctColors(png), 30) << image;
      ++pngs;
    }
  }
  EXPECT_GE(pngs, 20);
}

TEST(Report, ExtraFiguresAppearAndMustExist) {
  const SyntheticRun run = MakeRun("report-extra");
  MakeDirectories(run.dir + "/figures");
  Image picture(8, 8, 3, 100);
  WritePng(run.dir + "/figures/later.png", picture);
  AppendFigures(run.dir, {{"Expressions", "Expression transfer", {"figures/later.png"}, "later issue"}});
  const RunSummary summary = WriteRunReport(run.dir, SmallPictures());
  const std::string html = ReadText(summary.report_path);
  EXPECT_NE(html.find("Expression transfer"), std::string::npos);
  EXPECT_NE(html.find("../figures/later.png"), std::string::npos);
  AppendFigures(run.dir, {{"Tracking", "Missing", {"figures/none.png"}, ""}});
  EXPECT_THROW(WriteRunReport(run.dir, SmallPictures()), InputError);
}

TEST(Report, MalformedInputsAreInputErrors) {
  const SyntheticRun run = MakeRun("report-bad");
  WriteFileAtomically(run.dir + "/align.json", "{\"rms_history\": [1, 2,");
  EXPECT_THROW(WriteRunReport(run.dir, SmallPictures()), InputError);
  EXPECT_THROW(WriteRunReport(run.dir + "/no-such-dir", SmallPictures()), InputError);
  ReportOptions bad = SmallPictures();
  bad.max_stage_pictures = 1;
  EXPECT_THROW(WriteRunReport(run.dir, bad), InputError);
}

TEST(Report, FitMetricsAloneFindTheScanAndThePose) {
  // What `facefit fit --out_metrics=D/fit.json --out_mesh=D/fitted.obj` leaves: no align.json,
  // no scan copy; fit.json names the scan and nests the alignment.
  const SyntheticRun source = MakeRun("report-fit-only-source");
  const std::string dir = testing::MakeTempDir("report-fit-only");
  fs::copy_file(source.dir + "/fitted.obj", dir + "/fitted.obj");
  Sim3 pose;
  pose.rotation = Eigen::AngleAxisd(0.5, Eigen::Vector3d::UnitX()).toRotationMatrix();
  nlohmann::json fit = {{"scan", source.dir + "/scan.ply"}, {"seconds", 2.0},
                        {"alignment", {{"scan_from_template", Sim3ToJson(pose)}}}};
  WriteFileAtomically(dir + "/fit.json", fit.dump());
  const RunSummary summary = WriteRunReport(dir, SmallPictures());
  EXPECT_TRUE(summary.has_scan_distance);
  EXPECT_DOUBLE_EQ(summary.fit_seconds, 2.0);
  const std::string html = ReadText(summary.report_path);
  EXPECT_NE(html.find("scan_front.png"), std::string::npos);
  EXPECT_NE(html.find("overlay_nonrigid_front.png"), std::string::npos);
}

TEST(Report, AnEmptyRunDirectoryStillGivesAPage) {
  const std::string dir = testing::MakeTempDir("report-empty");
  const RunSummary summary = WriteRunReport(dir, SmallPictures());
  EXPECT_TRUE(fs::is_regular_file(summary.report_path));
  EXPECT_FALSE(summary.has_vertex_error);
  for (const std::string& link : Links(ReadText(summary.report_path))) {
    EXPECT_TRUE(fs::is_regular_file(fs::path(dir) / "report" / link)) << link;
  }
}

TEST(Report, ViewerShowsScanAlignedFitColouredByDistanceAndTheRejectedVertices) {
  if (!ViewerBuilt()) FACEFIT_SKIP_WITHOUT_NODE_TOOL(ViewerBuildNote());
  const SyntheticRun run = MakeRun("report-viewer");
  const int n = ReadMesh(run.dir + "/fitted.obj").num_vertices();
  std::string status;
  for (int v = 0; v < n; ++v)
    status += v % 10 == 0 ? "distance\n" : v % 10 == 1 ? "scan_boundary\n" : "accepted\n";
  WriteFileAtomically(run.dir + "/pair_status.txt", status);
  const RunSummary summary = WriteRunReport(run.dir, SmallPictures());
  ASSERT_EQ(summary.viewer_path, run.dir + "/report/viewer.html");
  EXPECT_NE(ReadText(summary.report_path).find("href=\"viewer.html\""), std::string::npos);
  const nlohmann::json scene = testing::ReadViewerScene(summary.viewer_path);
  std::vector<std::string> ids;
  for (const nlohmann::json& layer : scene["layers"]) ids.push_back(layer["id"]);
  EXPECT_EQ(ids, (std::vector<std::string>{"scan", "aligned", "fitted", "rejected"}));
  // The scan's colours come along; the aligned template is hidden under the fit.
  EXPECT_TRUE(scene["layers"][0].contains("colors"));
  EXPECT_EQ(scene["layers"][1]["visible"], false);
  EXPECT_TRUE(scene["layers"][2].contains("colors"));
  EXPECT_EQ(scene["colorbar"]["layer"], "fitted");
  EXPECT_TRUE(fs::is_regular_file(fs::path(run.dir) / "report" /
                                  scene["colorbar"]["image"].get<std::string>()));
  // Every fifth vertex rejected, for two reasons.
  EXPECT_NE(scene["layers"][3]["name"].get<std::string>().find(
                std::to_string((n + 9) / 10 + (n + 8) / 10)),
            std::string::npos)
      << scene["layers"][3]["name"];
  EXPECT_EQ(scene["views"].size(), 3u);

  // A bad status line names the file and line.
  status.replace(status.find("accepted"), 8, "maybe");
  WriteFileAtomically(run.dir + "/pair_status.txt", status);
  try {
    WriteRunReport(run.dir, SmallPictures());
    ADD_FAILURE() << "a bad pair_status.txt was accepted";
  } catch (const InputError& error) {
    EXPECT_NE(std::string(error.what()).find("pair_status.txt:3"), std::string::npos)
        << error.what();
  }
  // --report_viewer=false leaves it out.
  fs::remove(run.dir + "/pair_status.txt");
  fs::remove(run.dir + "/report/viewer.html");
  ReportOptions options = SmallPictures();
  options.viewer = false;
  EXPECT_TRUE(WriteRunReport(run.dir, options).viewer_path.empty());
  EXPECT_FALSE(fs::exists(run.dir + "/report/viewer.html"));
}

}  // namespace
}  // namespace facefit
