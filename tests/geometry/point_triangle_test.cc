#include "facefit/geometry/point_triangle.h"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <random>

namespace facefit {
namespace {

// Relative to the query-to-triangle distance (plus the triangle size for queries on it): the
// region method and the oracle below round differently, by a few ulps of the coordinates.
constexpr double kTolerance = 1e-12;

// Independent oracle: the plane projection when it falls inside the triangle (barycentrics from
// a least-squares solve), else the best of the three segment projections.
double OracleSquaredDistance(const Eigen::Vector3d& q, const Eigen::Vector3d& a,
                             const Eigen::Vector3d& b, const Eigen::Vector3d& c) {
  auto segment = [&](const Eigen::Vector3d& p0, const Eigen::Vector3d& p1) {
    const Eigen::Vector3d d = p1 - p0;
    const double t = d.squaredNorm() > 0 ? std::clamp((q - p0).dot(d) / d.squaredNorm(), 0.0, 1.0) : 0.0;
    return (q - p0 - t * d).squaredNorm();
  };
  double best = std::min({segment(a, b), segment(b, c), segment(c, a)});
  Eigen::Matrix<double, 3, 2> edges;
  edges << b - a, c - a;
  const Eigen::Vector2d vw = edges.colPivHouseholderQr().solve(q - a);
  if (vw.allFinite() && vw(0) >= 0 && vw(1) >= 0 && vw.sum() <= 1) {
    best = std::min(best, (q - a - edges * vw).squaredNorm());
  }
  return best;
}

void ExpectConsistent(const Eigen::Vector3d& q, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                      const Eigen::Vector3d& c) {
  Eigen::Vector3d closest, bary;
  const double squared = ClosestPointOnTriangle(q, a, b, c, &closest, &bary);
  const double size = std::max({(b - a).norm(), (c - a).norm(), (c - b).norm()});
  EXPECT_GE(bary.minCoeff(), -1e-15);
  EXPECT_NEAR(bary.sum(), 1.0, 1e-15);
  EXPECT_LT((closest - (bary(0) * a + bary(1) * b + bary(2) * c)).norm(), 1e-13 * (size + q.norm()));
  EXPECT_NEAR(squared, (q - closest).squaredNorm(), 1e-15 * squared);
  const double oracle = OracleSquaredDistance(q, a, b, c);
  EXPECT_NEAR(std::sqrt(squared), std::sqrt(oracle), kTolerance * (std::sqrt(oracle) + size))
      << "q " << q.transpose() << " a " << a.transpose() << " b " << b.transpose() << " c "
      << c.transpose();
}

TEST(ClosestPointOnTriangle, MatchesOracleOnRandomTrianglesOfEveryShapeAndScale) {
  std::mt19937 rng(42);
  std::normal_distribution<double> normal;
  std::uniform_real_distribution<double> log_scale(-4, 4);
  for (int trial = 0; trial < 20000; ++trial) {
    const double scale = std::pow(10.0, log_scale(rng));
    const Eigen::Vector3d offset(normal(rng), normal(rng), normal(rng));
    Eigen::Vector3d a(normal(rng), normal(rng), normal(rng));
    Eigen::Vector3d b(normal(rng), normal(rng), normal(rng));
    Eigen::Vector3d c(normal(rng), normal(rng), normal(rng));
    if (trial % 4 == 1) c = a + (b - a) * 0.3 + Eigen::Vector3d(normal(rng), 0, 0) * 1e-5;  // Skinny.
    if (trial % 4 == 2) c = a + (b - a) * 1e-6 + Eigen::Vector3d(0, 0, normal(rng)) * 1e-6;  // Needle.
    const double query_scale = std::pow(10.0, log_scale(rng) / 2);
    const Eigen::Vector3d q(normal(rng) * query_scale, normal(rng) * query_scale, normal(rng) * query_scale);
    ExpectConsistent(scale * (q + offset), scale * (a + offset), scale * (b + offset), scale * (c + offset));
  }
}

TEST(ClosestPointOnTriangle, RegionsGiveExactZeroWeights) {
  const Eigen::Vector3d a(0, 0, 0), b(2, 0, 0), c(0, 2, 0);
  Eigen::Vector3d closest, bary;
  // Above the face.
  EXPECT_NEAR(ClosestPointOnTriangle({0.5, 0.5, 3}, a, b, c, &closest, &bary), 9.0, 1e-15);
  EXPECT_GT(bary.minCoeff(), 0.0);
  EXPECT_LT((closest - Eigen::Vector3d(0.5, 0.5, 0)).norm(), 1e-15);
  // Beyond edge bc: the weight of a is exactly zero.
  ClosestPointOnTriangle({2, 2, 1}, a, b, c, &closest, &bary);
  EXPECT_EQ(bary(0), 0.0);
  EXPECT_LT((closest - Eigen::Vector3d(1, 1, 0)).norm(), 1e-15);
  // Beyond vertex b.
  ClosestPointOnTriangle({3, -1, 0.5}, a, b, c, &closest, &bary);
  EXPECT_EQ(bary, Eigen::Vector3d(0, 1, 0));
  EXPECT_EQ(closest, b);
}

TEST(ClosestPointOnTriangle, DegenerateTrianglesAreTheirEdges) {
  Eigen::Vector3d closest, bary;
  // Collinear: the segment from (0,0,0) to (2,0,0).
  const Eigen::Vector3d a(0, 0, 0), b(2, 0, 0), m(1, 0, 0);
  for (const Eigen::Vector3d& q : {Eigen::Vector3d(0.5, 1, 0), Eigen::Vector3d(3, 0, 1),
                                   Eigen::Vector3d(1, 0, 0), Eigen::Vector3d(1.5, 0, -2)}) {
    const double squared = ClosestPointOnTriangle(q, a, m, b, &closest, &bary);
    EXPECT_TRUE(bary.allFinite());
    EXPECT_NEAR(squared, OracleSquaredDistance(q, a, m, b), 1e-15);
    EXPECT_NEAR(ClosestPointOnTriangle(q, a, b, m, &closest, &bary), squared, 1e-15);
    // Coincident corners and a point triangle.
    EXPECT_NEAR(ClosestPointOnTriangle(q, a, a, b, &closest, &bary), OracleSquaredDistance(q, a, a, b), 1e-15);
    EXPECT_NEAR(ClosestPointOnTriangle(q, b, b, b, &closest, &bary), (q - b).squaredNorm(), 1e-15);
    EXPECT_TRUE(bary.allFinite());
  }
}

}  // namespace
}  // namespace facefit
