// facefit demo: the whole pipeline runs, the report's pictures are real images, the headline
// numbers are printed and sane.

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <regex>
#include <set>
#include <sstream>

#include "facefit/io/gltf.h"
#include "facefit/io/image.h"
#include "support/test_data.h"

namespace facefit {
namespace {
namespace fs = std::filesystem;
using testing::FacefitBinary;
using testing::RunCommand;

// Distinct colours and the standard deviation of the grey level: a flat or nearly flat picture
// (a failed render) has few colours and almost no spread.
void ExpectRealImage(const fs::path& path) {
  const Image image = ReadImage(path.string());
  ASSERT_GE(image.channels, 3) << path;
  std::set<int> colors;
  double sum = 0, sum2 = 0;
  const int n = image.width * image.height;
  for (int y = 0; y < image.height; ++y) {
    for (int x = 0; x < image.width; ++x) {
      const std::uint8_t* p = image.at(x, y);
      colors.insert((p[0] << 16) | (p[1] << 8) | p[2]);
      const double grey = (p[0] + p[1] + p[2]) / 3.0;
      sum += grey;
      sum2 += grey * grey;
    }
  }
  const double deviation = std::sqrt(std::max(0.0, sum2 / n - (sum / n) * (sum / n)));
  // Legends and colour bars are mostly white with a few colours; renders have hundreds.
  const bool legend = path.filename().string().find("legend") != std::string::npos ||
                      path.filename().string().find("colorbar") != std::string::npos;
  EXPECT_GT(static_cast<int>(colors.size()), legend ? 4 : 50) << path;
  // A skin atlas is the face unrolled, with no background or shading: its spread is the skin's
  // (3 seen), a failed bake is flat or black.
  const bool atlas = path.filename().string().find("atlas") != std::string::npos;
  EXPECT_GT(deviation, atlas ? 1.0 : 5.0) << path;
}

TEST(Demo, RunsThePipelineAndWritesARealReport) {
  const std::string dir = testing::MakeTempDir("demo");
  std::string out;
  // A small template keeps the test near ten seconds; the default demo uses 6000 vertices.
  ASSERT_EQ(RunCommand(FacefitBinary() + " demo --out_dir=" + dir +
                           " --demo_real=off --demo_template_vertices=2500 --report_supersample=1",
                       &out),
            0)
      << out;
  EXPECT_NE(out.find("alignment vs truth: rotation"), std::string::npos) << out;
  EXPECT_NE(out.find("fit vs ground truth, all"), std::string::npos) << out;
  EXPECT_NE(out.find("real scan skipped"), std::string::npos) << out;

  const fs::path run = fs::path(dir) / "synthetic";
  const fs::path page = run / "report" / "index.html";
  ASSERT_TRUE(fs::is_regular_file(page));
  ASSERT_TRUE(fs::is_regular_file(fs::path(dir) / "index.html"));
  const std::string html = testing::ReadFile(page);
  const std::regex link("(?:src|href)=\"([^\"#][^\"]*)\"");
  int pngs = 0;
  for (auto it = std::sregex_iterator(html.begin(), html.end(), link); it != std::sregex_iterator(); ++it) {
    const fs::path target = page.parent_path() / (*it)[1].str();
    ASSERT_TRUE(fs::is_regular_file(target)) << target;
    if (target.extension() == ".png" && html.find("src=\"" + (*it)[1].str() + "\"") != std::string::npos) {
      ExpectRealImage(target);
      ++pngs;
    }
  }
  EXPECT_GT(pngs, 25);

  // The numbers exist and are finite; the loose bounds catch a broken pipeline, not a slightly
  // worse one: a fit whose mean vertex error exceeds 10 % of the face width (~14 mm) has failed.
  const nlohmann::json metrics = nlohmann::json::parse(testing::ReadFile(run / "report" / "metrics.json"));
  ASSERT_TRUE(metrics.contains("vertex_error")) << metrics.dump();
  ASSERT_TRUE(metrics.contains("alignment_error")) << metrics.dump();
  const double width = metrics["face_width"].get<double>();
  EXPECT_GT(width, 0.0);
  EXPECT_LT(metrics["vertex_error"]["mean"].get<double>(), 0.10 * width) << metrics.dump();
  EXPECT_LT(metrics["alignment_error"]["rotation_deg"].get<double>(), 10.0) << metrics.dump();

  // The rig: every face-model expression on the fit, near the person wearing it. A transfer that
  // fails (a wrong frame, a lost gauge) is many mm off; a working one adds well under 0.5 mm to
  // the neutral fit's error (0.01 mm seen).
  const MorphRig rig = ReadRigGlb((run / "rig.glb").string());
  EXPECT_EQ(rig.targets.size(), 10u);
  EXPECT_EQ(rig.texture.width, 1024) << "the rig wears the fit's atlas";
  EXPECT_EQ(html.find("expression_jaw_open.png") != std::string::npos, true);
  std::smatch numbers;
  ASSERT_TRUE(std::regex_search(out, numbers,
                                std::regex("wearing them ([0-9.]+) mm mean \\(the neutral fit: ([0-9.]+) mm\\)")))
      << out;
  EXPECT_LT(std::stod(numbers[1]) - std::stod(numbers[2]), 0.5) << out;

  // The texture: the outputs, the report's Texture section, and colours near the person's true
  // ones (1.4 of 255 seen; a texture sampled at the wrong place is tens off).
  for (const char* name : {"textured.obj", "colors.ply", "atlas.png", "atlas.obj"}) {
    EXPECT_TRUE(fs::is_regular_file(run / "texture" / name)) << name;
  }
  EXPECT_NE(html.find("texture_atlas.png"), std::string::npos);
  ASSERT_TRUE(std::regex_search(out, numbers, std::regex("true colours ([0-9.]+) of 255 mean")))
      << out;
  EXPECT_LT(std::stod(numbers[1]), 3.0) << out;
}

TEST(Demo, RunsOnTheRealScanWhenTheDataIsThere) {
  FACEFIT_REQUIRE_SHARED_DATA();
  const std::string dir = testing::MakeTempDir("demo-real");
  std::string out;
  ASSERT_EQ(RunCommand(FacefitBinary() + " demo --out_dir=" + dir + " --demo_synthetic=false --demo_real=on --data_dir=" +
                           testing::SharedDataDir() + " --report_supersample=1",
                       &out),
            0)
      << out;
  const fs::path page = fs::path(dir) / "meshmonk" / "report" / "index.html";
  ASSERT_TRUE(fs::is_regular_file(page)) << out;
  ExpectRealImage(fs::path(dir) / "meshmonk" / "report" / "overlay_nonrigid_front.png");
}

TEST(Demo, BadFlagsAreExit2) {
  std::string out;
  EXPECT_EQ(RunCommand(FacefitBinary() + " demo --demo_real=maybe", &out), 2) << out;
  EXPECT_EQ(RunCommand(FacefitBinary() + " demo --demo_real=on --data_dir=/nonexistent", &out), 2) << out;
  EXPECT_NE(out.find("--data_dir"), std::string::npos) << out;
  EXPECT_EQ(RunCommand(FacefitBinary() + " demo --demo_synthetic=false --demo_real=off", &out), 2) << out;
}

}  // namespace
}  // namespace facefit
