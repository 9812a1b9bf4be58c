#include "solvers/closed_form/shell_system.h"

#include <gtest/gtest.h>

#include <Eigen/Core>
#include <cmath>
#include <filesystem>
#include <iterator>
#include <random>
#include <thread>

#include "facefit/util/errors.h"
#include "facefit/util/parallel.h"
#include "tests/support/test_data.h"

namespace facefit {
namespace {

// A bumpy open grid: irregular enough to have obtuse angles and varying areas.
Mesh BumpyGrid(int n, double size) {
  Mesh grid = testing::MakeGrid(n, n, size, size);
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> jitter(-0.15, 0.15);
  const double cell = size / n;
  for (int i = 0; i < grid.num_vertices(); ++i) {
    const double x = grid.positions(i, 0), y = grid.positions(i, 1);
    grid.positions(i, 0) += cell * jitter(rng);
    grid.positions(i, 1) += cell * jitter(rng);
    grid.positions(i, 2) = 0.2 * size * std::sin(3.0 * x / size) * std::cos(2.0 * y / size);
  }
  return grid;
}

Eigen::MatrixXd SmoothTargets(const Points& positions, double amplitude) {
  Eigen::MatrixXd targets(positions.rows(), 3);
  const double size = (positions.colwise().maxCoeff() - positions.colwise().minCoeff()).norm();
  for (int i = 0; i < positions.rows(); ++i) {
    const Eigen::Vector3d p = positions.row(i).transpose() / size;
    targets.row(i) << std::sin(4 * p.x()), std::cos(3 * p.y()) * p.x(), p.x() * p.y();
  }
  return amplitude * targets;
}

Eigen::VectorXd SomeWeights(int n, double accepted_fraction, int seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  Eigen::VectorXd weights(n);
  for (int i = 0; i < n; ++i) weights[i] = uniform(rng) < accepted_fraction ? 1.0 : 0.0;
  weights[0] = 1.0;
  return weights;
}

// The gradient of E at d: (K d - kc W t), computed from the operators rather than from K.
Eigen::MatrixXd EnergyGradient(const ShellOperators& ops, ShellEnergy energy, double ks, double kb,
                               double kc, const Eigen::VectorXd& w, const Eigen::MatrixXd& d,
                               const Eigen::MatrixXd& t) {
  const Eigen::SparseMatrix<double>& L = ops.laplacian;
  Eigen::MatrixXd shell;
  if (energy == ShellEnergy::kPaper) {
    const Eigen::MatrixXd Ad = -ks * (L * d) + kb * (L * (L * d));
    const Eigen::SparseMatrix<double> Lt = L.transpose();
    shell = -ks * (Lt * Ad) + kb * (Lt * (Lt * Ad));
  } else {
    const Eigen::MatrixXd Cd = ops.cotangent * d;
    shell = -ks * Cd + kb * (ops.cotangent * (ops.mass.cwiseInverse().asDiagonal() * Cd));
  }
  return shell + kc * w.asDiagonal() * (d - t);
}

// The minimiser for targets t from a system that factorised (ks, kb, kc, w) and nothing else.
Eigen::MatrixXd FreshSolution(const ShellOperators& ops, const ShellSystemOptions& options,
                              double ks, double kb, double kc, const Eigen::VectorXd& w,
                              const Eigen::MatrixXd& t) {
  ShellSystem fresh(ops, options);
  fresh.Factorize(ks, kb, kc, w);
  return fresh.Solve(t);
}

// What most tests below solve: a bumpy grid, its operators, smooth targets, and the options of
// the test's energy.
struct GridProblem {
  Mesh mesh;
  ShellOperators ops;
  Eigen::MatrixXd t;
  ShellSystemOptions options;
};
GridProblem MakeGridProblem(int n, double size, double amplitude, ShellEnergy energy) {
  GridProblem problem;
  problem.mesh = BumpyGrid(n, size);
  problem.ops = ComputeShellOperators(problem.mesh.positions, problem.mesh.triangles);
  problem.t = SmoothTargets(problem.mesh.positions, amplitude);
  problem.options.energy = energy;
  return problem;
}

class ShellSystemTest : public ::testing::TestWithParam<ShellEnergy> {};

TEST_P(ShellSystemTest, EveryBackendReachesTheMinimiser) {
  const Mesh mesh = BumpyGrid(14, 30.0);
  const ShellOperators ops = ComputeShellOperators(mesh.positions, mesh.triangles);
  const Eigen::MatrixXd t = SmoothTargets(mesh.positions, 3.0);
  const Eigen::VectorXd w = SomeWeights(mesh.num_vertices(), 0.7, 1);
  Eigen::MatrixXd reference;
  for (ShellLinearSolver solver :
       {ShellLinearSolver::kCholmodSupernodal, ShellLinearSolver::kSimplicialLdlt,
        ShellLinearSolver::kConjugateGradient}) {
    ShellSystemOptions options;
    options.energy = GetParam();
    options.linear_solver = solver;
    ShellSystem system(ops, options);
    system.Factorize(50.0, 20.0, 2.0, w);
    const Eigen::MatrixXd d = system.Solve(t);
    const Eigen::MatrixXd g = EnergyGradient(ops, GetParam(), 50.0, 20.0, 2.0, w, d, t);
    // First-order optimality relative to the size of the forces kc W t: the factorisations are
    // backward stable on this well-conditioned system (~1e-12); CG stops at 1e-10 relative.
    constexpr double kOptimality = 1e-8;
    EXPECT_LT(g.norm(), kOptimality * (2.0 * w.asDiagonal() * t).norm())
        << ShellLinearSolverName(solver);
    if (reference.size() == 0) {
      reference = d;
    } else {
      constexpr double kAgreement = 1e-7;  // CG's 1e-10 residual through condition ~1e3.
      EXPECT_LT((d - reference).norm(), kAgreement * reference.norm())
          << ShellLinearSolverName(solver);
    }
    // E at the minimiser is below E at any perturbation of it.
    const ShellSystem::EnergyTerms e = system.Energy(d, t);
    Eigen::MatrixXd perturbed = d;
    perturbed(7, 1) += 1e-3;
    EXPECT_LT(e.total(), system.Energy(perturbed, t).total());
  }
}

TEST_P(ShellSystemTest, RefactorisingWithNewCoefficientsEqualsAFreshSystem) {
  const auto [mesh, ops, t, options] = MakeGridProblem(10, 5.0, 0.5, GetParam());
  ShellSystem reused(ops, options);
  reused.Factorize(50.0, 20.0, 2.0, SomeWeights(mesh.num_vertices(), 0.9, 2));
  const Eigen::VectorXd w = SomeWeights(mesh.num_vertices(), 0.5, 3);
  reused.Factorize(3.0, 1.5, 2.0, w);
  ShellSystem fresh(ops, options);
  fresh.Factorize(3.0, 1.5, 2.0, w);
  constexpr double kRounding = 1e-12;  // Same matrix, same pattern: only summation order differs.
  EXPECT_LT((reused.Solve(t) - fresh.Solve(t)).norm(), kRounding * fresh.Solve(t).norm());
}

TEST_P(ShellSystemTest, LowRankUpdateOfTheFactorEqualsARefactorisation) {
  // A fit iteration changes a few pair weights; CHOLMOD then updates/downdates the factor.
  const auto [mesh, ops, t, options] = MakeGridProblem(14, 8.0, 0.7, GetParam());
  ShellSystem updated(ops, options);
  Eigen::VectorXd w = SomeWeights(mesh.num_vertices(), 0.6, 7);
  updated.Factorize(5.0, 2.0, 2.0, w);
  for (int i : {3, 17, 40, 41, 100}) w[i] = 1.0 - w[i];  // Accept some pairs, reject others.
  w[60] = 0.3;                                           // An IRLS-like fractional weight.
  updated.Factorize(5.0, 2.0, 2.0, w);
  EXPECT_EQ(updated.num_factorizations(), 1);
  EXPECT_EQ(updated.num_updates(), 1);
  // Updates and downdates are backward stable; on this system they agree with a fresh factor to
  // ~1e-13.
  constexpr double kUpdateTolerance = 1e-10;
  const Eigen::MatrixXd expected = FreshSolution(ops, options, 5.0, 2.0, 2.0, w, t);
  EXPECT_LT((updated.Solve(t) - expected).norm(), kUpdateTolerance * expected.norm());
}

TEST_P(ShellSystemTest, FactorisationsAndUpdatesInAnyOrderMatchAFreshSystem) {
  // CHOLMOD refactorises in place and updates a copy of the factor: every step must leave the
  // factor of exactly the current matrix, whatever came before it.
  const auto [mesh, ops, t, options] = MakeGridProblem(12, 6.0, 0.4, GetParam());
  ShellSystem reused(ops, options);
  Eigen::VectorXd w = SomeWeights(mesh.num_vertices(), 0.7, 11);
  struct Step {
    double ks, kb;
    std::vector<int> flipped;  // Weights w_i -> 1 - w_i before the step.
  };
  const Step steps[] = {{8.0, 3.0, {}},         {8.0, 3.0, {5, 9}},  {8.0, 3.0, {20}},
                        {2.0, 1.0, {}},         {2.0, 1.0, {7, 70}}, {2.0, 1.0, {}},
                        {20.0, 4.0, {1, 2, 3}}, {20.0, 4.0, {}}};
  // Updates and downdates agree with a fresh factor to ~1e-13 (see the test above); in-place
  // refactorisation only reorders sums.
  constexpr double kTolerance = 1e-10;
  for (const Step& step : steps) {
    for (const int i : step.flipped) w[i] = 1.0 - w[i];
    reused.Factorize(step.ks, step.kb, 2.0, w);
    const Eigen::MatrixXd expected = FreshSolution(ops, options, step.ks, step.kb, 2.0, w, t);
    EXPECT_LT((reused.Solve(t) - expected).norm(), kTolerance * expected.norm())
        << "ks " << step.ks << ", " << step.flipped.size() << " flipped weights";
  }
  EXPECT_EQ(reused.num_factorizations(), 3);
  EXPECT_EQ(reused.num_updates(), 3);
}

TEST_P(ShellSystemTest, AKeptFactorPreconditionsConjugateGradientsTowardTheNewMinimiser) {
  const auto [mesh, ops, t, options] = MakeGridProblem(12, 6.0, 0.4, GetParam());
  const Eigen::VectorXd w = SomeWeights(mesh.num_vertices(), 0.7, 13);
  ShellSystem fresh(ops, options);
  fresh.Factorize(6.0, 3.0, 2.0, w);
  const Eigen::MatrixXd exact = fresh.Solve(t);

  ShellSystem kept(ops, options);
  kept.Factorize(16.0, 6.0, 2.0, w);  // A ratio of 2.7 and 2 from the coefficients solved.
  FactorReuse reuse;
  reuse.max_ratio = 8.0;
  const Eigen::MatrixXd start = Eigen::MatrixXd::Zero(mesh.num_vertices(), 3);
  double last_error = (start - exact).norm();
  for (const int steps : {1, 2, 4, 8}) {
    reuse.cg_steps = steps;
    EXPECT_TRUE(kept.Precondition(6.0, 3.0, 2.0, w, reuse));
    const Eigen::MatrixXd x = kept.Solve(t, &start);
    const double error = (x - exact).norm();
    EXPECT_LT(error, 0.5 * last_error) << steps << " steps";  // Measured: 0.1-0.3 per doubling.
    last_error = error;
    // CG lowers the energy, whose minimiser is `exact`.
    EXPECT_LE(kept.Energy(x, t).total(), kept.Energy(start, t).total());
  }
  EXPECT_LT(last_error, 1e-3 * exact.norm());
  // A guess that already solves the new system is a fixed point of the steps.
  EXPECT_LT((kept.Solve(t, &exact) - exact).norm(), 1e-9 * exact.norm());
  EXPECT_EQ(kept.num_factorizations(), 1);
  EXPECT_EQ(kept.num_reuses(), 1);  // The same coefficients and weights each time.
  // Far coefficients refactorise; Factorize() restores exact solves.
  EXPECT_FALSE(kept.Precondition(0.5, 0.2, 2.0, w, reuse));
  EXPECT_EQ(kept.num_factorizations(), 2);
  kept.Precondition(6.0, 3.0, 2.0, w, reuse);
  kept.Factorize(6.0, 3.0, 2.0, w);
  EXPECT_LT((kept.Solve(t) - exact).norm(), 1e-10 * exact.norm());
  reuse.max_ratio = 0.5;
  EXPECT_THROW(kept.Precondition(6.0, 3.0, 2.0, w, reuse), InputError);
}

TEST_P(ShellSystemTest, AFactorKeptForItsOwnCoefficientsPreconditionsTheNewWeights) {
  const auto [mesh, ops, t, options] = MakeGridProblem(12, 6.0, 0.4, GetParam());
  const Eigen::VectorXd w = SomeWeights(mesh.num_vertices(), 0.7, 19);
  Eigen::VectorXd changed = w;
  for (int i : {4, 9, 33, 80, 101, 120}) changed[i] = 1.0 - changed[i];  // A new frame's pairs.
  ShellSystem system(ops, options);
  system.Factorize(6.0, 3.0, 2.0, w);
  FactorReuse reuse;
  reuse.update_own = false;
  EXPECT_TRUE(system.KeepsFactor(6.0, 3.0, 2.0, reuse));
  const Eigen::MatrixXd exact = FreshSolution(ops, options, 6.0, 3.0, 2.0, changed, t);
  const Eigen::MatrixXd start = system.Solve(t);  // The old weights' minimiser.
  double last_error = (start - exact).norm();
  for (const int steps : {1, 2, 4}) {
    reuse.cg_steps = steps;
    EXPECT_TRUE(system.Precondition(6.0, 3.0, 2.0, changed, reuse));
    const Eigen::MatrixXd x = system.Solve(t, &start);
    const double error = (x - exact).norm();
    // Six of 169 weights changed: the old factor is a close preconditioner (measured: the error
    // falls by 0.04-0.15 from the old minimiser with one step, then by 0.03 or less).
    EXPECT_LT(error, 0.3 * last_error) << steps << " steps";
    EXPECT_LE(system.Energy(x, t).total(), system.Energy(start, t).total());
    last_error = error;
  }
  EXPECT_LT(last_error, 1e-6 * exact.norm());
  EXPECT_EQ(system.num_factorizations(), 1);
  EXPECT_EQ(system.num_updates(), 0);
  // The default follows the weights exactly instead.
  reuse.update_own = true;
  EXPECT_FALSE(system.Precondition(6.0, 3.0, 2.0, changed, reuse));
  EXPECT_GE(system.num_updates(), 1);
  EXPECT_LT((system.Solve(t) - exact).norm(), 1e-10 * exact.norm());
}

TEST_P(ShellSystemTest, AFactorMadeAheadIsTakenOverAndUpdatedToTheNewWeights) {
  const auto [mesh, ops, t, options] = MakeGridProblem(12, 6.0, 0.4, GetParam());
  Eigen::VectorXd w = SomeWeights(mesh.num_vertices(), 0.7, 17);
  ShellSystem system(ops, options);
  system.Factorize(16.0, 6.0, 2.0, w);
  const Eigen::MatrixXd before = system.Solve(t);
  system.FactorizeAhead(6.0, 3.0, 2.0, w);
  // The current factor serves solves meanwhile, and a kept factor stays kept for coefficients
  // other than the pending ones.
  EXPECT_EQ(system.Solve(t), before);
  FactorReuse reuse;
  reuse.max_ratio = 8.0;
  EXPECT_TRUE(system.KeepsFactor(8.0, 4.0, 2.0, reuse));
  EXPECT_FALSE(system.KeepsFactor(6.0, 3.0, 2.0, reuse));  // The pending factor is taken.
  for (int i : {4, 9, 33, 80}) w[i] = 1.0 - w[i];  // The next stage's pairs differ a little.
  EXPECT_FALSE(system.Precondition(6.0, 3.0, 2.0, w, reuse));
  EXPECT_EQ(system.num_factorizations(), 2);
  EXPECT_EQ(system.num_factorizations_ahead(), 1);
  EXPECT_EQ(system.num_updates(), 1);  // To the four changed weights.
  EXPECT_GT(system.factorization_ahead_seconds(), 0.0);
  const Eigen::MatrixXd expected = FreshSolution(ops, options, 6.0, 3.0, 2.0, w, t);
  // A factorisation plus an update of four weights: ~1e-13 as in the update test above.
  constexpr double kTolerance = 1e-10;
  EXPECT_LT((system.Solve(t) - expected).norm(), kTolerance * expected.norm());

  // A request replaced by another, and one for the current factor's coefficients, are dropped.
  system.FactorizeAhead(1.0, 1.0, 2.0, w);
  system.FactorizeAhead(2.0, 1.0, 2.0, w);
  system.FactorizeAhead(6.0, 3.0, 2.0, w);
  system.Factorize(1.0, 1.0, 2.0, w);
  EXPECT_EQ(system.num_factorizations_ahead(), 1);
  system.Factorize(2.0, 1.0, 2.0, w);
  EXPECT_EQ(system.num_factorizations_ahead(), 2);
  EXPECT_EQ(system.num_factorizations(), 4);
  const Eigen::MatrixXd expected_last = FreshSolution(ops, options, 2.0, 1.0, 2.0, w, t);
  EXPECT_LT((system.Solve(t) - expected_last).norm(), kTolerance * expected_last.norm());
}

TEST(ShellSystem, AFactorAheadOnOneThreadIsTheSameAsOnAnother) {
  const Mesh mesh = BumpyGrid(10, 6.0);
  const ShellOperators ops = ComputeShellOperators(mesh.positions, mesh.triangles);
  const Eigen::MatrixXd t = SmoothTargets(mesh.positions, 0.4);
  Eigen::VectorXd w = SomeWeights(mesh.num_vertices(), 0.7, 19);
  Eigen::MatrixXd solutions[2];
  for (const int threads : {1, 2}) {
    SetMaxThreads(threads);
    ShellSystem system(ops, {});
    system.FactorizeAhead(6.0, 3.0, 2.0, w);  // No analysis yet: nothing happens.
    system.Factorize(6.0, 3.0, 2.0, w);
    EXPECT_EQ(system.num_factorizations_ahead(), 0);
    system.FactorizeAhead(2.0, 1.0, 2.0, w);
    Eigen::VectorXd next = w;
    next[5] = 1.0 - next[5];
    system.Factorize(2.0, 1.0, 2.0, next);
    EXPECT_EQ(system.num_factorizations_ahead(), 1);
    EXPECT_EQ(system.num_factorizations(), 2);
    solutions[threads - 1] = system.Solve(t);
  }
  SetMaxThreads(0);
  EXPECT_EQ(solutions[0], solutions[1]);  // Bit for bit.
}

TEST(ShellSystem, SolvesOnTwoThreadsAreTheSameAsOnOneAndColumnByColumn) {
  // The solves split their columns over two threads, and a kept factor's multiplies by K split
  // its rows (from 2 x 2048 rows: a 70 x 70 grid), three columns to a pass over K. None of it
  // may change a bit: every column's arithmetic stays its own.
  if (std::thread::hardware_concurrency() < 2) GTEST_SKIP() << "needs two cores";
  const Mesh mesh = BumpyGrid(70, 6.0);
  const ShellOperators ops = ComputeShellOperators(mesh.positions, mesh.triangles);
  const int n = mesh.num_vertices();
  const Eigen::VectorXd w = SomeWeights(n, 0.7, 23);
  Eigen::MatrixXd t(n, 5);
  t << SmoothTargets(mesh.positions, 0.4), SmoothTargets(mesh.positions, -0.3).leftCols(2);
  const Eigen::MatrixXd start = 0.5 * t;
  FactorReuse reuse;
  reuse.max_ratio = 8.0;
  Eigen::MatrixXd exact[2], kept[2];
  for (const int threads : {1, 2}) {
    SetMaxThreads(threads);
    ShellSystem system(ops, {});
    system.Factorize(16.0, 6.0, 2.0, w);
    exact[threads - 1] = system.Solve(t);
    ASSERT_TRUE(system.Precondition(6.0, 3.0, 2.0, w, reuse));
    kept[threads - 1] = system.Solve(t, &start);
    if (threads == 2) {
      for (int c = 0; c < t.cols(); ++c) {
        const Eigen::MatrixXd column_start = start.col(c);
        EXPECT_EQ(system.Solve(t.col(c), &column_start), kept[1].col(c)) << "column " << c;
      }
    }
  }
  SetMaxThreads(0);
  EXPECT_EQ(exact[0], exact[1]);
  EXPECT_EQ(kept[0], kept[1]);
}

TEST(ShellSystem, FactorizesOnTheCallingThreadAlone) {
  // CHOLMOD asks OpenMP for teams of four threads in a supernodal factorisation (n > 128), and
  // libgomp keeps a team's threads alive after it; facefit's factorisations take one.
  const std::filesystem::path tasks = "/proc/self/task";
  if (!std::filesystem::is_directory(tasks)) GTEST_SKIP() << "needs Linux's " << tasks;
  const auto num_threads = [&] {
    return std::distance(std::filesystem::directory_iterator(tasks),
                         std::filesystem::directory_iterator());
  };
  const Mesh mesh = BumpyGrid(40, 6.0);
  ShellSystem system(ComputeShellOperators(mesh.positions, mesh.triangles), {});
  const auto before = num_threads();
  system.Factorize(16.0, 6.0, 2.0, SomeWeights(mesh.num_vertices(), 0.7, 23));
  system.Factorize(6.0, 3.0, 2.0, SomeWeights(mesh.num_vertices(), 0.6, 24));
  EXPECT_EQ(system.num_factorizations(), 2);
  EXPECT_EQ(num_threads(), before);
}

TEST_P(ShellSystemTest, FactorizingUnchangedInputsAgainDoesNothing) {
  const Mesh mesh = BumpyGrid(10, 8.0);
  ShellSystemOptions options;
  options.energy = GetParam();
  ShellSystem system(ComputeShellOperators(mesh.positions, mesh.triangles), options);
  const Eigen::VectorXd w = SomeWeights(mesh.num_vertices(), 0.6, 3);
  system.Factorize(5.0, 2.0, 2.0, w);
  const Eigen::MatrixXd first = system.Solve(SmoothTargets(mesh.positions, 0.7));
  system.Factorize(5.0, 2.0, 2.0, w);
  EXPECT_EQ(system.num_factorizations(), 1);
  EXPECT_EQ(system.num_updates(), 0);
  EXPECT_EQ(system.Solve(SmoothTargets(mesh.positions, 0.7)), first);
  EXPECT_GT(system.factorization_seconds(), 0.0);
  EXPECT_GT(system.solve_seconds(), 0.0);
  EXPECT_EQ(system.update_seconds(), 0.0);
  system.Factorize(5.0, 2.0, 3.0, w);  // A new kc: refactorised.
  EXPECT_EQ(system.num_factorizations(), 2);
}

TEST_P(ShellSystemTest, AConstantTargetIsReachedExactly) {
  // Translations cost no shell energy, so matching every vertex to the same offset is exact.
  const Mesh sphere = testing::MakeSphere(10, 16, 2.0);
  ShellSystemOptions options;
  options.energy = GetParam();
  ShellSystem system(ComputeShellOperators(sphere.positions, sphere.triangles), options);
  system.Factorize(50.0, 20.0, 2.0, SomeWeights(sphere.num_vertices(), 0.3, 4));
  Eigen::MatrixXd t(sphere.num_vertices(), 3);
  t.rowwise() = Eigen::RowVector3d(0.3, -1.0, 2.0);
  const Eigen::MatrixXd d = system.Solve(t);
  constexpr double kRounding = 1e-9;
  EXPECT_LT((d - t).cwiseAbs().maxCoeff(), kRounding);
  EXPECT_LT(system.Energy(d, t).total(), kRounding);
}

TEST_P(ShellSystemTest, SolutionScalesWithTheMeshAndTargets) {
  // The normalised unit makes ks, kb, kc mean the same at any scale: scaling the rest mesh and
  // the targets by s scales the displacements by s.
  const Mesh mesh = BumpyGrid(10, 1.0);
  const Eigen::VectorXd w = SomeWeights(mesh.num_vertices(), 0.6, 5);
  const Eigen::MatrixXd t = SmoothTargets(mesh.positions, 0.2);
  ShellSystemOptions options;
  options.energy = GetParam();
  ShellSystem unit(ComputeShellOperators(mesh.positions, mesh.triangles), options);
  unit.Factorize(10.0, 5.0, 2.0, w);
  const Eigen::MatrixXd d = unit.Solve(t);
  for (double s : {1e-3, 1e3}) {
    ShellSystem scaled(ComputeShellOperators(mesh.positions * s, mesh.triangles), options);
    scaled.Factorize(10.0, 5.0, 2.0, w);
    constexpr double kRounding = 1e-10;
    EXPECT_LT((scaled.Solve(s * t) - s * d).norm(), kRounding * s * d.norm()) << "scale " << s;
  }
}

TEST_P(ShellSystemTest, SolvesAnyNumberOfColumnsWithOneFactorisation) {
  // Texture reconstruction (eq. 6) reuses the matrix with 2 columns (u, v).
  const Mesh mesh = BumpyGrid(8, 2.0);
  ShellSystemOptions options;
  options.energy = GetParam();
  ShellSystem system(ComputeShellOperators(mesh.positions, mesh.triangles), options);
  system.Factorize(5.0, 2.0, 2.0, SomeWeights(mesh.num_vertices(), 0.8, 6));
  const Eigen::MatrixXd t = SmoothTargets(mesh.positions, 1.0);
  const Eigen::MatrixXd all = system.Solve(t);
  const Eigen::MatrixXd uv = system.Solve(t.leftCols(2));
  ASSERT_EQ(uv.cols(), 2);
  EXPECT_LT((uv - all.leftCols(2)).norm(), 1e-12 * all.norm());
}

INSTANTIATE_TEST_SUITE_P(Energies, ShellSystemTest,
                         ::testing::Values(ShellEnergy::kPaper, ShellEnergy::kVariational),
                         [](const auto& info) { return ShellEnergyName(info.param); });

TEST(ShellOperators, LaplacianAnnihilatesConstants) {
  const Mesh mesh = BumpyGrid(9, 3.0);
  for (ShellNormalization normalization :
       {ShellNormalization::kLocalEdgeLength, ShellNormalization::kMeanEdgeLength}) {
    ShellOperatorOptions options;
    options.normalization = normalization;
    const ShellOperators ops = ComputeShellOperators(mesh.positions, mesh.triangles, options);
    const Eigen::VectorXd ones = Eigen::VectorXd::Ones(mesh.num_vertices());
    EXPECT_LT((ops.laplacian * ones).cwiseAbs().maxCoeff(), 1e-12);
    EXPECT_GT(ops.mass.minCoeff(), 0.0);
  }
}

TEST(ShellOperators, LocalMassIsTheVoronoiAreaOfARegularUnitVertex) {
  // Interior vertices of a square grid with unit cells: Voronoi area 1 = -C_ii / 4.
  const Mesh grid = testing::MakeGrid(6, 6, 6.0, 6.0);
  const ShellOperators ops = ComputeShellOperators(grid.positions, grid.triangles);
  const int interior = 3 * 7 + 3;  // Vertex (3, 3) of the 7 x 7 lattice.
  EXPECT_NEAR(ops.mass[interior], 1.0, 1e-12);
  // The local mass is in units of the local edge length: the same at any scale.
  const ShellOperators scaled = ComputeShellOperators(grid.positions * 1e-3, grid.triangles);
  EXPECT_NEAR(scaled.mass[interior], 1.0, 1e-12);
}

TEST(ShellOperators, UnreferencedVertexIsAnInputError) {
  Mesh grid = testing::MakeGrid(3, 3, 1.0, 1.0);
  grid.positions.conservativeResize(grid.num_vertices() + 1, 3);
  grid.positions.bottomRows(1) << 5.0, 5.0, 5.0;
  EXPECT_THROW(ComputeShellOperators(grid.positions, grid.triangles), InputError);
}

TEST(ShellSystem, PartWithoutAcceptedPairsIsAnInputError) {
  // Two separate grids; weights only on the first: the second is free to translate, K singular.
  const Mesh a = testing::MakeGrid(3, 3, 1.0, 1.0);
  Mesh both = a;
  const int n = a.num_vertices();
  both.positions.conservativeResize(2 * n, 3);
  both.positions.bottomRows(n) = a.positions.rowwise() + Eigen::RowVector3d(5, 0, 0);
  both.triangles.conservativeResize(2 * a.num_triangles(), 3);
  both.triangles.bottomRows(a.num_triangles()) = a.triangles.array() + n;
  ShellSystem system(ComputeShellOperators(both.positions, both.triangles), ShellSystemOptions());
  Eigen::VectorXd w = Eigen::VectorXd::Zero(2 * n);
  w.head(n).setOnes();
  EXPECT_THROW(system.Factorize(1.0, 1.0, 2.0, w), InputError);
  w[n + 2] = 1.0;
  EXPECT_NO_THROW(system.Factorize(1.0, 1.0, 2.0, w));
}

TEST(ShellSystem, ContradictoryCoefficientsAreInputErrors) {
  const Mesh grid = testing::MakeGrid(3, 3, 1.0, 1.0);
  ShellSystem system(ComputeShellOperators(grid.positions, grid.triangles), ShellSystemOptions());
  const Eigen::VectorXd w = Eigen::VectorXd::Ones(grid.num_vertices());
  EXPECT_THROW(system.Factorize(0.0, 0.0, 2.0, w), InputError);
  EXPECT_THROW(system.Factorize(-1.0, 1.0, 2.0, w), InputError);
  EXPECT_THROW(system.Factorize(1.0, 1.0, 0.0, w), InputError);
  ShellSystemOptions bad;
  bad.cg_tolerance = 0.0;
  EXPECT_THROW(bad.Check(), InputError);
}

}  // namespace
}  // namespace facefit
