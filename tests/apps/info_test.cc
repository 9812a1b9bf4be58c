// `facefit info` through the built binary: counts on the shared data, and the bad-input contract
// (exit code 2, one message, no abort).

#include <gtest/gtest.h>

#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "support/test_data.h"

namespace facefit {
namespace {
using testing::FacefitBinary;
using testing::MakeTempDir;
using testing::RunCommand;

void WriteText(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
}

// The JSON lines of the output, by file name.
std::map<std::string, nlohmann::json> JsonLines(const std::string& output) {
  std::map<std::string, nlohmann::json> by_file;
  std::istringstream lines(output);
  for (std::string line; std::getline(lines, line);) {
    if (line.empty() || line[0] != '{') continue;
    const nlohmann::json json = nlohmann::json::parse(line);
    by_file[json["file"].get<std::string>()] = json;
  }
  return by_file;
}

TEST(InfoCommand, CountsOnSharedDataMatchTheReadme) {
  FACEFIT_REQUIRE_SHARED_DATA();
  const std::string data = testing::SharedDataDir();
  struct Expected {
    std::string file;
    int vertices, triangles, boundary_loops, nonmanifold_edges;
    bool has_uv;
    std::string unit;
  };
  const std::vector<Expected> expected = {
      {data + "/ict-face/neutral.obj", 9409, 18460, 4, 0, true, "cm"},
      {data + "/meshmonk/demoFace.obj", 25524, 50660, 1, 3, true, "mm"},
      {data + "/meshmonk/Template.obj", 7160, 14050, 1, 0, true, "mm"},
      // Closed head: no boundary; 6 triangles + 8833 quads fan-triangulated.
      {data + "/lee-perry-smith/LeePerrySmith.obj", 8838, 6 + 2 * 8833, 0, 0, true, "cm"},
      {data + "/mediapipe/canonical_face_model.obj", 468, 898, 1, 0, true, "cm"},
      {data + "/spacetime-faces/neutral.ply", 7118, 14037, 2, 0, false, "mm"},
  };
  std::string command = FacefitBinary() + " info --json";
  for (const Expected& e : expected) command += " '" + e.file + "'";
  std::string output;
  ASSERT_EQ(RunCommand(command, &output), 0) << output;
  const auto by_file = JsonLines(output);
  for (const Expected& e : expected) {
    SCOPED_TRACE(e.file);
    ASSERT_EQ(by_file.count(e.file), 1u) << output;
    const nlohmann::json& json = by_file.at(e.file);
    EXPECT_EQ(json["vertices"], e.vertices);
    EXPECT_EQ(json["triangles"], e.triangles);
    EXPECT_EQ(json["boundary_loops"], e.boundary_loops);
    EXPECT_EQ(json["nonmanifold_edges"], e.nonmanifold_edges);
    EXPECT_EQ(json["has_uv"], e.has_uv);
    EXPECT_EQ(json["has_colors"], false);
    EXPECT_EQ(json["unit_guess"], e.unit);
    EXPECT_EQ(json["unreferenced_vertices"], 0);
    EXPECT_EQ(json["components"], 1);
  }
  EXPECT_EQ(by_file.at(data + "/lee-perry-smith/LeePerrySmith.obj")["texture_exists"], true);
  EXPECT_EQ(by_file.at(data + "/ict-face/neutral.obj")["format"], "obj");
}

TEST(InfoCommand, TextReportNamesTheDefects) {
  const std::string dir = MakeTempDir("info");
  // A repeated index (degenerate) and a far, unused vertex (no plausible face unit).
  WriteText(dir + "/two.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 5e3 5e3 5e3\nf 1 2 3\nf 1 1 2\n");
  std::string output;
  ASSERT_EQ(RunCommand(FacefitBinary() + " info " + dir + "/two.obj", &output), 0) << output;
  EXPECT_NE(output.find("4 vertices, 2 triangles"), std::string::npos) << output;
  EXPECT_NE(output.find("degenerate triangles 1"), std::string::npos) << output;
  EXPECT_NE(output.find("unreferenced vertices 1"), std::string::npos) << output;
  EXPECT_NE(output.find("unit guess unknown"), std::string::npos) << output;
}

TEST(InfoCommand, BadInputExitsTwoWithOneMessage) {
  const std::string dir = MakeTempDir("info-bad");
  WriteText(dir + "/empty.ply", "");
  WriteText(dir + "/cut.ply",
            "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\n"
            "property float y\nproperty float z\nend_header\n" + std::string(20, '\0'));
  WriteText(dir + "/fake.abs.gz", "1 rows\n1 columns\npixels (flag X Y Z):\n1 0 0 0\n");
  WriteText(dir + "/open.wrl", "#VRML V2.0 utf8\nShape {\n");
  WriteText(dir + "/scan.stl", "solid\n");
  WriteText(dir + "/nan.obj", "v 0 0 0\nv nan 0 0\nv 0 1 0\nf 1 2 3\n");
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"empty.ply", "empty.ply:1: expected a PLY file"},
      {"cut.ply", "truncated"},
      {"fake.abs.gz", "expected gzip data"},
      {"open.wrl", "open.wrl:2: expected a '}'"},
      {"scan.stl", "found '.stl'"},
      {"nan.obj", "nan.obj:2: expected a finite number"},
      {"absent.obj", "cannot open"},
  };
  for (const auto& [file, message] : cases) {
    std::string output;
    EXPECT_EQ(RunCommand(FacefitBinary() + " info " + dir + "/" + file, &output), 2) << output;
    EXPECT_NE(output.find("facefit info: error: "), std::string::npos) << output;
    EXPECT_NE(output.find(message), std::string::npos) << output;
    EXPECT_EQ(std::count(output.begin(), output.end(), '\n'), 1) << output;  // One message.
  }
}

TEST(InfoCommand, MissingTextureWarnsAndGoodFilesStillReported) {
  const std::string dir = MakeTempDir("info-texture");
  WriteText(dir + "/t.mtl", "newmtl m\nmap_Kd gone.png\n");
  WriteText(dir + "/t.obj", "mtllib t.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nusemtl m\nf 1/1 2/1 3/1\n");
  WriteText(dir + "/bad.obj", "");
  std::string output;
  EXPECT_EQ(RunCommand(FacefitBinary() + " info --json " + dir + "/t.obj", &output), 0) << output;
  EXPECT_NE(output.find("gone.png not found"), std::string::npos) << output;
  const auto by_file = JsonLines(output);
  ASSERT_EQ(by_file.count(dir + "/t.obj"), 1u) << output;
  EXPECT_EQ(by_file.at(dir + "/t.obj")["texture_exists"], false);
  EXPECT_EQ(by_file.at(dir + "/t.obj")["triangles"], 1);
  // A bad file among good ones: the good one is described, the exit code says something failed.
  EXPECT_EQ(RunCommand(FacefitBinary() + " info --json " + dir + "/bad.obj " + dir + "/t.obj", &output), 2);
  EXPECT_EQ(JsonLines(output).count(dir + "/t.obj"), 1u) << output;
  EXPECT_EQ(RunCommand(FacefitBinary() + " info", &output), 2) << output;
}

}  // namespace
}  // namespace facefit
