#include "facefit/io/ply.h"

#include <gtest/gtest.h>

#include <cstring>
#include <filesystem>

#include "io/io_test_util.h"
#include "support/test_data.h"

namespace facefit {
namespace {
namespace fs = std::filesystem;
using testing::ExpectSameMesh;
using testing::MakeTempDir;
using testing::WriteText;

template <typename T>
void Put(std::string* out, T value, bool big_endian) {
  char raw[sizeof(T)];
  std::memcpy(raw, &value, sizeof(T));
  if (big_endian) std::reverse(raw, raw + sizeof(T));
  out->append(raw, sizeof(T));
}

Mesh FullMesh() {
  Mesh mesh = testing::MakeSphere(5, 7, 2.0);
  mesh.normals = mesh.positions.rowwise().normalized();
  mesh.colors = Points::Zero(mesh.num_vertices(), 3);
  for (int v = 0; v < mesh.num_vertices(); ++v) {
    mesh.colors.row(v) << (v % 256) / 255.0, ((3 * v) % 256) / 255.0, 1.0;
  }
  mesh.uvs = mesh.positions.leftCols<2>() / 3.0;
  return mesh;
}

TEST(WritePly, BinaryAndAsciiRoundTripsAreExact) {
  const std::string dir = MakeTempDir("ply");
  const Mesh mesh = FullMesh();  // Colours are multiples of 1/255, so uchar keeps them exactly.
  WritePly(dir + "/b.ply", mesh);
  ExpectSameMesh(mesh, ReadPly(dir + "/b.ply"));
  WritePly(dir + "/a.ply", mesh, /*ascii=*/true);
  ExpectSameMesh(mesh, ReadPly(dir + "/a.ply"));

  Mesh seams = testing::MakeGrid(3, 2, 1.0, 1.0);
  seams.uvs = TexCoords::Random(seams.num_triangles() * 3, 2);
  seams.uv_triangles.resize(seams.num_triangles(), 3);
  for (int f = 0; f < seams.num_triangles(); ++f) seams.uv_triangles.row(f) << 3 * f, 3 * f + 1, 3 * f + 2;
  seams.texture_path = dir + "/tex.png";
  for (bool ascii : {false, true}) {
    WritePly(dir + "/s.ply", seams, ascii);
    const Mesh loaded = ReadPly(dir + "/s.ply");
    ExpectSameMesh(seams, loaded);
    EXPECT_EQ(fs::path(loaded.texture_path), fs::path(seams.texture_path));
  }
}

// A big-endian file with uchar colours, a skipped scalar and list property, an unknown element,
// ushort/uint indices counted by int8, and a quad.
TEST(ReadPly, BigEndianWithUnknownPropertiesAndElements) {
  std::string bytes =
      "ply\r\nformat binary_big_endian 1.0\r\ncomment made by hand\r\n"
      "element vertex 4\r\nproperty float x\r\nproperty float y\r\nproperty double z\r\n"
      "property short quality\r\nproperty list uchar int extra\r\n"
      "property uchar red\r\nproperty uchar green\r\nproperty uchar blue\r\nproperty uchar alpha\r\n"
      "element edge 1\r\nproperty int a\r\nproperty int b\r\n"
      "element face 1\r\nproperty list char uint vertex_indices\r\nproperty float area\r\n"
      "end_header\r\n";
  const float xy[4][2] = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
  for (int v = 0; v < 4; ++v) {
    Put<float>(&bytes, xy[v][0], true);
    Put<float>(&bytes, xy[v][1], true);
    Put<double>(&bytes, 0.25 * v, true);
    Put<int16_t>(&bytes, 7, true);
    Put<uint8_t>(&bytes, 2, true);
    Put<int32_t>(&bytes, -1, true);
    Put<int32_t>(&bytes, -2, true);
    for (uint8_t c : {uint8_t(255), uint8_t(0), uint8_t(51), uint8_t(9)}) Put<uint8_t>(&bytes, c, true);
  }
  Put<int32_t>(&bytes, 0, true);
  Put<int32_t>(&bytes, 1, true);
  Put<int8_t>(&bytes, 4, true);
  for (uint32_t i : {0u, 1u, 2u, 3u}) Put<uint32_t>(&bytes, i, true);
  Put<float>(&bytes, 1.0f, true);
  const Mesh mesh = ParsePly(bytes, "big.ply");
  ASSERT_EQ(mesh.num_vertices(), 4);
  EXPECT_EQ(mesh.positions.row(3), Eigen::RowVector3d(0, 1, 0.75));
  ASSERT_TRUE(mesh.has_colors());
  EXPECT_EQ(mesh.colors.row(2), Eigen::RowVector3d(1.0, 0.0, 0.2));
  Triangles expected(2, 3);
  expected << 0, 1, 2, 0, 2, 3;
  EXPECT_EQ(mesh.triangles, expected);
}

TEST(ReadPly, AsciiWithAlternativeNamesAndFloatColours) {
  const std::string text =
      "ply\nformat ascii 1.0\nelement vertex 3\nproperty double x\nproperty double y\n"
      "property double z\nproperty float diffuse_red\nproperty float diffuse_green\n"
      "property float diffuse_blue\nproperty float texture_s\nproperty float texture_t\n"
      "element face 1\nproperty list uint8 int32 vertex_index\nend_header\n"
      "0 0 0 0.5 0.25 1 0 0\n1 0 0 0 0 0 1 0\n0 1 0 1 1 1 0 1\n3 0 1 2\n";
  const Mesh mesh = ParsePly(text, "alt.ply");
  ASSERT_TRUE(mesh.has_colors());
  EXPECT_EQ(mesh.colors.row(0), Eigen::RowVector3d(0.5, 0.25, 1));
  ASSERT_TRUE(mesh.has_uvs());
  EXPECT_EQ(mesh.uvs.row(2), Eigen::RowVector2d(0, 1));
  EXPECT_EQ(mesh.num_triangles(), 1);
}

TEST(ReadPly, SharedSpacetimeFramesHaveTheReadmeCounts) {
  FACEFIT_REQUIRE_SHARED_DATA();
  for (const char* frame : {"neutral", "smile", "disgust", "surprise"}) {
    const Mesh mesh = ReadPly(testing::SharedDataDir() + "/spacetime-faces/" + frame + ".ply");
    EXPECT_EQ(mesh.num_vertices(), 7118) << frame;
    EXPECT_EQ(mesh.num_triangles(), 14037) << frame;
  }
}

std::string BinaryTriangleHeader(int vertices, int faces) {
  return "ply\nformat binary_little_endian 1.0\nelement vertex " + std::to_string(vertices) +
         "\nproperty float x\nproperty float y\nproperty float z\nelement face " +
         std::to_string(faces) + "\nproperty list uchar int vertex_indices\nend_header\n";
}

std::string BinaryTriangle(const int (&indices)[3], float nan_at_vertex = -1) {
  std::string bytes = BinaryTriangleHeader(3, 1);
  for (int v = 0; v < 3; ++v) {
    for (int k = 0; k < 3; ++k) {
      Put<float>(&bytes, (v == nan_at_vertex && k == 1) ? NAN : float(v == k), false);
    }
  }
  Put<uint8_t>(&bytes, 3, false);
  for (int i : indices) Put<int32_t>(&bytes, i, false);
  return bytes;
}

TEST(ReadPly, BadInputThrowsInputErrorWithOffsetOrLine) {
  EXPECT_NO_THROW(ParsePly(BinaryTriangle({0, 1, 2}), "ok.ply"));
  EXPECT_INPUT_ERROR(ParsePly("", "empty.ply"), "empty.ply:1: expected a PLY file");
  EXPECT_INPUT_ERROR(ParsePly("solid x\n", "stl.ply"), "stl.ply:1: expected 'ply'");
  // Truncated in the middle of the face list.
  const std::string full = BinaryTriangle({0, 1, 2});
  EXPECT_INPUT_ERROR(ParsePly(full.substr(0, full.size() - 3), "cut.ply"), "truncated");
  // Truncated in the vertices.
  const std::string header = BinaryTriangleHeader(3, 1);
  EXPECT_INPUT_ERROR(ParsePly(full.substr(0, header.size() + 20), "cut2.ply"), "cut2.ply");
  // A header count far larger than the file: refused before allocating.
  EXPECT_INPUT_ERROR(ParsePly(BinaryTriangleHeader(2000000000, 1) + std::string(64, '\0'), "huge.ply"),
                     "huge.ply:3: expected 2000000000 vertex elements");
  EXPECT_INPUT_ERROR(ParsePly(BinaryTriangle({0, 1, 3}), "range.ply"), "vertex indices in [0, 3)");
  EXPECT_INPUT_ERROR(ParsePly(BinaryTriangle({0, -1, 2}), "negative.ply"), "found -1");
  EXPECT_INPUT_ERROR(ParsePly(BinaryTriangle({0, 1, 2}, 1), "nan.ply"), "(vertex 1)");
  const std::string ascii_nan =
      "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\n"
      "property float z\nend_header\n0 inf 0\n";
  EXPECT_INPUT_ERROR(ParsePly(ascii_nan, "inf.ply"), "NaN or infinite");
  const std::string ascii_short =
      "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\n"
      "property float z\nend_header\n0.0000 1.0000 0.0000\n";
  EXPECT_INPUT_ERROR(ParsePly(ascii_short, "short.ply"), "short.ply:9: expected a value for property 'x' of vertex 1");
  EXPECT_INPUT_ERROR(ParsePly("ply\nformat ascii 1.0\nelement vertex 1\nproperty half x\n", "type.ply"),
                     "type.ply:4: expected a PLY type");
  EXPECT_INPUT_ERROR(ParsePly("ply\nformat ascii 1.0\nelement vertex 1\n", "noend.ply"), "'end_header'");
}

}  // namespace
}  // namespace facefit
