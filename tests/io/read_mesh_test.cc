#include "facefit/io/read_mesh.h"

#include <gtest/gtest.h>

#include <filesystem>

#include "facefit/io/frgc_abs.h"
#include "io/io_test_util.h"
#include "support/test_data.h"

namespace facefit {
namespace {
namespace fs = std::filesystem;
using testing::ExpectSameMesh;
using testing::MakeTempDir;

TEST(MeshFormatOf, ByExtensionIgnoringCase) {
  EXPECT_EQ(MeshFormatOf("a/B.OBJ"), "obj");
  EXPECT_EQ(MeshFormatOf("x.Ply"), "ply");
  EXPECT_EQ(MeshFormatOf("04201d550.abs"), "abs");
  EXPECT_EQ(MeshFormatOf("04201d550.ABS.GZ"), "abs");
  EXPECT_EQ(MeshFormatOf("F0001_NE00WH_F3D.wrl"), "wrl");
  EXPECT_INPUT_ERROR(MeshFormatOf("scan.stl"),
                     "scan.stl: expected a mesh file ending in .obj, .ply, .abs, .abs.gz or .wrl (any case), found '.stl'");
  EXPECT_INPUT_ERROR(MeshFormatOf("scan.gz"), "found '.gz'");
}

TEST(WriteMesh, EveryFormatRoundTripsThroughReadMesh) {
  const std::string dir = MakeTempDir("read-mesh");
  const Mesh mesh = testing::MakeSphere(5, 9, 80.0);
  for (const char* name : {"m.obj", "m.PLY", "m.wrl"}) {
    WriteMesh(dir + "/" + name, mesh);
    ExpectSameMesh(mesh, ReadMesh(dir + "/" + name));
  }
  WriteMesh(dir + "/ascii.ply", mesh, /*ascii=*/true);
  ExpectSameMesh(mesh, ReadMesh(dir + "/ascii.ply"));
  // No temporary files are left behind.
  for (const auto& entry : fs::directory_iterator(dir)) {
    EXPECT_EQ(entry.path().string().find(".tmp"), std::string::npos) << entry.path();
  }
  EXPECT_INPUT_ERROR(WriteMesh(dir + "/m.abs", mesh), "range-image pixels");
  EXPECT_INPUT_ERROR(WriteMesh(dir + "/m.stl", mesh), "found '.stl'");
}

TEST(WriteMesh, AbsMeshKeepsItsPixels) {
  const std::string dir = MakeTempDir("read-mesh");
  RangeImage image;
  image.rows = 3;
  image.cols = 3;
  image.valid = {1, 1, 0, 1, 1, 1, 1, 1, 1};
  image.xyz.resize(9, 3);
  for (int i = 0; i < 9; ++i) image.xyz.row(i) << i % 3, -(i / 3), -900.0 - i;
  const Mesh mesh = RangeImageToMesh(image);
  WriteMesh(dir + "/s.abs.gz", mesh);
  ExpectSameMesh(mesh, ReadMesh(dir + "/s.abs.gz"));
}

TEST(ReadMesh, MissingTextureImageIsOnlyAWarning) {
  const std::string dir = MakeTempDir("read-mesh");
  Mesh mesh = testing::MakeGrid(2, 2, 1.0, 1.0);
  mesh.uvs = mesh.positions.leftCols<2>();
  mesh.texture_path = dir + "/absent.png";
  for (const char* name : {"t.obj", "t.ply", "t.wrl"}) {
    WriteMesh(dir + "/" + name, mesh);
    const Mesh loaded = ReadMesh(dir + "/" + name);
    EXPECT_EQ(fs::path(loaded.texture_path), fs::path(mesh.texture_path)) << name;
    EXPECT_EQ(loaded.num_triangles(), mesh.num_triangles()) << name;
  }
}

}  // namespace
}  // namespace facefit
