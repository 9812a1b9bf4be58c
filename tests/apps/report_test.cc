// facefit report: a run directory in, D/report/index.html out, exit codes of the CLI contract.

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>

#include "facefit/io/read_mesh.h"
#include "facefit/io/transform_json.h"
#include "facefit/util/atomic_file.h"
#include "support/test_data.h"

namespace facefit {
namespace {
namespace fs = std::filesystem;
using testing::FacefitBinary;
using testing::RunCommand;

// A run directory with a scan, an aligned and a fitted template, their JSON files and flags.
std::string MakeRunDir() {
  const std::string dir = testing::MakeTempDir("cmd-report");
  WriteMesh(dir + "/scan.ply", testing::MakeSphere(24, 36, 1.0));
  Mesh cap = testing::MakeGrid(12, 12, 1.0, 1.0);
  cap.positions.col(0).array() -= 0.5;
  cap.positions.col(1).array() -= 0.5;
  for (int i = 0; i < cap.num_vertices(); ++i) {
    const double r2 = cap.positions.row(i).head<2>().squaredNorm();
    cap.positions(i, 2) = std::sqrt(1.0 - r2);
  }
  WriteMesh(dir + "/fitted.obj", cap);
  cap.positions *= 1.1;
  WriteMesh(dir + "/aligned.obj", cap);
  nlohmann::json align = Sim3ToJson(Sim3());
  align["rms_history"] = {0.2, 0.1, 0.05};
  align["seconds"] = 0.1;
  WriteFileAtomically(dir + "/align.json", align.dump());
  WriteFileAtomically(dir + "/fit.json", nlohmann::json{{"seconds", 0.2}, {"stages", {{{"ks", 50}, {"rms", 0.04}}, {{"ks", 1}, {"rms", 0.01}}}}}.dump());
  WriteFileAtomically(dir + "/flags.txt", "--seed=3\n");
  return dir;
}

TEST(ReportCommand, WritesAPageWhoseLinksAllExist) {
  const std::string dir = MakeRunDir();
  std::string out;
  ASSERT_EQ(RunCommand(FacefitBinary() + " report --run_dir=" + dir + " --report_image_width=200 --report_image_height=220", &out), 0) << out;
  EXPECT_NE(out.find("report: "), std::string::npos) << out;
  EXPECT_NE(out.find("times: align 0.10 s fit 0.20 s"), std::string::npos) << out;
  const fs::path page = fs::path(dir) / "report" / "index.html";
  ASSERT_TRUE(fs::is_regular_file(page));
  const std::string html = testing::ReadFile(page);
  const std::regex link("(?:src|href)=\"([^\"#][^\"]*)\"");
  int count = 0;
  for (auto it = std::sregex_iterator(html.begin(), html.end(), link); it != std::sregex_iterator(); ++it) {
    EXPECT_TRUE(fs::is_regular_file(page.parent_path() / (*it)[1].str())) << (*it)[1];
    ++count;
  }
  EXPECT_GT(count, 10);
}

TEST(ReportCommand, BadInputIsExit2) {
  std::string out;
  EXPECT_EQ(RunCommand(FacefitBinary() + " report", &out), 2) << out;
  EXPECT_NE(out.find("--run_dir"), std::string::npos) << out;
  EXPECT_EQ(RunCommand(FacefitBinary() + " report --run_dir=/nonexistent/run", &out), 2) << out;
  const std::string dir = MakeRunDir();
  EXPECT_EQ(RunCommand(FacefitBinary() + " report --run_dir=" + dir + " --report_colormap=jet", &out), 2) << out;
  EXPECT_NE(out.find("turbo"), std::string::npos) << out;
  WriteFileAtomically(dir + "/fit.json", "{not json");
  EXPECT_EQ(RunCommand(FacefitBinary() + " report --run_dir=" + dir, &out), 2) << out;
  EXPECT_NE(out.find("fit.json"), std::string::npos) << out;
}

}  // namespace
}  // namespace facefit
