#include "facefit/io/vrml.h"

#include <gtest/gtest.h>

#include <filesystem>

#include "io/io_test_util.h"
#include "support/test_data.h"

namespace facefit {
namespace {
namespace fs = std::filesystem;
using testing::ExpectSameMesh;
using testing::MakeTempDir;

// Two Shapes as BU-3DFE writes them: commas, comments, a quad and a pentagon, texCoordIndex,
// DEF/USE, an ImageTexture; the second shape reuses the first one's texture coordinates.
const char kTwoShapes[] = R"(#VRML V2.0 utf8
# BU-3DFE style
Transform { children [
  Shape {
    appearance Appearance { texture ImageTexture { url "F0001_NE00WH_F2D.bmp" } }
    geometry IndexedFaceSet {
      creaseAngle 1.5
      coord DEF pts Coordinate { point [ 0 0 0, 1 0 0, 1 1 0, 0 1 0, # a comment ]
                                         0.5 1.5 0 ] }
      texCoord DEF uvs TextureCoordinate { point [ 0 0, 1 0, 1 1, 0 1, 0.5 1 ] }
      coordIndex [ 0, 1, 2, 3, -1, 3, 2, 4, -1 ]
      texCoordIndex [ 0, 1, 2, 3, -1, 3, 2, 4, -1 ]
    }
  }
  Shape {
    geometry IndexedFaceSet {
      coord Coordinate { point [ 5 5 5 6 5 5 6 6 5 5 6 5 5.5 6.5 5 ] }
      texCoord USE uvs
      coordIndex [ 0 1 2 3 4 ]
      texCoordIndex [ 0 1 2 3 4 ]
    }
  }
] }
)";

TEST(ReadVrml, TwoShapesWithPolygonsTextureAndDefUse) {
  const Mesh mesh = ParseVrml(kTwoShapes, "/data/F0001.wrl");
  ASSERT_EQ(mesh.num_vertices(), 10);
  EXPECT_EQ(mesh.positions.row(4), Eigen::RowVector3d(0.5, 1.5, 0));
  EXPECT_EQ(mesh.positions.row(9), Eigen::RowVector3d(5.5, 6.5, 5));
  Triangles expected(6, 3);
  expected << 0, 1, 2, 0, 2, 3, 3, 2, 4, 5, 6, 7, 5, 7, 8, 5, 8, 9;
  EXPECT_EQ(mesh.triangles, expected);
  ASSERT_TRUE(mesh.has_uvs());
  EXPECT_FALSE(mesh.has_per_corner_uvs());  // Each vertex has one UV, so they are per vertex.
  EXPECT_EQ(mesh.uvs.row(9), Eigen::RowVector2d(0.5, 1));
  EXPECT_EQ(fs::path(mesh.texture_path), fs::path("/data/F0001_NE00WH_F2D.bmp"));
}

TEST(WriteVrml, RoundTripIsExact) {
  const std::string dir = MakeTempDir("wrl");
  Mesh mesh = testing::MakeSphere(4, 6, 1.0 / 7.0);
  mesh.colors = (mesh.positions.array() * 3.0 + 0.5).cwiseMax(0.0).cwiseMin(1.0);
  mesh.uvs = TexCoords::Random(mesh.num_triangles() * 3, 2);
  mesh.uv_triangles.resize(mesh.num_triangles(), 3);
  for (int f = 0; f < mesh.num_triangles(); ++f) mesh.uv_triangles.row(f) << 3 * f, 3 * f + 1, 3 * f + 2;
  mesh.texture_path = dir + "/face \"1\".png";
  WriteVrml(dir + "/out.wrl", mesh);
  const Mesh loaded = ReadVrml(dir + "/out.wrl");
  ExpectSameMesh(mesh, loaded);
  EXPECT_EQ(fs::path(loaded.texture_path), fs::path(mesh.texture_path));
}

TEST(ReadVrml, BadInputThrowsInputErrorWithTheLine) {
  EXPECT_INPUT_ERROR(ParseVrml("", "e.wrl"), "e.wrl:1: expected a '#VRML V2.0 utf8' header, found an empty file");
  EXPECT_INPUT_ERROR(ParseVrml("#VRML V1.0 ascii\n", "v1.wrl"), "v1.wrl:1:");
  EXPECT_INPUT_ERROR(ParseVrml("#VRML V2.0 utf8\nShape { geometry IndexedFaceSet {\n"
                               "coord Coordinate { point [ 0 0 0 ] }\n",
                               "open.wrl"),
                     "open.wrl:2: expected a '}' closing the '{' opened here (unbalanced brackets)");
  EXPECT_INPUT_ERROR(ParseVrml("#VRML V2.0 utf8\nShape { geometry IndexedFaceSet {\n"
                               "coord Coordinate { point [ 0 0 0 } }\n} }\n",
                               "mismatch.wrl"),
                     "mismatch.wrl:3: expected ']' to close the '[' of line 3");
  EXPECT_INPUT_ERROR(ParseVrml("#VRML V2.0 utf8\n}\n", "stray.wrl"), "stray.wrl:2:");
  const std::string prefix = "#VRML V2.0 utf8\nShape { geometry IndexedFaceSet {\n";
  EXPECT_INPUT_ERROR(ParseVrml(prefix + "coord Coordinate { point [ 0 0 0, 1 0 0, 0 1 0 ] }\n"
                                        "coordIndex [ 0 1 3 -1 ] } }\n", "range.wrl"),
                     "coordIndex entries in [0, 3) or -1, found 3");
  EXPECT_INPUT_ERROR(ParseVrml(prefix + "coord Coordinate { point [ 0 0 0, 1 0 0, 0 1 0 ] }\n"
                                        "coordIndex [ 0 1 -2 -1 ] } }\n", "negative.wrl"),
                     "found -2");
  EXPECT_INPUT_ERROR(ParseVrml(prefix + "coord Coordinate { point [ 0 0 0, 1 NaN 0,\n 0 1 0 ] }\n"
                                        "coordIndex [ 0 1 2 -1 ] } }\n", "nan.wrl"),
                     "nan.wrl:3: expected a finite number, found 'NaN'");
  EXPECT_INPUT_ERROR(ParseVrml(prefix + "coord Coordinate { point [ 0 0 0, 1 0 0, 0 1 ] }\n"
                                        "coordIndex [ 0 1 2 -1 ] } }\n", "pairs.wrl"),
                     "x y z triples");
  EXPECT_INPUT_ERROR(ParseVrml(prefix + "coord USE nothing\n} }\n", "use.wrl"), "unknown name 'nothing'");
  EXPECT_INPUT_ERROR(ParseVrml("#VRML V2.0 utf8\n" + std::string(5000, '['), "deep.wrl"), "nested at most");
}

}  // namespace
}  // namespace facefit
