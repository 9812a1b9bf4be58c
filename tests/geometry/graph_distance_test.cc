#include "facefit/geometry/graph_distance.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "support/test_data.h"

namespace facefit {
namespace {

// On a unit grid the edge-path distance from a corner is the Manhattan distance where the
// diagonals do not help, and never less than the straight line; it scales with the mesh.
TEST(EdgePathDistances, GridDistancesFromACorner) {
  const Mesh grid = testing::MakeGrid(4, 3, 4.0, 3.0);  // 5 x 4 vertices, unit cells.
  for (const double scale : {1e-3, 1.0, 1e3}) {
    const std::vector<double> distance =
        EdgePathDistances(grid.positions * scale, grid.triangles, {0});
    ASSERT_EQ(distance.size(), 20u);
    EXPECT_EQ(distance[0], 0.0);
    EXPECT_NEAR(distance[1], 1.0 * scale, 1e-12 * scale);  // One edge along x.
    for (int i = 0; i < 20; ++i) {
      const double straight = (grid.positions.row(i) - grid.positions.row(0)).norm() * scale;
      const double manhattan = (grid.positions.row(i) - grid.positions.row(0)).cwiseAbs().sum() * scale;
      EXPECT_GE(distance[i], straight * (1.0 - 1e-12));
      EXPECT_LE(distance[i], manhattan * (1.0 + 1e-12));
    }
  }
}

TEST(EdgePathDistances, UnreachedVerticesAndNoSources) {
  Mesh two = testing::MakeGrid(1, 1, 1.0, 1.0);
  two.positions.conservativeResize(5, 3);
  two.positions.row(4) << 9, 9, 9;  // Unreferenced: no edge reaches it.
  const std::vector<double> distance = EdgePathDistances(two.positions, two.triangles, {0});
  EXPECT_TRUE(std::isinf(distance[4]));
  for (const double d : EdgePathDistances(two.positions, two.triangles, {})) {
    EXPECT_TRUE(std::isinf(d));
  }
}

}  // namespace
}  // namespace facefit
