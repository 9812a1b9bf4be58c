#include "facefit/render/viewer.h"

#include <gtest/gtest.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "facefit/util/errors.h"
#include "support/node_tools.h"
#include "support/test_data.h"

namespace facefit {
namespace {

std::string DecodeBase64(const std::string& text) {
  static constexpr char kAlphabet[] =
      "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  int bits = 0;
  unsigned value = 0;  // At most 14 pending bits; the mask keeps the shifts in range.
  for (char c : text) {
    const char* at = c == '\0' ? nullptr : std::strchr(kAlphabet, c);
    if (at == nullptr) break;  // '=' padding ends the data.
    value = ((value << 6) | static_cast<unsigned>(at - kAlphabet)) & 0xffffu;
    bits += 6;
    if (bits >= 8) {
      bits -= 8;
      out += static_cast<char>((value >> bits) & 0xffu);
    }
  }
  return out;
}

template <typename T>
std::vector<T> DecodeArray(const nlohmann::json& text) {
  const std::string bytes = DecodeBase64(text.get<std::string>());
  EXPECT_EQ(bytes.size() % sizeof(T), 0u);
  std::vector<T> values(bytes.size() / sizeof(T));
  std::memcpy(values.data(), bytes.data(), values.size() * sizeof(T));
  return values;
}

nlohmann::json SceneOf(const ViewerScene& scene, const ViewerOptions& options = ViewerOptions()) {
  const std::string text = ViewerSceneJson(scene, options);
  EXPECT_EQ(text.find("</"), std::string::npos) << "the scene could close its <script>";
  return nlohmann::json::parse(text);
}

ViewerScene OneView() {
  ViewerScene scene;
  scene.views.push_back(ViewerCamera{"front", "Front", {0, 0, 5}, {0, 0, 0}, {0, 1, 0}, 25.0});
  return scene;
}

// float32 keeps 24 bits: about 6e-8 relative to the coordinates' size.
constexpr double kFloat32Tolerance = 1e-6;

TEST(ViewerSceneJson, MeshAndPointLayersRoundTrip) {
  ViewerScene scene = OneView();
  scene.title = "a </script> title";
  scene.unit = "mm";
  scene.colorbar_image = "distance_colorbar.png";
  scene.colorbar_layer = "face";
  ViewerLayer face;
  face.id = "face";
  face.name = "Face";
  face.mesh = testing::MakeSphere(8, 12, 3.0);
  face.mesh.colors = Points::Constant(face.mesh.num_vertices(), 3, 0.5);
  face.mesh.colors(0, 0) = 1.0;
  face.opacity = 0.5;
  scene.layers.push_back(face);
  ViewerLayer points;
  points.id = "marks";
  points.name = "Marks";
  points.kind = ViewerLayer::Kind::kPoints;
  points.mesh.positions = face.mesh.positions.topRows(3);
  points.visible = false;
  scene.layers.push_back(points);

  const nlohmann::json json = SceneOf(scene);
  EXPECT_EQ(json["version"], 1);
  EXPECT_EQ(json["title"], "a </script> title");
  EXPECT_EQ(json["unit"], "mm");
  EXPECT_EQ(json["views"][0]["name"], "front");
  EXPECT_EQ(json["colorbar"]["layer"], "face");
  ASSERT_EQ(json["layers"].size(), 2u);
  const nlohmann::json& mesh = json["layers"][0];
  EXPECT_EQ(mesh["kind"], "mesh");
  EXPECT_EQ(mesh["opacity"], 0.5);
  const std::vector<float> positions = DecodeArray<float>(mesh["positions"]);
  ASSERT_EQ(positions.size(), static_cast<size_t>(face.mesh.positions.size()));
  for (size_t i = 0; i < positions.size(); ++i) {
    EXPECT_NEAR(positions[i], face.mesh.positions.data()[i], 3.0 * kFloat32Tolerance);
  }
  const std::vector<std::uint32_t> indices = DecodeArray<std::uint32_t>(mesh["indices"]);
  ASSERT_EQ(indices.size(), static_cast<size_t>(face.mesh.triangles.size()));
  for (size_t i = 0; i < indices.size(); ++i)
    EXPECT_EQ(indices[i], static_cast<std::uint32_t>(face.mesh.triangles.data()[i]));
  const std::string colors = DecodeBase64(mesh["colors"]);
  ASSERT_EQ(colors.size(), static_cast<size_t>(face.mesh.colors.size()));
  EXPECT_EQ(static_cast<unsigned char>(colors[0]), 255);
  EXPECT_EQ(static_cast<unsigned char>(colors[1]), 128);
  const nlohmann::json& marks = json["layers"][1];
  EXPECT_EQ(marks["kind"], "points");
  EXPECT_EQ(marks["visible"], false);
  EXPECT_EQ(DecodeArray<float>(marks["positions"]).size(), 9u);
  EXPECT_TRUE(json["notes"].empty());
}

TEST(ViewerSceneJson, PerCornerUvsSplitVerticesAndMorphsAndFramesFollow) {
  // Two triangles sharing an edge whose vertices take different UVs in each: a seam.
  ViewerLayer layer;
  layer.id = "rig";
  layer.name = "Rig";
  layer.mesh.positions.resize(4, 3);
  layer.mesh.positions << 0, 0, 0, 1, 0, 0, 0, 1, 0, 1, 1, 0;
  layer.mesh.triangles.resize(2, 3);
  layer.mesh.triangles << 0, 1, 2, 2, 1, 3;
  layer.mesh.uvs.resize(6, 2);
  layer.mesh.uvs << 0, 0, 0.5, 0, 0, 0.5, 0.6, 0.6, 0.6, 0.1, 1, 1;
  layer.mesh.uv_triangles.resize(2, 3);
  layer.mesh.uv_triangles << 0, 1, 2, 3, 4, 5;
  layer.texture = Image(8, 8, 3, 200);
  Points open = layer.mesh.positions;
  open.col(2).array() += 0.25;
  layer.morph_names = {"jaw_open"};
  layer.morph_positions = {open};
  layer.frames = {layer.mesh.positions, open};
  layer.frame_labels = {"frame_00000", "frame_00001"};
  ViewerScene scene = OneView();
  scene.layers.push_back(layer);

  const nlohmann::json json = SceneOf(scene);
  const nlohmann::json& out = json["layers"][0];
  // Vertices 1 and 2 have two UVs each: 4 + 2 page vertices.
  const std::vector<float> positions = DecodeArray<float>(out["positions"]);
  ASSERT_EQ(positions.size(), 18u);
  const std::vector<float> uvs = DecodeArray<float>(out["uvs"]);
  ASSERT_EQ(uvs.size(), 12u);
  const std::vector<std::uint32_t> indices = DecodeArray<std::uint32_t>(out["indices"]);
  ASSERT_EQ(indices.size(), 6u);
  for (int f = 0; f < 2; ++f) {
    for (int k = 0; k < 3; ++k) {
      const std::uint32_t v = indices[3 * f + k];
      const int source = layer.mesh.triangles(f, k), uv = layer.mesh.uv_triangles(f, k);
      for (int a = 0; a < 3; ++a) EXPECT_EQ(positions[3 * v + a], layer.mesh.positions(source, a));
      EXPECT_EQ(uvs[2 * v], static_cast<float>(layer.mesh.uvs(uv, 0)));
      EXPECT_EQ(uvs[2 * v + 1], static_cast<float>(layer.mesh.uvs(uv, 1)));
    }
  }
  const std::vector<float> offsets = DecodeArray<float>(out["morphs"][0]["offsets"]);
  ASSERT_EQ(offsets.size(), 18u);
  for (int v = 0; v < 6; ++v) {
    EXPECT_FLOAT_EQ(offsets[3 * v + 2], 0.25f);
    EXPECT_EQ(offsets[3 * v], 0.0f);
  }
  EXPECT_EQ(out["morphs"][0]["name"], "jaw_open");
  ASSERT_EQ(out["frames"]["positions"].size(), 2u);
  EXPECT_EQ(DecodeArray<float>(out["frames"]["positions"][1]).size(), 18u);
  EXPECT_EQ(out["frames"]["labels"][1], "frame_00001");
  EXPECT_EQ(out["texture"].get<std::string>().rfind("data:image/jpeg;base64,/9j/", 0), 0u);
}

TEST(ViewerSceneJson, MeshesOverTheBudgetAreDecimatedWithANote) {
  ViewerLayer layer;
  layer.id = "scan";
  layer.name = "Scan";
  layer.mesh = testing::MakeSphere(200, 200, 1.0);  // 80k triangles.
  layer.frames = {layer.mesh.positions, Points(2.0 * layer.mesh.positions)};
  ViewerScene scene = OneView();
  scene.layers.push_back(layer);
  ViewerOptions options;
  options.max_triangles = 10000;
  const nlohmann::json json = SceneOf(scene, options);
  const nlohmann::json& out = json["layers"][0];
  const size_t triangles = DecodeArray<std::uint32_t>(out["indices"]).size() / 3;
  EXPECT_LE(triangles, 10000u);
  EXPECT_GE(triangles, 5000u);
  const std::vector<float> positions = DecodeArray<float>(out["positions"]);
  const std::vector<float> doubled = DecodeArray<float>(out["frames"]["positions"][1]);
  ASSERT_EQ(doubled.size(), positions.size());
  for (size_t i = 0; i < positions.size(); ++i)
    EXPECT_NEAR(doubled[i], 2.0f * positions[i], kFloat32Tolerance);
  ASSERT_EQ(json["notes"].size(), 1u);
  EXPECT_NE(json["notes"][0].get<std::string>().find("Scan: decimated from " +
                                                     std::to_string(layer.mesh.num_triangles())),
            std::string::npos)
      << json["notes"][0];
}

TEST(ViewerOptions, CheckNamesTheField) {
  ViewerOptions options;
  options.max_triangles = 10;
  EXPECT_THROW(options.Check(), InputError);
  try {
    options.Check();
  } catch (const InputError& error) {
    EXPECT_NE(std::string(error.what()).find("max_triangles"), std::string::npos);
  }
}

TEST(ReportViewerCameras, FaceTheFaceLikeTheReportsViewsAtAnyScale) {
  const Mesh face = testing::MakeSphere(10, 10, 1.0);
  ViewFrame frame;
  frame.up = Eigen::Vector3d::UnitZ();
  frame.forward = -Eigen::Vector3d::UnitY();
  for (double scale : {1e-3, 1.0, 1e3}) {
    const std::vector<ViewerCamera> cameras =
        ReportViewerCameras(Points(scale * face.positions), frame, PictureOptions());
    ASSERT_EQ(cameras.size(), 3u);
    EXPECT_EQ(cameras[0].name, "front");
    EXPECT_EQ(cameras[2].name, "profile");
    const double degrees[] = {0.0, 45.0, 90.0};
    for (int i = 0; i < 3; ++i) {
      const Eigen::Vector3d towards_eye = (cameras[i].eye - cameras[i].target).normalized();
      EXPECT_NEAR(std::acos(std::clamp(towards_eye.dot(frame.forward), -1.0, 1.0)) * 180.0 / M_PI,
                  degrees[i], 1e-6);
      EXPECT_NEAR(cameras[i].up.dot(towards_eye), 0.0, 1e-9);
      EXPECT_GT(cameras[i].up.dot(frame.up), 0.99);
      // The orbit centre is the sphere's centre, the eye outside it.
      EXPECT_LT(cameras[i].target.norm(), 1e-9 * scale);
      EXPECT_GT((cameras[i].eye - cameras[i].target).norm(), 2.0 * scale);
    }
  }
}

TEST(WriteViewerHtml, OnePageWithTheSceneAndTheBundle) {
  if (!ViewerBuilt()) FACEFIT_SKIP_WITHOUT_NODE_TOOL(ViewerBuildNote());
  ViewerScene scene = OneView();
  ViewerLayer layer;
  layer.id = "face";
  layer.name = "Face";
  layer.mesh = testing::MakeSphere(8, 12, 1.0);
  scene.layers.push_back(layer);
  const std::string path = testing::MakeTempDir("viewer-html") + "/viewer.html";
  WriteViewerHtml(path, scene, ViewerOptions());
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  const std::string html = text.str();
  EXPECT_EQ(html.rfind("<!DOCTYPE html>", 0), 0u);
  EXPECT_NE(html.find("window.FACEFIT_SCENE = {"), std::string::npos);
  // Exactly two scripts, both inline; nothing the page would fetch.
  size_t scripts = 0;
  for (size_t at = html.find("</script>"); at != std::string::npos;
       at = html.find("</script>", at + 1))
    ++scripts;
  EXPECT_EQ(scripts, 2u);
  EXPECT_EQ(html.find("<script src"), std::string::npos);
  EXPECT_NE(ViewerBuildNote().find("three"), std::string::npos) << ViewerBuildNote();
}

}  // namespace
}  // namespace facefit
