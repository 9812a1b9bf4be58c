#include "facefit/pipeline/expressions.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <filesystem>
#include <fstream>

#include "facefit/io/read_mesh.h"
#include "facefit/mesh/topology.h"
#include "tests/support/expect_input_error.h"
#include "tests/support/face_template.h"
#include "tests/support/test_data.h"

namespace facefit {
namespace {
namespace fs = std::filesystem;

// As in the solver's tests: exact transfers leave round-off only (~1e-13 of the size here).
constexpr double kExact = 1e-10;

double Diagonal(const Points& p) { return (p.colwise().maxCoeff() - p.colwise().minCoeff()).norm(); }

// A smile-like expression on the synthetic face: the mouth corners pull up and back, the lower
// face drops a little (the mouth opening widens).
Points Smile(const Points& neutral) {
  Points out = neutral;
  const Eigen::RowVector3d center = neutral.colwise().mean();
  const double size = Diagonal(neutral);
  for (int i = 0; i < neutral.rows(); ++i) {
    const Eigen::RowVector3d p = (neutral.row(i) - center) / size;
    const double corner = std::exp(-((std::abs(p.x()) - 0.12) * (std::abs(p.x()) - 0.12) +
                                     (p.y() + 0.15) * (p.y() + 0.15)) / 0.004);
    out.row(i) += size * Eigen::RowVector3d(0.01 * corner * (p.x() > 0 ? 1 : -1), 0.015 * corner,
                                            -0.01 * corner);
    if (p.y() < -0.2) out(i, 1) -= 0.01 * size * (-0.2 - p.y());
  }
  return out;
}

TEST(ExpressionFiles, AFolderGivesItsMeshFilesInNameOrder) {
  const std::string dir = testing::MakeTempDir("expressions");
  for (const char* name : {"b.obj", "a.ply", "notes.txt", "c.obj"}) std::ofstream(fs::path(dir) / name) << "x";
  const std::vector<std::string> files = ExpressionFiles(dir);
  ASSERT_EQ(files.size(), 3u);
  EXPECT_EQ(fs::path(files[0]).filename(), "a.ply");
  EXPECT_EQ(fs::path(files[2]).filename(), "c.obj");
  EXPECT_EQ(ExpressionName(files[1]), "b");
  EXPECT_EQ(ExpressionName("scan.abs.gz"), "scan");
  fs::remove_all(dir);
}

TEST(ExpressionFiles, EmptyFoldersMissingFilesAndTwiceOneNameAreRefused) {
  const std::string dir = testing::MakeTempDir("expressions");
  EXPECT_INPUT_ERROR(ExpressionFiles(dir), "a folder with expression meshes");
  EXPECT_INPUT_ERROR(ExpressionFiles(dir + "/none.obj"), "none.obj");
  std::ofstream(fs::path(dir) / "smile.obj") << "x";
  std::ofstream(fs::path(dir) / "smile.ply") << "x";
  EXPECT_INPUT_ERROR(ExpressionFiles(dir), "smile");
  EXPECT_INPUT_ERROR(ExpressionFiles(dir + "/smile.obj," + dir + "/smile.ply"), "smile");
  fs::remove_all(dir);
}

TEST(CheckSameTopology, NamesTheFileAndBothCounts) {
  const Mesh& face = testing::SmallFaceTemplate();
  Mesh fewer = face;
  fewer.positions.conservativeResize(face.num_vertices() - 5, 3);
  EXPECT_INPUT_ERROR(CheckSameTopology(fewer, "x.obj", face, "n.obj"),
                     "x.obj: expected " + std::to_string(face.num_vertices()) + " vertices (as n.obj), found " +
                         std::to_string(face.num_vertices() - 5));
  Mesh flipped = face;
  std::swap(flipped.triangles(7, 0), flipped.triangles(7, 1));
  EXPECT_INPUT_ERROR(CheckSameTopology(flipped, "x.obj", face, "n.obj"), "triangle 7");
}

TEST(ReadExpressions, AFileThatDoesNotParseNamesItsLine) {
  const std::string dir = testing::MakeTempDir("expressions");
  const std::string path = dir + "/bad.obj";
  std::ofstream(path) << "v 0 0 0\nv 1 0 0\nv 0 x 0\nf 1 2 3\n";
  EXPECT_INPUT_ERROR(ReadExpressions({path}, testing::SmallFaceTemplate(), "n.obj"), "bad.obj:3");
  fs::remove_all(dir);
}

// The synthetic face has eye and mouth openings; the transfer onto itself is exact, onto a
// turned, scaled copy it is that copy's similarity of the expression.
TEST(TransferExpressions, OnAFaceWithOpeningsExactOntoItselfAndItsSimilarities) {
  const Mesh& face = testing::SmallFaceTemplate();
  int components = 0;
  ConnectedComponents(face.triangles, face.num_vertices(), &components);
  ExpressionSet set;
  set.names = {"smile"};
  set.shapes = {Smile(face.positions)};
  for (const double scale : {1.0, 1e-3, 1e3}) {
    Sim3 frame;
    frame.scale = scale;
    frame.rotation = Eigen::AngleAxisd(0.4, Eigen::Vector3d::UnitY()).toRotationMatrix();
    frame.translation = Eigen::Vector3d(3, 2, 1);
    Mesh target = face;
    target.positions = frame.Apply(face.positions);
    const TransferRun run = TransferExpressions(face, set, target, DeformationTransferOptions());
    EXPECT_EQ(run.components, components);
    const Points expected = frame.Apply(set.shapes[0]);
    EXPECT_LT((run.shapes[0] - expected).rowwise().norm().maxCoeff(), kExact * Diagonal(expected))
        << "scale " << scale;
  }
}

}  // namespace
}  // namespace facefit
