#include "facefit/mesh/topology.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <queue>
#include <set>

#include "support/test_data.h"

namespace facefit {
namespace {

// Appends `b` to `a` as a second, disjoint piece.
Mesh Concatenate(const Mesh& a, const Mesh& b) {
  Mesh out;
  out.positions.resize(a.num_vertices() + b.num_vertices(), 3);
  out.positions << a.positions, b.positions;
  out.triangles.resize(a.num_triangles() + b.num_triangles(), 3);
  out.triangles << a.triangles, (b.triangles.array() + a.num_vertices()).matrix();
  return out;
}

// Grid with the triangles of the cells [i0, i1) x [j0, j1) removed: a hole in the middle.
Mesh GridWithHole(int nx, int ny, int i0, int i1, int j0, int j1) {
  const Mesh grid = testing::MakeGrid(nx, ny, nx, ny);
  Mesh out = grid;
  std::vector<int> keep;
  for (int f = 0; f < grid.num_triangles(); ++f) {
    const int cell = f / 2, i = cell % nx, j = cell / nx;
    if (i >= i0 && i < i1 && j >= j0 && j < j1) continue;
    keep.push_back(f);
  }
  out.triangles.resize(static_cast<int>(keep.size()), 3);
  for (size_t f = 0; f < keep.size(); ++f) out.triangles.row(f) = grid.triangles.row(keep[f]);
  return out;
}

bool SharesBoundaryEdge(const Triangles& triangles, int a, int b) {
  const Triangles counts = EdgeFaceCounts(triangles);
  for (int f = 0; f < triangles.rows(); ++f) {
    for (int k = 0; k < 3; ++k) {
      const int i = triangles(f, (k + 1) % 3), j = triangles(f, (k + 2) % 3);
      if (counts(f, k) == 1 && ((i == a && j == b) || (i == b && j == a))) return true;
    }
  }
  return false;
}

// Signed area of a loop projected onto z = 0.
double SignedArea(const Points& positions, const std::vector<int>& loop) {
  double area = 0.0;
  for (size_t i = 0; i < loop.size(); ++i) {
    const int a = loop[i], b = loop[(i + 1) % loop.size()];
    area += positions(a, 0) * positions(b, 1) - positions(b, 0) * positions(a, 1);
  }
  return 0.5 * area;
}

TEST(UniqueEdges, GridHasEveryEdgeOnceSorted) {
  const int nx = 4, ny = 3;
  const Mesh grid = testing::MakeGrid(nx, ny, 1.0, 1.0);
  const Edges edges = UniqueEdges(grid.triangles);
  EXPECT_EQ(edges.rows(), nx * (ny + 1) + (nx + 1) * ny + nx * ny);
  for (int e = 0; e < edges.rows(); ++e) {
    EXPECT_LT(edges(e, 0), edges(e, 1));
    if (e > 0) {
      EXPECT_TRUE(edges(e - 1, 0) < edges(e, 0) ||
                  (edges(e - 1, 0) == edges(e, 0) && edges(e - 1, 1) < edges(e, 1)));
    }
  }
}

TEST(EdgeFaceCounts, BoundaryInteriorAndNonManifoldEdges) {
  const int nx = 3, ny = 2;
  Mesh grid = testing::MakeGrid(nx, ny, 1.0, 1.0);
  const Triangles counts = EdgeFaceCounts(grid.triangles);
  EXPECT_EQ((counts.array() == 1).count(), 2 * (nx + ny));
  EXPECT_EQ((counts.array() == 2).count(), 3 * grid.num_triangles() - 2 * (nx + ny));
  EXPECT_EQ(CountNonManifoldEdges(grid.triangles), 0);

  // A fin on the interior diagonal (0, 5) of the first cell makes it non-manifold.
  grid.positions.conservativeResize(grid.num_vertices() + 1, 3);
  grid.positions.bottomRows(1) << 0.5, 0.5, 1.0;
  grid.triangles.conservativeResize(grid.num_triangles() + 1, 3);
  grid.triangles.bottomRows(1) << 0, 5, grid.num_vertices() - 1;
  EXPECT_EQ(CountNonManifoldEdges(grid.triangles), 1);
  EXPECT_EQ(EdgeFaceCounts(grid.triangles).row(grid.num_triangles() - 1)(2), 3);
}

TEST(BoundaryLoops, GridHasOneOrderedCounterClockwiseLoop) {
  const int nx = 5, ny = 4;
  const Mesh grid = testing::MakeGrid(nx, ny, 1.0, 1.0);
  const auto loops = BoundaryLoops(grid.triangles, grid.num_vertices());
  ASSERT_EQ(loops.size(), 1u);
  ASSERT_EQ(static_cast<int>(loops[0].size()), 2 * (nx + ny));
  for (size_t i = 0; i < loops[0].size(); ++i) {
    EXPECT_TRUE(SharesBoundaryEdge(grid.triangles, loops[0][i], loops[0][(i + 1) % loops[0].size()]));
  }
  // Follows the triangles' orientation: counter-clockwise seen from +z.
  EXPECT_NEAR(SignedArea(grid.positions, loops[0]), 1.0, 1e-12);
  EXPECT_EQ(std::set<int>(loops[0].begin(), loops[0].end()).size(), loops[0].size());
}

TEST(BoundaryLoops, HoleGivesSecondShorterLoopTurningTheOtherWay) {
  const Mesh mesh = GridWithHole(8, 8, 3, 5, 3, 6);  // A 2 x 3 cell hole.
  const auto loops = BoundaryLoops(mesh.triangles, mesh.num_vertices());
  ASSERT_EQ(loops.size(), 2u);
  EXPECT_EQ(loops[0].size(), 32u);
  EXPECT_EQ(loops[1].size(), 10u);
  EXPECT_NEAR(SignedArea(mesh.positions, loops[0]), 64.0, 1e-9);
  EXPECT_NEAR(SignedArea(mesh.positions, loops[1]), -6.0, 1e-9);
}

TEST(BoundaryLoops, ClosedSurfaceHasNone) {
  const Mesh sphere = testing::MakeSphere(8, 12, 1.0);
  EXPECT_TRUE(BoundaryLoops(sphere.triangles, sphere.num_vertices()).empty());
  const std::vector<bool> flags = BoundaryVertexFlags(sphere.triangles, sphere.num_vertices());
  EXPECT_EQ(std::count(flags.begin(), flags.end(), true), 0);
}

TEST(BoundaryLoops, BowtieVertexIsVisitedOncePerLoop) {
  // Two triangles touching only at vertex 0.
  Triangles triangles(2, 3);
  triangles << 0, 1, 2, 0, 3, 4;
  const auto loops = BoundaryLoops(triangles, 5);
  ASSERT_EQ(loops.size(), 2u);
  for (const auto& loop : loops) {
    EXPECT_EQ(loop.size(), 3u);
    EXPECT_EQ(std::count(loop.begin(), loop.end(), 0), 1);
  }
}

TEST(BoundaryVertexFlags, GridOuterRing) {
  const int nx = 5, ny = 3;
  const Mesh grid = testing::MakeGrid(nx, ny, 1.0, 1.0);
  const std::vector<bool> flags = BoundaryVertexFlags(grid.triangles, grid.num_vertices());
  for (int j = 0; j <= ny; ++j) {
    for (int i = 0; i <= nx; ++i) {
      EXPECT_EQ(flags[j * (nx + 1) + i], i == 0 || j == 0 || i == nx || j == ny);
    }
  }
}

TEST(OneRings, SortedSymmetricAndSixForGridInterior) {
  const Mesh grid = testing::MakeGrid(4, 4, 1.0, 1.0);
  const auto rings = OneRings(grid.triangles, grid.num_vertices());
  EXPECT_EQ(rings[6].size(), 6u);  // Interior vertex (1, 1).
  EXPECT_EQ(rings[6], (std::vector<int>{0, 1, 5, 7, 11, 12}));
  for (int v = 0; v < grid.num_vertices(); ++v) {
    EXPECT_TRUE(std::is_sorted(rings[v].begin(), rings[v].end()));
    for (int u : rings[v]) {
      EXPECT_NE(u, v);
      EXPECT_TRUE(std::binary_search(rings[u].begin(), rings[u].end(), v));
    }
  }
}

TEST(TwoRings, MatchesBreadthFirstSearchToDepthTwo) {
  const Mesh sphere = testing::MakeSphere(7, 9, 1.0);
  const auto one = OneRings(sphere.triangles, sphere.num_vertices());
  const auto two = TwoRings(one);
  for (int v = 0; v < sphere.num_vertices(); ++v) {
    std::vector<int> depth(sphere.num_vertices(), -1);
    std::queue<int> queue;
    depth[v] = 0;
    queue.push(v);
    while (!queue.empty()) {
      const int u = queue.front();
      queue.pop();
      if (depth[u] == 2) continue;
      for (int w : one[u]) {
        if (depth[w] < 0) {
          depth[w] = depth[u] + 1;
          queue.push(w);
        }
      }
    }
    std::vector<int> expected;
    for (int u = 0; u < sphere.num_vertices(); ++u) {
      if (depth[u] == 1 || depth[u] == 2) expected.push_back(u);
    }
    EXPECT_EQ(two[v], expected) << "vertex " << v;
  }
}

TEST(ConnectedComponents, TwoPiecesAndAnUnreferencedVertex) {
  Mesh mesh = Concatenate(testing::MakeGrid(2, 2, 1.0, 1.0), testing::MakeSphere(4, 5, 1.0));
  mesh.positions.conservativeResize(mesh.num_vertices() + 1, 3);
  mesh.positions.bottomRows(1).setZero();
  int count = 0;
  const Eigen::VectorXi labels = ConnectedComponents(mesh.triangles, mesh.num_vertices(), &count);
  EXPECT_EQ(count, 3);
  EXPECT_TRUE((labels.head(9).array() == 0).all());
  EXPECT_TRUE((labels.segment(9, mesh.num_vertices() - 10).array() == 1).all());
  EXPECT_EQ(labels(mesh.num_vertices() - 1), 2);
}

TEST(DegenerateTriangles, RepeatedIndexCollinearAndPointButNotSkinny) {
  Points positions(6, 3);
  positions << 0, 0, 0,  //
      1, 0, 0,           //
      2, 0, 0,           // Collinear with 0 and 1.
      0, 1e-4, 0,        // Skinny but a real triangle with 0 and 1.
      5, 5, 5,           //
      5, 5, 5;           // Coincides with 4.
  Triangles triangles(5, 3);
  triangles << 0, 1, 3,  // Skinny: kept.
      0, 1, 2,           // Collinear.
      0, 0, 1,           // Repeated index.
      4, 5, 4,           // Repeated index.
      4, 5, 0;           // Two coincident corners: zero area.
  for (double scale : {1e-3, 1.0, 1e3}) {
    EXPECT_EQ(DegenerateTriangles(scale * positions, triangles), (std::vector<int>{1, 2, 3, 4}))
        << "scale " << scale;
  }
}

TEST(UnreferencedVertices, ListsOnlyUnusedOnes) {
  Triangles triangles(1, 3);
  triangles << 1, 3, 4;
  EXPECT_EQ(UnreferencedVertices(triangles, 6), (std::vector<int>{0, 2, 5}));
}

TEST(RemoveDegenerateAndUnreferenced, KeepsOrderMapsAndAttributes) {
  Mesh mesh = testing::MakeGrid(2, 1, 2.0, 1.0);  // Vertices 0..5, triangles 0..3.
  // Insert an unreferenced vertex at index 2 (shifting the old 2..5 to 3..6) and add a
  // degenerate triangle that is the only user of a new last vertex.
  Mesh input;
  input.positions.resize(8, 3);
  input.positions << mesh.positions.topRows(2), Eigen::RowVector3d(9, 9, 9),
      mesh.positions.bottomRows(4), Eigen::RowVector3d(3, 0, 0);
  input.colors = Points::Random(8, 3);
  input.triangles.resize(5, 3);
  for (int f = 0; f < 4; ++f) {
    for (int k = 0; k < 3; ++k) {
      const int v = mesh.triangles(f, k);
      input.triangles(f, k) = v >= 2 ? v + 1 : v;
    }
  }
  input.triangles.row(4) << 0, 1, 7;  // (0,0), (1,0), (3,0): collinear.
  const CleanedMesh cleaned = RemoveDegenerateAndUnreferenced(input);
  EXPECT_EQ(cleaned.kept_triangles, (std::vector<int>{0, 1, 2, 3}));
  EXPECT_EQ(cleaned.old_from_new, (std::vector<int>{0, 1, 3, 4, 5, 6}));
  EXPECT_EQ(cleaned.new_from_old, (std::vector<int>{0, 1, -1, 2, 3, 4, 5, -1}));
  EXPECT_EQ(cleaned.mesh.positions, mesh.positions);
  EXPECT_EQ(cleaned.mesh.triangles, mesh.triangles);
  ASSERT_EQ(cleaned.mesh.colors.rows(), 6);
  for (int v = 0; v < 6; ++v) {
    EXPECT_EQ(cleaned.mesh.colors.row(v), input.colors.row(cleaned.old_from_new[v]));
  }
}

}  // namespace
}  // namespace facefit
