// Twin tests: the Ceres shell problem and the closed-form ShellSystem, built from the same
// operators, coefficients, targets and weights, reach the same minimiser and the same energy.

#include <gtest/gtest.h>

#include <Eigen/Core>
#include <cmath>
#include <random>
#include <string>

#include "facefit/util/errors.h"
#include "solvers/ceres/shell_problem.h"
#include "solvers/closed_form/shell_system.h"
#include "tests/support/test_data.h"

namespace facefit {
namespace {

// An open, bumpy, jittered grid of 13 x 13 vertices: obtuse angles, varying areas, a boundary.
Mesh TwinMesh() {
  Mesh grid = testing::MakeGrid(12, 12, 24.0, 24.0);
  std::mt19937 rng(8);
  std::uniform_real_distribution<double> jitter(-0.3, 0.3);
  for (int i = 0; i < grid.num_vertices(); ++i) {
    const double x = grid.positions(i, 0), y = grid.positions(i, 1);
    grid.positions(i, 0) += 2.0 * jitter(rng);
    grid.positions(i, 1) += 2.0 * jitter(rng);
    grid.positions(i, 2) = 3.0 * std::sin(x / 5.0) * std::cos(y / 7.0);
  }
  return grid;
}

struct TwinCase {
  Mesh mesh;
  ShellOperators operators;
  Points targets;
  Eigen::VectorXd weights;
};

TwinCase MakeTwinCase() {
  TwinCase c;
  c.mesh = TwinMesh();
  c.operators = ComputeShellOperators(c.mesh.positions, c.mesh.triangles);
  const int n = c.mesh.num_vertices();
  std::mt19937 rng(9);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  std::normal_distribution<double> noise(0.0, 0.3);
  c.targets.resize(n, 3);
  c.weights.resize(n);
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector3d p = c.mesh.positions.row(i);
    c.targets.row(i) << 1.0 + 0.5 * std::sin(p.y() / 4.0) + noise(rng),
        0.8 * std::cos(p.x() / 6.0) + noise(rng), 2.0 * std::sin(p.x() / 9.0) + noise(rng);
    c.weights[i] = uniform(rng) < 0.75 ? 1.0 : 0.0;  // A quarter rejected, as in a real fit.
  }
  return c;
}

struct TwinResult {
  Points d;
  double energy = 0.0;
};

TwinResult SolveClosedForm(const TwinCase& c, ShellEnergy energy, double ks, double kb, double kc) {
  ShellSystemOptions options;
  options.energy = energy;
  ShellSystem system(c.operators, options);
  system.Factorize(ks, kb, kc, c.weights);
  const Eigen::MatrixXd targets = c.targets;
  TwinResult result;
  result.d = system.Solve(targets);
  result.energy = system.Energy(result.d, targets).total();
  return result;
}

TwinResult SolveCeres(const TwinCase& c, ShellEnergy energy, double ks, double kb, double kc,
                      const CeresShellOptions& options) {
  TwinResult result;
  result.d = Points::Zero(c.mesh.num_vertices(), 3);
  ShellProblem problem(&result.d);
  if (energy == ShellEnergy::kPaper) {
    ShellSystemOptions system_options;
    system_options.energy = energy;
    ShellSystem system(c.operators, system_options);
    problem.AddPaperShell(system.PaperOperator(ks, kb));
  } else {
    // The stretch residuals take the rest positions; C is scale invariant, so any unit will do.
    problem.AddStretch(c.mesh.positions, c.mesh.triangles, ks);
    problem.AddBend(c.operators.cotangent, c.operators.mass, kb);
  }
  problem.AddFit(c.targets, c.weights, kc, nullptr);
  const ceres::Solver::Summary summary = problem.Solve(options);
  EXPECT_TRUE(summary.IsSolutionUsable()) << summary.FullReport();
  result.energy = problem.Energy();
  return result;
}

struct CeresVariant {
  std::string name;
  ceres::LinearSolverType linear_solver;
  ceres::TrustRegionStrategyType trust_region;
  bool dynamic_sparsity = true;  // Only read by SPARSE_NORMAL_CHOLESKY.
};

class ShellTwinTest : public ::testing::TestWithParam<std::tuple<ShellEnergy, CeresVariant>> {};

TEST_P(ShellTwinTest, CeresAndClosedFormReachTheSameMinimiser) {
  const auto& [energy, variant] = GetParam();
  const TwinCase c = MakeTwinCase();
  // The first and the last stage of the paper's schedule.
  for (const auto& [ks, kb] : {std::pair{50.0, 20.0}, std::pair{1.0, 1.0}}) {
    const TwinResult closed = SolveClosedForm(c, energy, ks, kb, 2.0);
    CeresShellOptions options;
    options.linear_solver = variant.linear_solver;
    options.trust_region = variant.trust_region;
    options.dynamic_sparsity = variant.dynamic_sparsity;
    const TwinResult ceres = SolveCeres(c, energy, ks, kb, 2.0, options);
    // Both minimise the same convex quadratic; Ceres stops at relative cost change 1e-12, the
    // factorisations are exact to rounding, and the Hessian's condition number here is ~1e5, so
    // 1e-6 relative on the solution holds with margin (as the task asks) and 1e-9 on the energy
    // (first-order flat at the minimiser).
    constexpr double kSolutionTolerance = 1e-6;
    constexpr double kEnergyTolerance = 1e-9;
    EXPECT_LT((ceres.d - closed.d).norm(), kSolutionTolerance * closed.d.norm())
        << "ks " << ks << " kb " << kb;
    EXPECT_NEAR(ceres.energy, closed.energy, kEnergyTolerance * closed.energy)
        << "ks " << ks << " kb " << kb;
  }
}

INSTANTIATE_TEST_SUITE_P(
    SolversAndEnergies, ShellTwinTest,
    ::testing::Combine(
        ::testing::Values(ShellEnergy::kPaper, ShellEnergy::kVariational),
        ::testing::Values(
            CeresVariant{"sparse_lm", ceres::SPARSE_NORMAL_CHOLESKY, ceres::LEVENBERG_MARQUARDT},
            CeresVariant{"sparse_lm_3x3_blocks", ceres::SPARSE_NORMAL_CHOLESKY,
                         ceres::LEVENBERG_MARQUARDT, false},
            CeresVariant{"sparse_dogleg", ceres::SPARSE_NORMAL_CHOLESKY, ceres::DOGLEG},
            CeresVariant{"cgnr_lm", ceres::CGNR, ceres::LEVENBERG_MARQUARDT},
            CeresVariant{"dense_qr_lm", ceres::DENSE_QR, ceres::LEVENBERG_MARQUARDT})),
    [](const auto& info) {
      return ShellEnergyName(std::get<0>(info.param)) + "_" + std::get<1>(info.param).name;
    });

TEST(ShellTwin, EnergyAtAnyDisplacementIsTheSame) {
  // Not only at the minimiser: the two problems are the same function of d.
  const TwinCase c = MakeTwinCase();
  std::mt19937 rng(10);
  std::normal_distribution<double> normal;
  Points d(c.mesh.num_vertices(), 3);
  for (int i = 0; i < d.rows(); ++i) d.row(i) << normal(rng), normal(rng), normal(rng);
  for (ShellEnergy energy : {ShellEnergy::kPaper, ShellEnergy::kVariational}) {
    ShellSystemOptions options;
    options.energy = energy;
    ShellSystem system(c.operators, options);
    system.Factorize(7.0, 3.0, 2.0, c.weights);
    const double closed = system.Energy(d, c.targets).total();
    Points ceres_d = d;
    ShellProblem problem(&ceres_d);
    if (energy == ShellEnergy::kPaper) {
      problem.AddPaperShell(system.PaperOperator(7.0, 3.0));
    } else {
      problem.AddStretch(c.mesh.positions, c.mesh.triangles, 7.0);
      problem.AddBend(c.operators.cotangent, c.operators.mass, 3.0);
    }
    problem.AddFit(c.targets, c.weights, 2.0, nullptr);
    constexpr double kRounding = 1e-11;  // Same sums in another order.
    EXPECT_NEAR(problem.Energy(), closed, kRounding * closed) << ShellEnergyName(energy);
  }
}

TEST(ShellTwin, DenseSolverOnALargeTemplateIsAnInputError) {
  const Mesh big = testing::MakeGrid(50, 50, 1.0, 1.0);
  Points d = Points::Zero(big.num_vertices(), 3);
  ShellProblem problem(&d);
  problem.AddFit(Points::Zero(big.num_vertices(), 3), Eigen::VectorXd::Ones(big.num_vertices()),
                 2.0, nullptr);
  CeresShellOptions options;
  options.linear_solver = ceres::DENSE_QR;
  EXPECT_THROW(problem.Solve(options), InputError);
}

}  // namespace
}  // namespace facefit
