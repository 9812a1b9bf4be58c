#include "facefit/geometry/massmatrix.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <random>

#include "facefit/mesh/normals.h"
#include "support/test_data.h"

namespace facefit {
namespace {

constexpr double kTolerance = 1e-12;  // Relative to the total area: sums of O(#F) roundings.

Mesh PerturbedGrid(int n, double jitter, unsigned seed) {
  Mesh grid = testing::MakeGrid(n, n, n, n);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> offset(-jitter, jitter);
  for (int j = 1; j < n; ++j) {
    for (int i = 1; i < n; ++i) {
      grid.positions(j * (n + 1) + i, 0) += offset(rng);
      grid.positions(j * (n + 1) + i, 1) += offset(rng);
      grid.positions(j * (n + 1) + i, 2) += offset(rng);
    }
  }
  return grid;
}

int CountObtuse(const Mesh& mesh) {
  int obtuse = 0;
  for (int f = 0; f < mesh.num_triangles(); ++f) {
    for (int k = 0; k < 3; ++k) {
      const Eigen::Vector3d p = mesh.positions.row(mesh.triangles(f, k));
      const Eigen::Vector3d a = mesh.positions.row(mesh.triangles(f, (k + 1) % 3));
      const Eigen::Vector3d b = mesh.positions.row(mesh.triangles(f, (k + 2) % 3));
      obtuse += (a - p).dot(b - p) < 0.0;
    }
  }
  return obtuse;
}

// Area of the circumcentric Voronoi cell of corner k of an acute triangle, computed as the two
// triangles (corner, edge midpoint, circumcentre).
double VoronoiCellArea(const Eigen::Vector3d p[3], int k) {
  const Eigen::Vector3d a = p[(k + 1) % 3] - p[k], b = p[(k + 2) % 3] - p[k];
  const Eigen::Vector3d n = a.cross(b);
  const Eigen::Vector3d circumcentre =
      p[k] + (b.squaredNorm() * n.cross(a) + a.squaredNorm() * b.cross(n)) / (2 * n.squaredNorm());
  const Eigen::Vector3d mid_a = p[k] + 0.5 * a, mid_b = p[k] + 0.5 * b;
  return 0.5 * (mid_a - p[k]).cross(circumcentre - p[k]).norm() +
         0.5 * (circumcentre - p[k]).cross(mid_b - p[k]).norm();
}

TEST(MassMatrix, DiagonalSumsToTotalAreaAndIsPositive) {
  const Mesh mesh = PerturbedGrid(10, 0.45, 5);
  ASSERT_GT(CountObtuse(mesh), 10) << "the test mesh should have obtuse triangles";
  const double total = FaceAreas(mesh.positions, mesh.triangles).sum();
  for (MassType type : {MassType::kBarycentric, MassType::kVoronoi}) {
    const Eigen::SparseMatrix<double> m = MassMatrix(mesh.positions, mesh.triangles, type);
    EXPECT_EQ(m.nonZeros(), mesh.num_vertices());
    const Eigen::VectorXd diagonal = m.diagonal();
    EXPECT_NEAR(diagonal.sum(), total, kTolerance * total);
    EXPECT_GT(diagonal.minCoeff(), 0.0);
  }
}

TEST(MassMatrix, RegularGridVoronoiCellsAreUnitSquares) {
  const int n = 5;
  const Mesh grid = testing::MakeGrid(n, n, n, n);
  const Eigen::VectorXd m = MassMatrix(grid.positions, grid.triangles, MassType::kVoronoi).diagonal();
  for (int j = 1; j < n; ++j) {
    for (int i = 1; i < n; ++i) EXPECT_NEAR(m(j * (n + 1) + i), 1.0, kTolerance);
  }
  EXPECT_NEAR(m(1), 0.5, kTolerance);  // Edge vertex: half a cell.
}

TEST(MassMatrix, AcuteTriangleMatchesCircumcentricCells) {
  Eigen::Vector3d p[3] = {{0, 0, 0}, {1.0, 0.1, 0.2}, {0.4, 0.9, -0.1}};
  Points positions(3, 3);
  for (int k = 0; k < 3; ++k) positions.row(k) = p[k];
  Triangles triangles(1, 3);
  triangles << 0, 1, 2;
  Mesh mesh;
  mesh.positions = positions;
  mesh.triangles = triangles;
  ASSERT_EQ(CountObtuse(mesh), 0);
  const Eigen::VectorXd m = MassMatrix(positions, triangles, MassType::kVoronoi).diagonal();
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(m(k), VoronoiCellArea(p, k), kTolerance);
  const Eigen::VectorXd bary = MassMatrix(positions, triangles, MassType::kBarycentric).diagonal();
  const double area = FaceAreas(positions, triangles)(0);
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(bary(k), area / 3.0, kTolerance);
}

TEST(MassMatrix, ObtuseTriangleGetsHalfAtTheObtuseCorner) {
  Points positions(3, 3);
  positions << 0, 0, 0, 4, 0, 0, 2, 0.5, 0;  // Obtuse at vertex 2, area 1.
  Triangles triangles(1, 3);
  triangles << 0, 1, 2;
  const Eigen::VectorXd m = MassMatrix(positions, triangles, MassType::kVoronoi).diagonal();
  EXPECT_NEAR(m(0), 0.25, kTolerance);
  EXPECT_NEAR(m(1), 0.25, kTolerance);
  EXPECT_NEAR(m(2), 0.5, kTolerance);
}

TEST(MassMatrix, ScalesWithTheSquareOfTheMeshScale) {
  const Mesh mesh = PerturbedGrid(6, 0.4, 9);
  for (MassType type : {MassType::kBarycentric, MassType::kVoronoi}) {
    const Eigen::VectorXd m = MassMatrix(mesh.positions, mesh.triangles, type).diagonal();
    for (double s : {1e-3, 1e3}) {
      const Points scaled = s * mesh.positions;
      const Eigen::VectorXd ms = MassMatrix(scaled, mesh.triangles, type).diagonal();
      EXPECT_LT((ms / (s * s) - m).cwiseAbs().maxCoeff(), 1e-12 * m.maxCoeff()) << "s = " << s;
    }
  }
}

TEST(MassMatrix, DegenerateAndUnreferencedGiveFiniteNonNegativeMass) {
  Points positions(7, 3);
  positions << 0, 0, 0, 1, 0, 0, 0.5, 0, 0, 0.5, 1e-12, 0, 3, 3, 3, 3, 3, 3, 9, 9, 9;
  Triangles triangles(4, 3);
  triangles << 0, 1, 2, 0, 3, 1, 4, 5, 0, 4, 4, 5;
  for (MassType type : {MassType::kBarycentric, MassType::kVoronoi}) {
    const Eigen::VectorXd m = MassMatrix(positions, triangles, type).diagonal();
    EXPECT_TRUE(m.allFinite());
    EXPECT_GE(m.minCoeff(), 0.0);
    EXPECT_EQ(m(6), 0.0);  // Unreferenced.
    EXPECT_NEAR(m.sum(), FaceAreas(positions, triangles).sum(), 1e-20);
  }
}

}  // namespace
}  // namespace facefit
