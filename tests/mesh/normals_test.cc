#include "facefit/mesh/normals.h"

#include <gtest/gtest.h>

#include <cmath>

#include "support/test_data.h"

namespace facefit {
namespace {

constexpr double kTolerance = 1e-12;  // Few-operation double arithmetic on unit-sized values.

TEST(FaceAreas, GridSumsToRectangleAndScalesQuadratically) {
  const Mesh grid = testing::MakeGrid(6, 4, 3.0, 2.0);
  EXPECT_NEAR(FaceAreas(grid.positions, grid.triangles).sum(), 6.0, kTolerance);
  for (double s : {1e-3, 1e3}) {
    const Points scaled = s * grid.positions;
    EXPECT_NEAR(FaceAreas(scaled, grid.triangles).sum() / (s * s), 6.0, 1e-9);
  }
}

TEST(FaceNormals, RightHandRuleAndZeroForDegenerate) {
  Mesh grid = testing::MakeGrid(2, 2, 1.0, 1.0);
  const Points normals = FaceNormals(grid.positions, grid.triangles);
  for (int f = 0; f < normals.rows(); ++f) {
    EXPECT_NEAR((normals.row(f) - Eigen::RowVector3d(0, 0, 1)).norm(), 0.0, kTolerance);
  }
  Triangles degenerate(1, 3);
  degenerate << 0, 1, 2;  // Three collinear grid vertices.
  EXPECT_EQ(FaceNormals(grid.positions, degenerate).row(0), Eigen::RowVector3d::Zero());
}

TEST(VertexNormals, AreaWeighted) {
  Points positions(5, 3);
  positions << 0, 0, 0,  // Shared vertex.
      1, 0, 0, 0, 1, 0,  // Triangle with normal +z, area 0.5.
      0, 0, 0.2,         // With (0, 1, 0): normal +x, area 0.1.
      7, 7, 7;           // Unreferenced.
  Triangles triangles(2, 3);
  triangles << 0, 1, 2, 0, 2, 3;
  const Points normals = VertexNormals(positions, triangles);
  const Eigen::RowVector3d expected = Eigen::RowVector3d(0.1, 0, 0.5).normalized();
  EXPECT_NEAR((normals.row(0) - expected).norm(), 0.0, kTolerance);
  EXPECT_NEAR((normals.row(1) - Eigen::RowVector3d(0, 0, 1)).norm(), 0.0, kTolerance);
  EXPECT_EQ(normals.row(4), Eigen::RowVector3d::Zero());
}

TEST(VertexNormals, SphereNormalsAreRadial) {
  const Mesh sphere = testing::MakeSphere(24, 32, 2.0);
  const Points normals = VertexNormals(sphere.positions, sphere.triangles);
  for (int v = 0; v < sphere.num_vertices(); ++v) {
    EXPECT_NEAR(normals.row(v).norm(), 1.0, kTolerance);
    EXPECT_GT(normals.row(v).dot(sphere.positions.row(v).normalized()), 0.999);
  }
}

TEST(MeanFacing, OneSidedSurfaceFacesItsNormalAndAClosedOneNowhere) {
  const Mesh grid = testing::MakeGrid(6, 4, 3.0, 2.0);
  EXPECT_NEAR((MeanFacing(grid.positions, grid.triangles) - Eigen::Vector3d::UnitZ()).norm(), 0.0,
              kTolerance);
  // A closed surface's area vectors sum to zero, at any scale.
  const Mesh sphere = testing::MakeSphere(24, 32, 2.0);
  for (double s : {1e-3, 1.0, 1e3}) {
    EXPECT_LT(MeanFacing(s * sphere.positions, sphere.triangles).norm(), 1e-9);
  }
  // Half a sphere (z > 0) faces +z by the mean of cos over the hemisphere's area: 1/2.
  Triangles upper(0, 3);
  for (int f = 0; f < sphere.triangles.rows(); ++f) {
    double z = 0.0;
    for (int k = 0; k < 3; ++k) z += sphere.positions(sphere.triangles(f, k), 2);
    if (z > 0.0) {
      upper.conservativeResize(upper.rows() + 1, 3);
      upper.row(upper.rows() - 1) = sphere.triangles.row(f);
    }
  }
  const Eigen::Vector3d half = MeanFacing(sphere.positions, upper);
  EXPECT_NEAR(half.z(), 0.5, 0.02);  // The tessellation's flat facets and ragged equator.
  EXPECT_NEAR(half.head<2>().norm(), 0.0, 1e-9);
  EXPECT_EQ(MeanFacing(grid.positions, Triangles(0, 3)), Eigen::Vector3d::Zero());
}

TEST(MeanEdgeLength, UnitGridAndEmpty) {
  const Mesh grid = testing::MakeGrid(3, 3, 3.0, 3.0);
  EXPECT_NEAR(MeanEdgeLength(grid.positions, grid.triangles), (2.0 + std::sqrt(2.0)) / 3.0,
              kTolerance);
  EXPECT_EQ(MeanEdgeLength(grid.positions, Triangles(0, 3)), 0.0);
}

}  // namespace
}  // namespace facefit
