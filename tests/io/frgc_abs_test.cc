#include "facefit/io/frgc_abs.h"

#include <gtest/gtest.h>

#include <filesystem>

#include "facefit/io/file_bytes.h"
#include "facefit/io/image.h"
#include "facefit/io/read_mesh.h"
#include "facefit/mesh/normals.h"
#include "io/io_test_util.h"
#include "support/test_data.h"

namespace facefit {
namespace {
namespace fs = std::filesystem;
using testing::MakeTempDir;
using testing::WriteText;

// A rows x cols plane z = -1000 (mm, in front of FRGC's camera), 1 mm pixels, X right, Y up.
RangeImage Plane(int rows, int cols) {
  RangeImage image;
  image.rows = rows;
  image.cols = cols;
  image.valid.assign(rows * cols, 1);
  image.xyz.resize(rows * cols, 3);
  for (int r = 0; r < rows; ++r) {
    for (int c = 0; c < cols; ++c) image.xyz.row(r * cols + c) << c, -r, -1000.0;
  }
  return image;
}

TEST(RangeImageToMesh, TwoTrianglesPerFullBlockOneForThreeValidPixels) {
  RangeImage image = Plane(3, 4);
  Mesh full = RangeImageToMesh(image);
  EXPECT_EQ(full.num_vertices(), 12);
  EXPECT_EQ(full.num_triangles(), 2 * 2 * 3);
  image.valid[0] = 0;  // Corner pixel: its block keeps one triangle.
  Mesh corner = RangeImageToMesh(image);
  EXPECT_EQ(corner.num_vertices(), 11);
  EXPECT_EQ(corner.num_triangles(), 11);
  ASSERT_EQ(corner.pixels.rows(), 11);
  EXPECT_EQ(corner.pixels.row(0), Eigen::RowVector2i(0, 1));
  EXPECT_EQ(corner.positions.row(0), image.xyz.row(1));
  // Pixel (1, 1) is in 4 blocks: the one with pixel 0 drops to 2 valid pixels (no triangle), the
  // three others to 3 valid (one triangle each); blocks row by row: 0 + 1 + 2 + 1 + 1 + 2.
  image.valid[5] = 0;
  EXPECT_EQ(RangeImageToMesh(image).num_triangles(), 7);
}

TEST(RangeImageToMesh, NormalsFaceTheCamera) {
  const Mesh mesh = RangeImageToMesh(Plane(4, 5));
  const Points normals = FaceNormals(mesh.positions, mesh.triangles);
  for (int f = 0; f < mesh.num_triangles(); ++f) EXPECT_NEAR(normals(f, 2), 1.0, 1e-12) << f;
}

TEST(RangeImageToMesh, DepthJumpsAreCut) {
  RangeImage image = Plane(4, 6);
  for (int r = 0; r < 4; ++r) {
    for (int c = 3; c < 6; ++c) image.xyz(r * 6 + c, 2) = -1100.0;  // A 100 mm step.
  }
  RangeTriangulationOptions options;
  const Mesh mesh = RangeImageToMesh(image, options);
  EXPECT_EQ(mesh.num_triangles(), 2 * 3 * (2 + 2));  // The column of blocks across the step is gone.
  options.max_edge_factor = 1000.0;
  EXPECT_EQ(RangeImageToMesh(image, options).num_triangles(), 2 * 3 * 5);
  options.max_edge_factor = 1.0;
  EXPECT_INPUT_ERROR(RangeImageToMesh(image, options), "max_edge_factor");
}

TEST(FrgcAbs, WriteReadRoundTripPlainAndGzip) {
  const std::string dir = MakeTempDir("abs");
  RangeImage image = Plane(3, 5);
  image.valid[7] = 0;
  image.xyz(2, 1) = 1.0 / 3.0;
  for (const char* name : {"/scan.abs", "/scan.abs.gz"}) {
    WriteFrgcAbs(dir + name, image);
    const RangeImage loaded = ReadFrgcAbs(dir + name);
    EXPECT_EQ(loaded.rows, 3);
    EXPECT_EQ(loaded.cols, 5);
    EXPECT_EQ(loaded.valid, image.valid);
    for (int i = 0; i < 15; ++i) {
      if (image.valid[i]) {
        EXPECT_EQ(loaded.xyz.row(i), image.xyz.row(i)) << i;
      }
    }
  }
  const std::string bytes = ReadFileBytes(dir + "/scan.abs.gz");
  EXPECT_EQ(static_cast<unsigned char>(bytes[0]), 0x1f);
  const Mesh mesh = ReadMesh(dir + "/scan.abs.gz");
  EXPECT_EQ(mesh.num_vertices(), 14);
}

TEST(FrgcAbs, NumbersAreSplitByAnyWhitespace) {
  const std::string dir = MakeTempDir("abs");
  WriteText(dir + "/odd.abs",
            "2 rows\n2 columns\npixels (flag X Y Z):\n1 1\n1 0 0 1 0 -999999 0 0 -1 -999999 "
            "-5 -5\n-5 -999999\n");
  const RangeImage image = ReadFrgcAbs(dir + "/odd.abs");
  EXPECT_EQ(image.valid, (std::vector<std::uint8_t>{1, 1, 1, 0}));
  EXPECT_EQ(image.xyz.row(2), Eigen::RowVector3d(0, -1, -5));
  EXPECT_EQ(RangeImageToMesh(image).num_triangles(), 1);
}

TEST(FrgcAbs, CompanionPhotoGivesColoursAndUvs) {
  const std::string dir = MakeTempDir("abs");
  WriteFrgcAbs(dir + "/04201d550.abs", Plane(4, 4));
  Image photo(8, 8, 3, 0);
  for (int y = 0; y < 8; ++y) {
    for (int x = 0; x < 8; ++x) photo.at(x, y)[0] = static_cast<std::uint8_t>(30 * x);
  }
  // The colour photo is numbered one above the range image, as FRGC does.
  WritePng(dir + "/04201d551.png", photo);
  fs::rename(dir + "/04201d551.png", dir + "/04201d551.ppm");  // stb reads by content.
  EXPECT_EQ(fs::path(FindFrgcCompanionImage(dir + "/04201d550.abs")).filename(), "04201d551.ppm");
  const Mesh mesh = ReadFrgcAbsMesh(dir + "/04201d550.abs");
  ASSERT_TRUE(mesh.has_colors());
  ASSERT_TRUE(mesh.has_uvs());
  // Pixel column 3 of 4 (centre u = 3.5 / 4) maps to photo column 7 of 8: red 210.
  EXPECT_NEAR(mesh.colors(3, 0), 210.0 / 255.0, 1e-12);
  EXPECT_NEAR(mesh.uvs(3, 0), 3.5 / 4.0, 1e-12);
  EXPECT_NEAR(mesh.uvs(3, 1), 1.0 - 0.5 / 4.0, 1e-12);
  EXPECT_EQ(FindFrgcCompanionImage(dir + "/04201d560.abs"), "");  // Two digits away.
}

TEST(FrgcAbs, BadInputThrowsInputError) {
  const std::string dir = MakeTempDir("abs-bad");
  WriteText(dir + "/empty.abs", "");
  EXPECT_INPUT_ERROR(ReadFrgcAbs(dir + "/empty.abs"), "empty file");
  WriteText(dir + "/few.abs", "2 rows\n2 columns\npixels (flag X Y Z):\n1 1 1 1\n0 1 0 1\n0 0 1 1\n"
                              "-1 -1 -1\n");
  EXPECT_INPUT_ERROR(ReadFrgcAbs(dir + "/few.abs"), "expected 4 Z values (rows*columns from the header)");
  WriteText(dir + "/many.abs", "2 rows\n2 columns\npixels (flag X Y Z):\n1 1 1 1\n0 1 0 1\n0 0 1 1\n"
                               "-1 -1 -1 -1 -1\n");
  EXPECT_INPUT_ERROR(ReadFrgcAbs(dir + "/many.abs"), "many.abs:7: expected the end of the file");
  WriteText(dir + "/huge.abs", "60000 rows\n60000 columns\npixels (flag X Y Z):\n1 1\n");
  EXPECT_INPUT_ERROR(ReadFrgcAbs(dir + "/huge.abs"), "the header's counts");
  WriteText(dir + "/header.abs", "480 lines\n");
  EXPECT_INPUT_ERROR(ReadFrgcAbs(dir + "/header.abs"), "header.abs:1: expected 'rows'");
  WriteText(dir + "/flag.abs", "1 rows\n1 columns\npixels (flag X Y Z):\n2 0 0 0\n");
  EXPECT_INPUT_ERROR(ReadFrgcAbs(dir + "/flag.abs"), "flag.abs:4: expected a pixel flag 0 or 1");
  WriteText(dir + "/nan.abs", "1 rows\n1 columns\npixels (flag X Y Z):\n1\n0\nnan\n0\n");
  EXPECT_INPUT_ERROR(ReadFrgcAbs(dir + "/nan.abs"), "nan.abs:6: expected an Y value (a finite number)");
  WriteText(dir + "/fake.abs.gz", "1 rows\n1 columns\npixels (flag X Y Z):\n1 0 0 0\n");
  EXPECT_INPUT_ERROR(ReadFrgcAbs(dir + "/fake.abs.gz"), "expected gzip data");
  const std::string gz = GzipCompress("1 rows\n1 columns\npixels (flag X Y Z):\n1 0 0 0\n");
  WriteText(dir + "/cut.abs.gz", gz.substr(0, gz.size() / 2));
  EXPECT_INPUT_ERROR(ReadFrgcAbs(dir + "/cut.abs.gz"), "complete gzip stream");
}

}  // namespace
}  // namespace facefit
