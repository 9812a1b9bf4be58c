#include "facefit/mesh/decimate.h"

#include <gtest/gtest.h>

#include <set>

#include "facefit/mesh/normals.h"
#include "support/test_data.h"

namespace facefit {
namespace {

// A lat-long sphere of 2 * 300 * 300 = 180k triangles, colour ramping with height.
Mesh FineSphere(double radius) {
  Mesh sphere = testing::MakeSphere(300, 300, radius);
  sphere.colors = Points::Zero(sphere.num_vertices(), 3);
  for (int v = 0; v < sphere.num_vertices(); ++v) {
    sphere.colors(v, 0) = 0.5 + 0.5 * sphere.positions(v, 1) / radius;
  }
  return sphere;
}

TEST(DecimateForDisplay, MeetsTheBudgetCloselyAndKeepsTheSurface) {
  const Mesh sphere = FineSphere(1.0);
  ASSERT_GT(sphere.num_triangles(), 150000);
  const int budget = 20000;
  const Decimation decimation = DecimateForDisplay(sphere, budget);
  const Mesh& out = decimation.mesh;
  out.CheckConsistent();
  EXPECT_LE(out.num_triangles(), budget);
  // The passes stop within 10 % of the budget, or at their best after eight.
  EXPECT_GE(out.num_triangles(), budget / 2);
  // A cluster's mean lies within a cell diagonal of its members, so within that of the sphere;
  // cells are much smaller than the radius.
  const double diagonal = std::sqrt(3.0) * decimation.cell_size;
  EXPECT_LT(decimation.cell_size, 0.1);
  for (int v = 0; v < out.num_vertices(); ++v) {
    EXPECT_NEAR(out.positions.row(v).norm(), 1.0, diagonal);
  }
  // The surface area survives within a few per cent (mean positions sit slightly inside).
  const double area = FaceAreas(out.positions, out.triangles).sum();
  EXPECT_NEAR(area / (4.0 * M_PI), 1.0, 0.05);
  // Triangles keep the input's winding: normals still point out of the sphere.
  const Points normals = FaceNormals(out.positions, out.triangles);
  int outward = 0;
  for (int f = 0; f < out.num_triangles(); ++f) {
    const Eigen::RowVector3d centre =
        (out.positions.row(out.triangles(f, 0)) + out.positions.row(out.triangles(f, 1)) +
         out.positions.row(out.triangles(f, 2))) /
        3.0;
    outward += normals.row(f).dot(centre) > 0.0;
  }
  EXPECT_GT(outward, 0.99 * out.num_triangles());
  // No triangle twice.
  std::set<std::array<int, 3>> unique;
  for (int f = 0; f < out.num_triangles(); ++f) {
    std::array<int, 3> t = {out.triangles(f, 0), out.triangles(f, 1), out.triangles(f, 2)};
    std::sort(t.begin(), t.end());
    EXPECT_TRUE(unique.insert(t).second);
  }
}

TEST(DecimateForDisplay, ClustersAreTheMeansOfTheirMembersAndCarryColours) {
  const Mesh sphere = FineSphere(1.0);
  const Decimation decimation = DecimateForDisplay(sphere, 10000);
  ASSERT_EQ(decimation.vertex_of.size(), static_cast<size_t>(sphere.num_vertices()));
  Points sum = Points::Zero(decimation.mesh.num_vertices(), 3);
  Eigen::VectorXd count = Eigen::VectorXd::Zero(decimation.mesh.num_vertices());
  for (int v = 0; v < sphere.num_vertices(); ++v) {
    const int c = decimation.vertex_of[v];
    ASSERT_GE(c, 0);  // Every vertex of a closed sphere is used.
    ASSERT_LT(c, decimation.mesh.num_vertices());
    sum.row(c) += sphere.positions.row(v);
    count(c) += 1;
  }
  for (int c = 0; c < sum.rows(); ++c) {
    ASSERT_GT(count(c), 0);
    EXPECT_LT((sum.row(c) / count(c) - decimation.mesh.positions.row(c)).norm(), 1e-12);
  }
  ASSERT_TRUE(decimation.mesh.has_colors());
  // The colour ramp follows the cluster's height.
  for (int c = 0; c < decimation.mesh.num_vertices(); ++c) {
    EXPECT_NEAR(decimation.mesh.colors(c, 0), 0.5 + 0.5 * decimation.mesh.positions(c, 1), 1e-9);
  }
  // Per-vertex data follows the same clusters.
  const Points moved = MeanOverClusters(decimation, Points(sphere.positions.array() + 2.0));
  EXPECT_LT((moved.array() - 2.0 - decimation.mesh.positions.array()).abs().maxCoeff(), 1e-12);
}

TEST(DecimateForDisplay, WithinBudgetUnchangedAndInvariantToScale) {
  const Mesh small = testing::MakeSphere(20, 20, 1.0);
  const Decimation same = DecimateForDisplay(small, small.num_triangles());
  EXPECT_EQ(same.mesh.positions, small.positions);
  EXPECT_EQ(same.mesh.triangles, small.triangles);
  EXPECT_EQ(same.vertex_of[small.num_vertices() - 1], small.num_vertices() - 1);
  // The grid scales with the mesh: the same clusters at 1e-3 and 1e3.
  const int reference = DecimateForDisplay(FineSphere(1.0), 20000).mesh.num_triangles();
  for (double scale : {1e-3, 1e3}) {
    const Decimation scaled = DecimateForDisplay(FineSphere(scale), 20000);
    EXPECT_NEAR(scaled.mesh.num_triangles(), reference, 0.01 * reference) << scale;
  }
}

}  // namespace
}  // namespace facefit
