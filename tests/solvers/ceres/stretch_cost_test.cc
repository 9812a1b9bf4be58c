#include "solvers/ceres/stretch_cost.h"

#include <gtest/gtest.h>

#include <Eigen/Core>
#include <Eigen/Sparse>
#include <memory>
#include <random>
#include <vector>

#include "facefit/geometry/cotmatrix.h"
#include "tests/solvers/ceres/shell_cost_checks.h"
#include "tests/support/test_data.h"

namespace facefit {
namespace {

TEST(StretchCost, GradientMatchesNumericDifferences) {
  std::mt19937 rng(11);
  std::normal_distribution<double> normal;
  for (int trial = 0; trial < 20; ++trial) {
    Eigen::Vector3d p[3], d[3];
    for (int k = 0; k < 3; ++k) {
      p[k] = Eigen::Vector3d(normal(rng), normal(rng), normal(rng));
      d[k] = Eigen::Vector3d(normal(rng), normal(rng), normal(rng));
    }
    std::unique_ptr<ceres::CostFunction> cost(StretchCost::Create(50.0, p[0], p[1], p[2]));
    testing::ExpectGradientCheckPasses(*cost, {d[0].data(), d[1].data(), d[2].data()});
  }
}

TEST(StretchCost, ResidualIsZeroForTranslationsAndTheGradientForLinearFields) {
  const Eigen::Vector3d p0(0, 0, 0), p1(2, 0, 0), p2(0, 1, 0);
  std::unique_ptr<ceres::CostFunction> cost(StretchCost::Create(4.0, p0, p1, p2));
  const Eigen::Vector3d t(1, -2, 3);
  double residuals[9];
  const double* translated[] = {t.data(), t.data(), t.data()};
  ASSERT_TRUE(cost->Evaluate(translated, residuals, nullptr));
  for (double r : residuals) EXPECT_NEAR(r, 0.0, 1e-14);
  // d(p) = (x, 0, 0) has gradient (1, 0, 0) in coordinate x: residual sqrt(ks A) e_x, A = 1.
  const Eigen::Vector3d d0 = Eigen::Vector3d::Zero(), d1(2, 0, 0), d2 = Eigen::Vector3d::Zero();
  const double* linear[] = {d0.data(), d1.data(), d2.data()};
  ASSERT_TRUE(cost->Evaluate(linear, residuals, nullptr));
  EXPECT_NEAR(residuals[0], 2.0, 1e-14);
  for (int k = 1; k < 9; ++k) EXPECT_NEAR(residuals[k], 0.0, 1e-14);
}

// Summed over the triangles, the residuals reproduce ks d'(-C)d exactly, obtuse triangles (where
// cotangent weights are negative) included.
TEST(StretchCost, SumOverTrianglesIsTheDirichletEnergyEvenWithObtuseTriangles) {
  Mesh grid = testing::MakeGrid(6, 5, 3.0, 2.0);
  std::mt19937 rng(2);
  std::uniform_real_distribution<double> jitter(-0.2, 0.2);
  for (int i = 0; i < grid.num_vertices(); ++i) {
    grid.positions.row(i) += Eigen::RowVector3d(jitter(rng), jitter(rng), 2.0 * jitter(rng));
  }
  const Eigen::SparseMatrix<double> C = CotangentMatrix(grid.positions, grid.triangles);
  int negative_weights = 0;
  for (int k = 0; k < C.outerSize(); ++k) {
    for (Eigen::SparseMatrix<double>::InnerIterator it(C, k); it; ++it) {
      if (it.row() != it.col() && it.value() < 0.0) ++negative_weights;
    }
  }
  ASSERT_GT(negative_weights, 0) << "the jittered grid should have obtuse angles";
  std::normal_distribution<double> normal;
  Points d(grid.num_vertices(), 3);
  for (int i = 0; i < d.rows(); ++i) d.row(i) << normal(rng), normal(rng), normal(rng);
  constexpr double ks = 2.5;
  double energy = 0.0;
  for (int f = 0; f < grid.num_triangles(); ++f) {
    const Eigen::Vector3i t = grid.triangles.row(f);
    std::unique_ptr<ceres::CostFunction> cost(StretchCost::Create(
        ks, grid.positions.row(t[0]), grid.positions.row(t[1]), grid.positions.row(t[2])));
    const double* blocks[] = {d.row(t[0]).data(), d.row(t[1]).data(), d.row(t[2]).data()};
    double residuals[9];
    ASSERT_TRUE(cost->Evaluate(blocks, residuals, nullptr));
    for (double r : residuals) energy += r * r;
  }
  const Eigen::MatrixXd dm = d;
  const double expected = -ks * (dm.array() * (C * dm).array()).sum();
  // Same sums of the same products in a different order: rounding only.
  constexpr double kRelativeTolerance = 1e-12;
  EXPECT_NEAR(energy, expected, kRelativeTolerance * expected);
}

}  // namespace
}  // namespace facefit
