#include "solvers/ceres/bend_cost.h"

#include <gtest/gtest.h>

#include <Eigen/Core>
#include <Eigen/Sparse>
#include <cmath>
#include <memory>
#include <random>
#include <vector>

#include "facefit/geometry/cotmatrix.h"
#include "facefit/geometry/massmatrix.h"
#include "tests/solvers/ceres/shell_cost_checks.h"
#include "tests/support/test_data.h"

namespace facefit {
namespace {

TEST(BendCost, GradientMatchesNumericDifferences) {
  std::mt19937 rng(7);
  std::normal_distribution<double> normal;
  for (int blocks : {1, 5, 9}) {
    std::vector<double> row(blocks);
    for (double& c : row) c = normal(rng);
    std::vector<Eigen::Vector3d> d(blocks);
    std::vector<const double*> parameters;
    for (Eigen::Vector3d& x : d) {
      x = Eigen::Vector3d(normal(rng), normal(rng), normal(rng));
      parameters.push_back(x.data());
    }
    std::unique_ptr<ceres::CostFunction> cost(BendCost::Create(20.0, 0.37, row));
    testing::ExpectGradientCheckPasses(*cost, parameters);
  }
}

// Summed over the vertices, the residuals reproduce kb d' C M^-1 C d exactly.
TEST(BendCost, SumOverVerticesIsTheThinPlateEnergy) {
  Mesh sphere = testing::MakeSphere(8, 12, 1.3);
  const Eigen::SparseMatrix<double> C = CotangentMatrix(sphere.positions, sphere.triangles);
  const Eigen::VectorXd mass = MassMatrix(sphere.positions, sphere.triangles).diagonal();
  const int n = sphere.num_vertices();
  std::mt19937 rng(3);
  std::normal_distribution<double> normal;
  Points d(n, 3);
  for (int i = 0; i < n; ++i) d.row(i) << normal(rng), normal(rng), normal(rng);
  constexpr double kb = 3.5;
  double energy = 0.0;
  for (int i = 0; i < n; ++i) {
    std::vector<double> row;
    std::vector<const double*> blocks;
    for (Eigen::SparseMatrix<double>::InnerIterator it(C, i); it; ++it) {
      row.push_back(it.value());
      blocks.push_back(d.row(it.row()).data());
    }
    std::unique_ptr<ceres::CostFunction> cost(BendCost::Create(kb, mass[i], row));
    Eigen::Vector3d residual;
    ASSERT_TRUE(cost->Evaluate(blocks.data(), residual.data(), nullptr));
    energy += residual.squaredNorm();
  }
  const Eigen::MatrixXd Cd = C * Eigen::MatrixXd(d);
  const double expected = kb * (mass.cwiseInverse().asDiagonal() * Cd).cwiseProduct(Cd).sum();
  // Both sides sum the same products in a different order: rounding only.
  constexpr double kRelativeTolerance = 1e-12;
  EXPECT_NEAR(energy, expected, kRelativeTolerance * expected);
}

}  // namespace
}  // namespace facefit
