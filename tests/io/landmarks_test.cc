#include "facefit/io/landmarks.h"

#include <gtest/gtest.h>

#include "io/io_test_util.h"
#include "support/test_data.h"

namespace facefit {
namespace {
using testing::MakeTempDir;
using testing::WriteText;

TEST(ReadBnd, IndexXyzLinesOfAnyCount) {
  const std::string dir = MakeTempDir("bnd");
  WriteText(dir + "/f.bnd", "1 -47.5 28.25 71\r\n2\t-40 30 70.5\n\n# note\n83 0 0 1e2\n");
  const BndLandmarks landmarks = ReadBnd(dir + "/f.bnd");
  EXPECT_EQ(landmarks.ids, (std::vector<int>{1, 2, 83}));
  ASSERT_EQ(landmarks.positions.rows(), 3);
  EXPECT_EQ(landmarks.positions.row(2), Eigen::RowVector3d(0, 0, 100));
  WriteText(dir + "/bad.bnd", "1 0 0 0\n2 0 0\n3 0 0 0 0\n");
  EXPECT_INPUT_ERROR(ReadBnd(dir + "/bad.bnd"), "bad.bnd:3: expected 'index x y z', found 5 fields");
  WriteText(dir + "/nan.bnd", "1 0 0 0\n2 0 inf 0\n");
  EXPECT_INPUT_ERROR(ReadBnd(dir + "/nan.bnd"), "nan.bnd:2: expected a finite number, found 'inf'");
  WriteText(dir + "/empty.bnd", "");
  EXPECT_INPUT_ERROR(ReadBnd(dir + "/empty.bnd"), "empty file");
}

TEST(LandmarkCsv, RoundTripAndHeaderLine) {
  const std::string dir = MakeTempDir("csv");
  Points points(2, 3);
  points << 1.0 / 3.0, -2, 1e-300, 4, 5.5, 6;
  WriteLandmarkCsv(dir + "/l.csv", points);
  EXPECT_EQ(ReadLandmarkPositions(dir + "/l.csv"), points);
  WriteText(dir + "/h.csv", "x,y,z\n1,2,3\n");
  EXPECT_EQ(ReadLandmarkCsv(dir + "/h.csv").rows(), 1);
  WriteText(dir + "/bad.csv", "1,2,3\n4,5\n");
  EXPECT_INPUT_ERROR(ReadLandmarkCsv(dir + "/bad.csv"), "bad.csv:2: expected 'x,y,z', found 2 fields");
  EXPECT_INPUT_ERROR(ReadLandmarkPositions(dir + "/l.txt"), "ending in .bnd or .csv");
}

TEST(LandmarkCsv, MeshMonkFilesHaveFiveLandmarksEach) {
  FACEFIT_REQUIRE_SHARED_DATA();
  for (const char* name : {"DemoFaceLandmarks.csv", "TemplateLandmarks.csv"}) {
    const Points points = ReadLandmarkCsv(testing::SharedDataDir() + "/meshmonk/" + name);
    EXPECT_EQ(points.rows(), 5) << name;  // The README's "10" counts both files.
  }
  const Points demo = ReadLandmarkCsv(testing::SharedDataDir() + "/meshmonk/DemoFaceLandmarks.csv");
  EXPECT_EQ(demo.row(0), Eigen::RowVector3d(-5.7554, 60.053, 77.29));
}

TEST(VertexIndexList, CommentsBlankLinesAndRangeCheck) {
  const std::string dir = MakeTempDir("idx");
  WriteText(dir + "/l.txt", "# landmarks\n12\n\n7  # nose tip\n0\n");
  const std::vector<int> indices = ReadVertexIndexList(dir + "/l.txt");
  EXPECT_EQ(indices, (std::vector<int>{12, 7, 0}));
  WriteVertexIndexList(dir + "/w.txt", indices);
  EXPECT_EQ(ReadVertexIndexList(dir + "/w.txt"), indices);
  EXPECT_NO_THROW(CheckIndicesInRange(indices, 13, "l.txt"));
  EXPECT_INPUT_ERROR(CheckIndicesInRange(indices, 12, "l.txt"), "l.txt (entry 0): expected a vertex index in [0, 12), found 12");
  WriteText(dir + "/neg.txt", "3\n-1\n");
  EXPECT_INPUT_ERROR(ReadVertexIndexList(dir + "/neg.txt"), "neg.txt:2: expected a vertex index >= 0");
}

TEST(VertexIndexList, IctLandmarks68) {
  FACEFIT_REQUIRE_SHARED_DATA();
  const std::vector<int> indices =
      ReadVertexIndexList(testing::SharedDataDir() + "/ict-face/landmarks68.txt");
  EXPECT_EQ(indices.size(), 68u);
  EXPECT_EQ(indices[0], 1225);
  EXPECT_NO_THROW(CheckIndicesInRange(indices, 9409, "landmarks68.txt"));
}

}  // namespace
}  // namespace facefit
