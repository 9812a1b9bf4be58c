#include "facefit/io/obj.h"

#include <gtest/gtest.h>

#include <filesystem>

#include "facefit/io/image.h"
#include "facefit/io/read_mesh.h"
#include "io/io_test_util.h"
#include "support/test_data.h"

namespace facefit {
namespace {
namespace fs = std::filesystem;
using testing::ExpectSameMesh;
using testing::MakeTempDir;
using testing::WriteText;

TEST(ReadObj, FanTriangulatesPolygonsAndKeepsVertexOrder) {
  const std::string dir = MakeTempDir("obj");
  WriteText(dir + "/quad.obj",
            "# a quad and a pentagon\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0.5 2 0\n"
            "f 1 2 3 4\nf 4 3 5\n");
  const Mesh mesh = ReadObj(dir + "/quad.obj");
  ASSERT_EQ(mesh.num_vertices(), 5);
  EXPECT_EQ(mesh.positions.row(4), Eigen::RowVector3d(0.5, 2, 0));
  Triangles expected(3, 3);
  expected << 0, 1, 2, 0, 2, 3, 3, 2, 4;
  EXPECT_EQ(mesh.triangles, expected);
  EXPECT_FALSE(mesh.has_uvs());
  EXPECT_FALSE(mesh.has_normals());
}

TEST(ReadObj, NegativeRelativeIndices) {
  const std::string dir = MakeTempDir("obj");
  WriteText(dir + "/rel.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf -3 -2 -1\n");
  const Mesh mesh = ReadObj(dir + "/rel.obj");
  ASSERT_EQ(mesh.num_triangles(), 1);
  EXPECT_EQ(mesh.triangles.row(0), Eigen::RowVector3i(0, 1, 2));
}

TEST(ReadObj, PerVertexUvsWhenConsistentPerCornerOtherwise) {
  const std::string dir = MakeTempDir("obj");
  WriteText(dir + "/consistent.obj",
            "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nvt 0 0\nvt 1 0\nvt 0 1\nvt 1 1\n"
            "f 1/1 2/2 3/3\nf 2/2 4/4 3/3\n");
  const Mesh consistent = ReadObj(dir + "/consistent.obj");
  EXPECT_TRUE(consistent.has_uvs());
  EXPECT_FALSE(consistent.has_per_corner_uvs());
  EXPECT_EQ(consistent.uvs.row(3), Eigen::RowVector2d(1, 1));

  // Vertex 2 (index 1) has two different UVs: a seam.
  WriteText(dir + "/seam.obj",
            "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nvt 0 0\nvt 1 0\nvt 0 1\nvt 1 1\nvt 0.5 0.5\n"
            "f 1/1 2/2 3/3\nf 2/5 4/4 3/3\n");
  const Mesh seam = ReadObj(dir + "/seam.obj");
  ASSERT_TRUE(seam.has_per_corner_uvs());
  EXPECT_EQ(seam.uvs.rows(), 5);
  EXPECT_EQ(seam.uv_triangles.row(1), Eigen::RowVector3i(4, 3, 2));
}

TEST(ReadObj, InconsistentNormalsAreRecomputed) {
  const std::string dir = MakeTempDir("obj");
  WriteText(dir + "/n.obj",
            "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nvn 0 0 1\nvn 1 0 0\n"
            "f 1//1 2//1 3//1\nf 2//2 4//2 3//2\n");
  const Mesh mesh = ReadObj(dir + "/n.obj");
  ASSERT_TRUE(mesh.has_normals());
  for (int v = 0; v < 4; ++v) EXPECT_NEAR(mesh.normals(v, 2), 1.0, 1e-12) << v;
}

TEST(ReadObj, TextureResolvedBesideTheMtlAndMissingImageOnlyWarns) {
  const std::string dir = MakeTempDir("obj");
  fs::create_directories(dir + "/sub");
  WriteText(dir + "/sub/face.mtl", "newmtl skin\nKd 1 1 1\nmap_Kd skin.png\n");
  WriteText(dir + "/sub/face.obj",
            "mtllib face.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\nusemtl skin\n"
            "f 1/1 2/2 3/3\n");
  const Mesh mesh = ReadMesh(dir + "/sub/face.obj");  // skin.png does not exist: warning only.
  EXPECT_EQ(fs::path(mesh.texture_path), fs::path(dir + "/sub/skin.png"));
  EXPECT_EQ(mesh.num_triangles(), 1);
}

TEST(WriteObj, RoundTripIsExactWithEveryAttribute) {
  const std::string dir = MakeTempDir("obj");
  Mesh mesh = testing::MakeSphere(6, 8, 1.0 / 3.0);
  mesh.positions(0, 0) = 0.1 + 1e-17;  // Needs all 17 significant digits.
  mesh.colors = (mesh.positions.array() + 1.0) / 2.0;
  mesh.normals = mesh.positions.rowwise().normalized();
  mesh.uvs = mesh.positions.leftCols<2>();
  Image texture(2, 2, 3, 128);
  WritePng(dir + "/tex.png", texture);
  mesh.texture_path = dir + "/tex.png";
  WriteObj(dir + "/out.obj", mesh);
  EXPECT_TRUE(fs::exists(dir + "/out.mtl"));
  const Mesh loaded = ReadObj(dir + "/out.obj");
  ExpectSameMesh(mesh, loaded);
  EXPECT_EQ(fs::canonical(loaded.texture_path), fs::canonical(mesh.texture_path));

  // Per-corner UVs.
  Mesh seams = testing::MakeGrid(2, 2, 1.0, 1.0);
  seams.uvs = TexCoords::Random(seams.num_triangles() * 3, 2);
  seams.uv_triangles.resize(seams.num_triangles(), 3);
  for (int f = 0; f < seams.num_triangles(); ++f) seams.uv_triangles.row(f) << 3 * f, 3 * f + 1, 3 * f + 2;
  WriteObj(dir + "/seams.obj", seams);
  ExpectSameMesh(seams, ReadObj(dir + "/seams.obj"));
}

TEST(ReadObj, LoadSaveLoadIsIdentityOnSharedData) {
  FACEFIT_REQUIRE_SHARED_DATA();
  const std::string out_dir = MakeTempDir("obj-roundtrip");
  int files = 0;
  for (const auto& entry : fs::recursive_directory_iterator(testing::SharedDataDir())) {
    if (entry.path().extension() != ".obj") continue;
    SCOPED_TRACE(entry.path().string());
    const Mesh first = ReadObj(entry.path().string());
    const std::string copy = out_dir + "/copy.obj";
    WriteObj(copy, first);
    const Mesh second = ReadObj(copy);
    ExpectSameMesh(first, second);
    if (!first.texture_path.empty()) {
      EXPECT_EQ(fs::weakly_canonical(first.texture_path), fs::weakly_canonical(second.texture_path));
    }
    ++files;
  }
  EXPECT_GE(files, 70);  // 57 ICT expressions, neutral, 12 MeshMonk, Lee Perry-Smith, MediaPipe.
}

TEST(ReadObj, SharedDataCountsMatchTheReadme) {
  FACEFIT_REQUIRE_SHARED_DATA();
  const std::string data = testing::SharedDataDir();
  const Mesh ict = ReadObj(data + "/ict-face/neutral.obj");
  EXPECT_EQ(ict.num_vertices(), 9409);
  EXPECT_EQ(ict.num_triangles(), 18460);
  const Mesh lee = ReadObj(data + "/lee-perry-smith/LeePerrySmith.obj");
  EXPECT_EQ(lee.num_vertices(), 8838);
  EXPECT_EQ(lee.num_triangles(), 6 + 2 * 8833);  // 6 triangles and 8833 quads in the file.
  EXPECT_TRUE(lee.has_per_corner_uvs());
  EXPECT_TRUE(lee.has_normals());
  EXPECT_TRUE(fs::exists(lee.texture_path));
  const Mesh demo = ReadObj(data + "/meshmonk/demoFace.obj");  // Its .mtl is absent: warning.
  EXPECT_EQ(demo.num_vertices(), 25524);
  EXPECT_EQ(demo.num_triangles(), 50660);
  EXPECT_TRUE(demo.texture_path.empty());
}

TEST(ReadObj, BadInputThrowsInputErrorWithTheLine) {
  const std::string dir = MakeTempDir("obj-bad");
  WriteText(dir + "/empty.obj", "");
  EXPECT_INPUT_ERROR(ReadObj(dir + "/empty.obj"), "empty file");
  WriteText(dir + "/nan.obj", "v 0 0 0\nv 1 nan 0\nv 0 1 0\nf 1 2 3\n");
  EXPECT_INPUT_ERROR(ReadObj(dir + "/nan.obj"), "nan.obj:2: expected a finite number, found 'nan'");
  WriteText(dir + "/inf.obj", "v 0 0 0\nv 1 0 0\nv 0 1 1e999\nf 1 2 3\n");
  EXPECT_INPUT_ERROR(ReadObj(dir + "/inf.obj"), "inf.obj:3:");
  WriteText(dir + "/range.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\n\nf 1 2 4\n");
  EXPECT_INPUT_ERROR(ReadObj(dir + "/range.obj"), "range.obj:5: expected vertex indices in [1, 3]");
  WriteText(dir + "/negative.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 -4\n");
  EXPECT_INPUT_ERROR(ReadObj(dir + "/negative.obj"), "negative.obj:4:");
  WriteText(dir + "/zero.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n");
  EXPECT_INPUT_ERROR(ReadObj(dir + "/zero.obj"), "zero.obj");
  WriteText(dir + "/uv.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nf 1/1 2/2 3/1\n");
  EXPECT_INPUT_ERROR(ReadObj(dir + "/uv.obj"), "texture indices in [1, 1]");
  WriteText(dir + "/garbage.obj", "v 0 zero 0\n");
  EXPECT_INPUT_ERROR(ReadObj(dir + "/garbage.obj"), "garbage.obj:1");
  EXPECT_INPUT_ERROR(ReadObj(dir + "/absent.obj"), "cannot open");
}

}  // namespace
}  // namespace facefit
