#include "facefit/geometry/closest_point.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include "facefit/geometry/point_triangle.h"
#include "facefit/mesh/normals.h"
#include "facefit/util/errors.h"
#include "support/test_data.h"

namespace facefit {
namespace {

// The index and the brute force run the same projection on the same triangle, so a different
// triangle is acceptable only at a tie in distance, to a few ulps.
constexpr double kTieTolerance = 1e-12;

struct BruteForceResult {
  int triangle = -1;
  double distance = std::numeric_limits<double>::infinity();
};

BruteForceResult BruteForce(const Mesh& mesh, const Eigen::Vector3d& q) {
  BruteForceResult best;
  double best_squared = std::numeric_limits<double>::infinity();
  for (int f = 0; f < mesh.num_triangles(); ++f) {
    Eigen::Vector3d point, bary;
    const double squared = ClosestPointOnTriangle(
        q, mesh.positions.row(mesh.triangles(f, 0)), mesh.positions.row(mesh.triangles(f, 1)),
        mesh.positions.row(mesh.triangles(f, 2)), &point, &bary);
    if (squared < best_squared) {
      best_squared = squared;
      best.triangle = f;
    }
  }
  best.distance = std::sqrt(best_squared);
  return best;
}

// A wavy, noisy range-scan-like grid over [0, 1]^2 with very unequal triangles: most cells are
// two ordinary triangles, some are fans of skinny slivers along the diagonal, a few cells hold
// clusters of tiny triangles, and a handful of huge triangles (spanning the whole grid, some
// skinny) cut through and around it.
Mesh UnequalScanMesh(unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  const int n = 30;
  std::vector<Eigen::Vector3d> positions;
  std::vector<Eigen::Vector3i> triangles;
  auto height = [&](double x, double y) { return 0.1 * std::sin(6 * x) * std::cos(5 * y); };
  for (int j = 0; j <= n; ++j) {
    for (int i = 0; i <= n; ++i) {
      const double x = double(i) / n, y = double(j) / n;
      positions.emplace_back(x, y, height(x, y) + 0.002 * (uniform(rng) - 0.5));
    }
  }
  auto add = [&](const Eigen::Vector3d& p) {
    positions.push_back(p);
    return static_cast<int>(positions.size()) - 1;
  };
  for (int j = 0; j < n; ++j) {
    for (int i = 0; i < n; ++i) {
      const int a = j * (n + 1) + i, b = a + 1, c = a + n + 1, d = c + 1;
      if ((i * 7 + j * 3) % 11 == 0) {
        // Fan of slivers: points along the diagonal a-d, each joined to b and to c.
        std::vector<int> chain = {a};
        const int slivers = 12;
        for (int s = 1; s < slivers; ++s) {
          const double t = double(s) / slivers;
          chain.push_back(add((1 - t) * positions[a] + t * positions[d]));
        }
        chain.push_back(d);
        for (size_t s = 0; s + 1 < chain.size(); ++s) {
          triangles.emplace_back(b, chain[s + 1], chain[s]);
          triangles.emplace_back(c, chain[s], chain[s + 1]);
        }
      } else {
        triangles.emplace_back(a, b, d);
        triangles.emplace_back(a, d, c);
      }
    }
  }
  // Tiny triangles (1e-4 of a cell) scattered just above the surface, like scanner debris.
  for (int t = 0; t < 300; ++t) {
    const double x = uniform(rng), y = uniform(rng);
    const Eigen::Vector3d p(x, y, height(x, y) + 0.01 * uniform(rng));
    const double s = 3e-6;
    const int p0 = add(p), p1 = add(p + Eigen::Vector3d(s, 0, 0)), p2 = add(p + Eigen::Vector3d(0, s, s));
    triangles.emplace_back(p0, p1, p2);
  }
  // Huge triangles: a big tilted one through the middle, a long sliver, one far below.
  auto big = [&](Eigen::Vector3d p0, Eigen::Vector3d p1, Eigen::Vector3d p2) {
    const int i0 = add(p0), i1 = add(p1), i2 = add(p2);
    triangles.emplace_back(i0, i1, i2);
  };
  big({-1, -1, 0.05}, {2, -0.5, 0.2}, {0.5, 2.5, -0.1});
  big({-0.5, 0.5, 0.3}, {1.5, 0.52, 0.31}, {1.5, 0.5, 0.3});
  big({-3, -3, -1}, {4, -3, -1.2}, {0, 4, -0.8});
  big({0.2, 0.2, 0.5}, {0.8, 0.25, 0.5}, {0.5, 0.9, 0.6});
  Mesh mesh;
  mesh.positions.resize(static_cast<int>(positions.size()), 3);
  for (size_t v = 0; v < positions.size(); ++v) mesh.positions.row(v) = positions[v];
  mesh.triangles.resize(static_cast<int>(triangles.size()), 3);
  for (size_t f = 0; f < triangles.size(); ++f) mesh.triangles.row(f) = triangles[f];
  return mesh;
}

// 40% near the surface (a random surface point pushed off along z), 30% anywhere in the
// bounding box, 30% outside it (up to 3 box sizes away).
Points MixedQueries(const Mesh& mesh, int count, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  const Eigen::RowVector3d lo = mesh.positions.colwise().minCoeff();
  const Eigen::RowVector3d hi = mesh.positions.colwise().maxCoeff();
  const Eigen::RowVector3d extent = hi - lo;
  Points queries(count, 3);
  for (int i = 0; i < count; ++i) {
    const double kind = uniform(rng);
    if (kind < 0.4) {
      const int f = std::uniform_int_distribution<int>(0, mesh.num_triangles() - 1)(rng);
      double u = uniform(rng), v = uniform(rng);
      if (u + v > 1) u = 1 - u, v = 1 - v;
      queries.row(i) = (1 - u - v) * mesh.positions.row(mesh.triangles(f, 0)) +
                       u * mesh.positions.row(mesh.triangles(f, 1)) +
                       v * mesh.positions.row(mesh.triangles(f, 2));
      queries(i, 2) += 0.02 * (uniform(rng) - 0.5);
    } else if (kind < 0.7) {
      for (int d = 0; d < 3; ++d) queries(i, d) = lo(d) + extent(d) * uniform(rng);
    } else {
      for (int d = 0; d < 3; ++d) queries(i, d) = lo(d) + extent(d) * (7 * uniform(rng) - 3);
    }
  }
  return queries;
}

// `all`: an index's answers for `queries` on `mesh`.
void ExpectMatchesBruteForce(const Mesh& mesh, const Points& queries,
                             const std::vector<SurfacePoint>& all) {
  ASSERT_EQ(static_cast<int>(all.size()), queries.rows());
  int different_triangle = 0;
  for (int i = 0; i < queries.rows(); ++i) {
    const Eigen::Vector3d q = queries.row(i);
    const SurfacePoint& result = all[i];
    const BruteForceResult expected = BruteForce(mesh, q);
    if (result.triangle != expected.triangle) {
      ++different_triangle;
      ASSERT_NEAR(result.distance, expected.distance, kTieTolerance * expected.distance)
          << "query " << i << " (" << q.transpose() << "): triangle " << result.triangle
          << " vs brute force " << expected.triangle;
    }
    ASSERT_NEAR(result.distance, (q - result.point).norm(), 1e-12 * result.distance + 1e-300);
    const Eigen::Vector3d on_triangle =
        result.barycentric(0) * mesh.positions.row(mesh.triangles(result.triangle, 0)).transpose() +
        result.barycentric(1) * mesh.positions.row(mesh.triangles(result.triangle, 1)).transpose() +
        result.barycentric(2) * mesh.positions.row(mesh.triangles(result.triangle, 2)).transpose();
    ASSERT_LT((on_triangle - result.point).norm(), 1e-12 * (1.0 + q.norm()));
    ASSERT_NEAR(result.normal.norm(), 1.0, 1e-12);
  }
  // Ties are rare (shared edges and vertices); a high count would mean the comparison is vacuous.
  EXPECT_LT(different_triangle, queries.rows() / 5);
}

void ExpectMatchesBruteForce(const Mesh& mesh, const Points& queries) {
  ExpectMatchesBruteForce(mesh, queries, SurfaceIndex(mesh).ClosestAll(queries));
}

TEST(SurfaceIndex, ExactAgainstBruteForceOnUnequalTriangles) {
  const Mesh mesh = UnequalScanMesh(1);
  ASSERT_GT(mesh.num_triangles(), 2000);
  ExpectMatchesBruteForce(mesh, MixedQueries(mesh, 10000, 2));
}

TEST(SurfaceIndex, ExactAtTinyAndHugeScales) {
  const Mesh mesh = UnequalScanMesh(3);
  const Points queries = MixedQueries(mesh, 1500, 4);
  for (double s : {1e-3, 1e3}) {
    Mesh scaled = mesh;
    scaled.positions = (s * mesh.positions).rowwise() + Eigen::RowVector3d(s * 10, -s * 5, s);
    const Points scaled_queries = (s * queries).rowwise() + Eigen::RowVector3d(s * 10, -s * 5, s);
    ExpectMatchesBruteForce(scaled, scaled_queries);
  }
}

TEST(SurfaceIndex, HintsAnywhereLeaveTheAnswerExact) {
  // A hint only bounds the search: far, near, absent or the answer itself, the result is the
  // brute force's.
  const Mesh mesh = UnequalScanMesh(7);
  const Points queries = MixedQueries(mesh, 4000, 8);
  const SurfaceIndex index(mesh);
  std::mt19937 rng(9);
  std::uniform_int_distribution<int> any_triangle(-1, mesh.num_triangles() - 1);
  std::vector<SurfacePoint> from_random_hints, from_answers;
  for (int i = 0; i < queries.rows(); ++i) {
    const Eigen::Vector3d q = queries.row(i).transpose();
    from_random_hints.push_back(index.Closest(q, any_triangle(rng)));
    from_answers.push_back(index.Closest(q, BruteForce(mesh, q).triangle));
  }
  ExpectMatchesBruteForce(mesh, queries, from_random_hints);
  ExpectMatchesBruteForce(mesh, queries, from_answers);
}

TEST(SurfaceIndex, NearbyTrianglesKeepMovingQueriesExact) {
  // Queries near the surface, inside its box and far outside it, moved between calls by steps
  // from a tenth of a grid cell to jumps across the box, most of them near a triangle's size (a
  // list's reach): every call's answers are the brute force's, at any scale, and both ways of
  // answering (the lists, the tree) are taken. Dropping either use of the move from the rule
  // fails it.
  const Mesh unit_mesh = UnequalScanMesh(11);
  const Points start = MixedQueries(unit_mesh, 600, 12);
  for (double s : {1e-3, 1.0, 1e3}) {
    Mesh mesh = unit_mesh;
    mesh.positions = s * unit_mesh.positions;
    const SurfaceIndex index(mesh);
    NearbyTriangles nearby;
    std::mt19937 rng(13);
    std::normal_distribution<double> normal(0.0, 1.0);
    Points queries = s * start;
    for (double step : {0.0, 3e-3, 1e-2, 2e-2, 3e-2, 0.3}) {
      for (int i = 0; i < queries.rows(); ++i) {
        for (int d = 0; d < 3; ++d) queries(i, d) += s * step * normal(rng);
      }
      SCOPED_TRACE("scale " + std::to_string(s) + ", step " + std::to_string(step));
      ExpectMatchesBruteForce(mesh, queries, index.ClosestAll(queries, &nearby));
    }
    EXPECT_GT(nearby.num_listed_answers(), queries.rows());
    EXPECT_GT(nearby.num_searches(), queries.rows());
    EXPECT_EQ(nearby.num_listed_answers() + nearby.num_searches(), 6 * queries.rows());
  }
}

TEST(SurfaceIndex, NearbyTrianglesStartOverForAnotherQueryCountOrIndex) {
  const Mesh mesh = UnequalScanMesh(5), other_mesh = UnequalScanMesh(6);
  const SurfaceIndex index(mesh), other_index(other_mesh);
  NearbyTriangles nearby;
  const Points many = MixedQueries(mesh, 800, 6), few = MixedQueries(mesh, 300, 7);
  ExpectMatchesBruteForce(mesh, many, index.ClosestAll(many, &nearby));
  ExpectMatchesBruteForce(mesh, few, index.ClosestAll(few, &nearby));
  EXPECT_EQ(nearby.num_listed_answers() + nearby.num_searches(), few.rows());
  // The same queries on another surface: the lists name the first one's triangles.
  ExpectMatchesBruteForce(other_mesh, few, other_index.ClosestAll(few, &nearby));
  EXPECT_EQ(nearby.num_searches(), few.rows());
}

TEST(SurfaceIndex, ClosestAllEqualsClosest) {
  const Mesh mesh = UnequalScanMesh(5);
  const Points queries = MixedQueries(mesh, 3000, 6);
  const SurfaceIndex index(mesh);
  const std::vector<SurfacePoint> all = index.ClosestAll(queries);
  for (int i = 0; i < queries.rows(); ++i) {
    const SurfacePoint one = index.Closest(queries.row(i).transpose());
    EXPECT_EQ(one.triangle, all[i].triangle);
    EXPECT_EQ(one.distance, all[i].distance);
  }
}

TEST(SurfaceIndex, NearestVertexMatchesBruteForce) {
  const Mesh mesh = UnequalScanMesh(7);
  const Points queries = MixedQueries(mesh, 2000, 8);
  const SurfaceIndex index(mesh);
  const std::vector<int> all = index.NearestVertexAll(queries);
  for (int i = 0; i < queries.rows(); ++i) {
    double best = std::numeric_limits<double>::infinity();
    for (int v = 0; v < mesh.num_vertices(); ++v) {
      best = std::min(best, (mesh.positions.row(v) - queries.row(i)).squaredNorm());
    }
    double squared = -1;
    const int v = index.NearestVertex(queries.row(i).transpose(), &squared);
    EXPECT_EQ(v, all[i]);
    EXPECT_EQ(squared, best);
    EXPECT_EQ((mesh.positions.row(v) - queries.row(i)).squaredNorm(), best);
  }
}

TEST(SurfaceIndex, BoundaryFlagsOnGridWithHole) {
  // 10 x 10 unit grid; the cells of [4, 6) x [4, 6) removed make a hole.
  Mesh grid = testing::MakeGrid(10, 10, 10.0, 10.0);
  std::vector<int> keep;
  for (int f = 0; f < grid.num_triangles(); ++f) {
    const int i = (f / 2) % 10, j = (f / 2) / 10;
    if (!(i >= 4 && i < 6 && j >= 4 && j < 6)) keep.push_back(f);
  }
  Triangles kept(static_cast<int>(keep.size()), 3);
  for (size_t f = 0; f < keep.size(); ++f) kept.row(f) = grid.triangles.row(keep[f]);
  grid.triangles = kept;
  const SurfaceIndex index(grid);

  struct Case {
    Eigen::Vector3d query;
    bool on_boundary;
    double distance;
  };
  const Case cases[] = {
      {{2.3, 2.6, 1.0}, false, 1.0},        // Above the interior.
      {{3.0, 3.0, 0.5}, false, 0.5},        // Above an interior vertex.
      {{-1.0, 5.3, 0.0}, true, 1.0},        // Beyond the outer boundary: onto an edge.
      {{-1.0, -1.0, 0.0}, true, std::sqrt(2.0)},  // Beyond a corner: onto a boundary vertex.
      {{5.0, 5.0, 0.5}, true, std::sqrt(1.25)},   // Above the hole: onto its rim.
      {{5.0, 6.0, 0.0}, true, 0.0},         // On the hole's rim vertex.
      {{6.5, 5.0, 0.2}, false, 0.2},        // Beside the hole, inside the surface.
  };
  for (const Case& c : cases) {
    const SurfacePoint p = index.Closest(c.query);
    EXPECT_EQ(p.on_boundary, c.on_boundary) << c.query.transpose();
    EXPECT_NEAR(p.distance, c.distance, 1e-12) << c.query.transpose();
    EXPECT_NEAR((p.normal - Eigen::Vector3d(0, 0, 1)).norm(), 0.0, 1e-12);
  }
  EXPECT_TRUE(index.boundary_vertices()[0]);
  EXPECT_FALSE(index.boundary_vertices()[3 * 11 + 3]);
}

TEST(SurfaceIndex, NormalInterpolatesGivenVertexNormals) {
  Mesh mesh = testing::MakeGrid(1, 1, 1.0, 1.0);  // Triangles (0, 1, 3) and (0, 3, 2).
  mesh.normals.resize(4, 3);
  mesh.normals << 0, 0, 1, 1, 0, 0, 0, 1, 0, 0, 0, 1;
  const SurfaceIndex index(mesh);
  const SurfacePoint p = index.Closest({0.7, 0.2, 0.3});
  ASSERT_EQ(p.triangle, 0);
  const Eigen::Vector3d expected =
      (p.barycentric(0) * Eigen::Vector3d(0, 0, 1) + p.barycentric(1) * Eigen::Vector3d(1, 0, 0) +
       p.barycentric(2) * Eigen::Vector3d(0, 0, 1)).normalized();
  EXPECT_NEAR((p.normal - expected).norm(), 0.0, 1e-12);
  EXPECT_NEAR((p.point - Eigen::Vector3d(0.7, 0.2, 0)).norm(), 0.0, 1e-12);
}

TEST(SurfaceIndex, MovedIndexStillAnswers) {
  const Mesh sphere = testing::MakeSphere(12, 16, 1.0);
  SurfaceIndex first(sphere);
  SurfaceIndex second(std::move(first));
  const SurfacePoint p = second.Closest({0, 0, 3});
  EXPECT_NEAR(p.distance, 2.0, 1e-12);
  EXPECT_EQ(second.positions().rows(), sphere.num_vertices());
}

TEST(SurfaceIndex, MeshWithoutTrianglesOrWithNonFinitePositionsIsAnInputError) {
  Mesh points;
  points.positions = Points::Random(5, 3);
  EXPECT_THROW(SurfaceIndex{points}, InputError);
  Mesh not_finite = testing::MakeGrid(2, 2, 1.0, 1.0);
  not_finite.positions(4, 2) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(SurfaceIndex{not_finite}, InputError);
}

}  // namespace
}  // namespace facefit
