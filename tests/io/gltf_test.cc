#include "facefit/io/gltf.h"

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>

#include "support/expect_input_error.h"
#include "support/gltf_validator.h"
#include "support/test_data.h"

namespace facefit {
namespace {

// Positions travel as float32: 1e-6 of the extent is a few float roundings.
constexpr double kFloatTolerance = 1e-6;

// A 6 x 4 grid with a seam: the UVs of its right half are a separate chart, so the vertices of
// the middle column have two UVs each (per-corner UVs).
Mesh SeamedGrid() {
  Mesh mesh = testing::MakeGrid(6, 4, 60.0, 40.0);
  for (int i = 0; i < mesh.num_vertices(); ++i) mesh.positions(i, 2) = 0.1 * i;
  const int n = mesh.num_vertices();
  mesh.uvs.resize(2 * n, 2);
  for (int i = 0; i < n; ++i) {
    const double u = mesh.positions(i, 0) / 60.0, v = mesh.positions(i, 1) / 40.0;
    mesh.uvs.row(i) << 0.45 * u, v;                  // Left chart.
    mesh.uvs.row(n + i) << 0.55 + 0.45 * u, v;       // Right chart.
  }
  mesh.uv_triangles = mesh.triangles;
  for (int f = 0; f < mesh.num_triangles(); ++f) {
    const int cell = f / 2;
    if (cell % 6 >= 3) mesh.uv_triangles.row(f) += Eigen::RowVector3i::Constant(n);
  }
  return mesh;
}

MorphRig SmallRig() {
  MorphRig rig;
  rig.base = SeamedGrid();
  for (int k = 0; k < 3; ++k) {
    Points target = rig.base.positions;
    target.col(2) += Eigen::VectorXd::Constant(target.rows(), 1.0 + k);
    target(k, 0) += 2.5;
    rig.targets.push_back(target);
    rig.target_names.push_back("expression_" + std::to_string(k));
  }
  rig.metres_per_unit = 0.001;
  return rig;
}

TEST(RigGlb, RoundTripKeepsVerticesTargetsAndNamesInTemplateOrder) {
  const std::string dir = testing::MakeTempDir("gltf");
  const std::string path = dir + "/rig.glb";
  const MorphRig rig = SmallRig();
  WriteRigGlb(path, rig);
  const MorphRig back = ReadRigGlb(path);
  ASSERT_EQ(back.base.num_vertices(), rig.base.num_vertices());
  EXPECT_TRUE(back.base.triangles == rig.base.triangles);
  EXPECT_EQ(back.target_names, rig.target_names);
  ASSERT_EQ(back.targets.size(), rig.targets.size());
  EXPECT_LT((back.base.positions - rig.base.positions).cwiseAbs().maxCoeff(), kFloatTolerance * 60);
  for (size_t k = 0; k < rig.targets.size(); ++k) {
    EXPECT_LT((back.targets[k] - rig.targets[k]).cwiseAbs().maxCoeff(), kFloatTolerance * 60);
  }
  EXPECT_DOUBLE_EQ(back.metres_per_unit, 0.001);
  std::filesystem::remove_all(dir);
}

TEST(RigGlb, TheKhronosValidatorFindsNoErrors) {
  const std::string dir = testing::MakeTempDir("gltf");
  const std::string path = dir + "/rig.glb";
  WriteRigGlb(path, SmallRig());
  FACEFIT_EXPECT_VALID_GLTF(path);
  std::filesystem::remove_all(dir);
}

TEST(RigGlb, CarriesItsTextureAtlasAsAPngBaseColour) {
  const std::string dir = testing::MakeTempDir("gltf");
  MorphRig rig = SmallRig();
  rig.texture = Image(32, 16, 3);
  for (size_t p = 0; p < rig.texture.pixels.size(); ++p)
    rig.texture.pixels[p] = static_cast<std::uint8_t>(7 * p);
  WriteRigGlb(dir + "/textured.glb", rig);
  const MorphRig back = ReadRigGlb(dir + "/textured.glb");
  ASSERT_EQ(back.texture.width, 32);
  ASSERT_EQ(back.texture.height, 16);
  EXPECT_TRUE(back.texture.pixels == rig.texture.pixels) << "PNG is lossless";
  FACEFIT_EXPECT_VALID_GLTF(dir + "/textured.glb");
  EXPECT_TRUE(ReadRigGlb(dir + "/textured.glb").targets.size() == 3);
  std::filesystem::remove_all(dir);
}

TEST(RigGlb, WithoutUvsEveryVertexIsOneGltfVertex) {
  const std::string dir = testing::MakeTempDir("gltf");
  MorphRig rig = SmallRig();
  rig.base.uvs.resize(0, 2);
  rig.base.uv_triangles.resize(0, 3);
  WriteRigGlb(dir + "/bare.glb", rig);
  const MorphRig back = ReadRigGlb(dir + "/bare.glb");
  EXPECT_EQ(back.base.num_vertices(), rig.base.num_vertices());
  FACEFIT_EXPECT_VALID_GLTF(dir + "/bare.glb");
  std::filesystem::remove_all(dir);
}

TEST(RigGlb, AFileThatIsNotGlbIsRefusedByName) {
  const std::string dir = testing::MakeTempDir("gltf");
  const std::string path = dir + "/broken.glb";
  { std::ofstream(path) << "glTF but not really"; }
  EXPECT_INPUT_ERROR(ReadRigGlb(path), "broken.glb");
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace facefit
