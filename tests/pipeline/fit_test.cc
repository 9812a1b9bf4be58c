#include "facefit/pipeline/fit.h"

#include <gtest/gtest.h>

#include <Eigen/Core>
#include <cmath>
#include <random>
#include <utility>
#include <vector>

#include "facefit/pipeline/schedule.h"
#include "facefit/pipeline/shell_irls.h"
#include "facefit/util/errors.h"
#include "solvers/ceres/loss_registry.h"
#include "solvers/ceres/shell_problem.h"
#include "tests/support/test_data.h"

namespace facefit {
namespace {

// A gently curved open patch (a cap of a sphere of radius 30), 21 x 21 vertices, side 20.
Mesh CurvedPatch() {
  Mesh patch = testing::MakeGrid(20, 20, 20.0, 20.0);
  for (int i = 0; i < patch.num_vertices(); ++i) {
    const double x = patch.positions(i, 0) - 10.0, y = patch.positions(i, 1) - 10.0;
    patch.positions(i, 2) = std::sqrt(900.0 - x * x - y * y) - 30.0;
  }
  return patch;
}

// A smooth bump added along z: the "true" deformation a fit should recover.
Points Bumped(const Points& positions, double height) {
  Points out = positions;
  for (int i = 0; i < out.rows(); ++i) {
    const double x = out(i, 0) - 10.0, y = out(i, 1) - 10.0;
    out(i, 2) += height * std::exp(-(x * x + y * y) / 40.0);
  }
  return out;
}

ShellFitOptions SmallFitOptions() {
  ShellFitOptions options;
  options.schedule.stages = 4;
  options.schedule.iterations_per_stage = 3;
  return options;
}

TEST(Fit, ATemplateFittedToItselfStaysPut) {
  const Mesh patch = CurvedPatch();
  for (ShellEnergy energy : {ShellEnergy::kPaper, ShellEnergy::kVariational}) {
    for (FitSolver solver : {FitSolver::kClosedForm, FitSolver::kCeres}) {
      ShellFitOptions options = SmallFitOptions();
      options.shell.energy = energy;
      options.solver = solver;
      const FitResult result = Fit(patch, patch, Sim3::Identity(), options);
      // Every closest point is the vertex itself, so d = 0 solves every iteration exactly;
      // what remains is the solvers' rounding.
      constexpr double kRounding = 1e-9;
      EXPECT_LT((result.fitted.positions - patch.positions).cwiseAbs().maxCoeff(), kRounding * 20.0)
          << ShellEnergyName(energy) << " " << FitSolverName(solver);
      EXPECT_LT(result.rms, kRounding * 20.0);
      EXPECT_EQ(result.fitted.num_vertices(), patch.num_vertices());
      EXPECT_EQ(result.stages.size(), 4u);
    }
  }
}

TEST(Fit, RecoversASmoothDeformationInTheScansFrame) {
  Mesh patch = CurvedPatch();
  patch.uvs = patch.positions.leftCols(2) / 20.0;  // UVs must come through unchanged.
  Mesh scan = patch;
  scan.uvs.resize(0, 2);
  scan.positions = Bumped(patch.positions, 3.0);
  // The scan lives in another frame and unit: scan = 10 R template + t.
  Sim3 scan_from_template;
  scan_from_template.scale = 10.0;
  scan_from_template.rotation =
      Eigen::AngleAxisd(0.4, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  scan_from_template.translation = Eigen::Vector3d(100, -50, 20);
  const Points truth = scan_from_template.Apply(scan.positions);
  scan.positions = truth;
  const Points aligned = scan_from_template.Apply(patch.positions);
  const double initial_error = (aligned - truth).rowwise().norm().mean();
  const FitResult result = Fit(patch, scan, scan_from_template, SmallFitOptions());
  const double error = (result.fitted.positions - truth).rowwise().norm().mean();
  // A closest-point fit lands on the scan but slides tangentially on the bump's slopes (method.md
  // section 7), so the vertex error does not vanish: we measured 0.18 of the initial error and
  // ask for 0.25 (an error in the frame or unit handling would leave it near 1 or above).
  EXPECT_LT(error, 0.25 * initial_error) << "initial " << initial_error << " fitted " << error;
  EXPECT_EQ(result.fitted.uvs, patch.uvs);
  EXPECT_EQ(result.fitted.triangles, patch.triangles);
  ASSERT_EQ(result.distance.size(), patch.num_vertices());
  EXPECT_LT(result.rms, result.initial_rms);
}

TEST(Fit, ResultScalesWithTheScanUnit) {
  const Mesh patch = CurvedPatch();
  Mesh scan = patch;
  scan.positions = Bumped(patch.positions, 2.0);
  // Every length option is relative to the template size, so the fit is the same up to the
  // factor s; the closest-point searches and factorisations differ by rounding only, and any unit
  // mistake would be of order 1. Solving exactly, rounding (1e-16) amplified through 12
  // closest-point iterations stays below 1e-5 (up to 1.3e-6 seen, where a pair at a rejection
  // bound holds its vertex for the rest of a stage). With kept factors, the CG
  // steps bring consecutive energies within rounding of each other, and which way Anderson's
  // energy test then falls differs between units: up to 5e-5 seen, so 1e-4.
  struct Case {
    double max_ratio;
    double relative;
  };
  for (const Case c : {Case{1.0, 1e-5}, Case{8.0, 1e-4}}) {
    ShellFitOptions options = SmallFitOptions();
    options.factor_reuse.max_ratio = c.max_ratio;
    const FitResult unit = Fit(patch, scan, Sim3::Identity(), options);
    for (double s : {1e-3, 1e3}) {
      Sim3 scaled_from_unit;
      scaled_from_unit.scale = s;
      Mesh scaled_scan = scan;
      scaled_scan.positions = scan.positions * s;
      const FitResult scaled = Fit(patch, scaled_scan, scaled_from_unit, options);
      EXPECT_LT((scaled.fitted.positions - s * unit.fitted.positions).cwiseAbs().maxCoeff(),
                c.relative * s * 20.0)
          << "scale " << s << ", factor reuse ratio " << c.max_ratio;
    }
  }
}

TEST(Fit, UncoveredRegionsFollowTheShellNotTheScanBoundary) {
  // The scan covers only the left half of the template, lifted by 1. Rejecting pairs on the
  // scan's boundary leaves the right half free: it follows the shell's smooth extension (a
  // lift too) instead of collapsing onto the scan's edge at x = 10.
  const Mesh grid = testing::MakeGrid(20, 10, 20.0, 10.0);
  Mesh scan = testing::MakeGrid(10, 10, 10.0, 10.0);
  scan.positions.col(2).array() += 1.0;
  ShellFitOptions options = SmallFitOptions();
  options.max_distance = 0.5;  // The lift (1) is 0.15 of the template size; keep those pairs.
  const FitResult result = Fit(grid, scan, Sim3::Identity(), options);
  for (int i = 0; i < grid.num_vertices(); ++i) {
    const double x = grid.positions(i, 0);
    if (x < 9.0) {
      EXPECT_NEAR(result.fitted.positions(i, 2), 1.0, 0.05) << "covered vertex " << i;
    } else if (x > 12.0) {
      EXPECT_GT(result.fitted.positions(i, 0), 11.5) << "uncovered vertex " << i << " collapsed";
      EXPECT_NEAR(result.fitted.positions(i, 2), 1.0, 0.3) << "uncovered vertex " << i;
    }
  }
  // Without the scan-boundary rule the uncovered half is dragged onto the edge.
  options.reject_scan_boundary = false;
  options.max_distance = 0.0;
  const FitResult dragged = Fit(grid, scan, Sim3::Identity(), options);
  double max_x = 0.0;
  for (int i = 0; i < grid.num_vertices(); ++i)
    max_x = std::max(max_x, dragged.fitted.positions(i, 0));
  EXPECT_LT(max_x, 11.5) << "the control case should show the collapse the rule prevents";
}

TEST(Fit, WarmStartFromTheTruthKeepsIt) {
  const Mesh patch = CurvedPatch();
  Mesh scan = patch;
  scan.positions = Bumped(patch.positions, 3.0);
  ShellFitOptions options = SmallFitOptions();
  options.schedule.ks_start = options.schedule.ks_end = 1.0;
  options.schedule.kb_start = options.schedule.kb_end = 1.0;
  const FitResult cold = Fit(patch, scan, Sim3::Identity(), options);
  options.initial_positions = scan.positions;
  const FitResult warm = Fit(patch, scan, Sim3::Identity(), options);
  const double cold_error = (cold.fitted.positions - scan.positions).rowwise().norm().mean();
  const double warm_error = (warm.fitted.positions - scan.positions).rowwise().norm().mean();
  EXPECT_LT(warm.initial_rms, 1e-9);
  EXPECT_LE(warm_error, cold_error);
  options.initial_positions = scan.positions.topRows(5);
  EXPECT_THROW(Fit(patch, scan, Sim3::Identity(), options), InputError);
}

TEST(Fit, SessionReusesItsSystemAcrossScans) {
  const Mesh patch = CurvedPatch();
  FitSession session(patch, Sim3::Identity(), SmallFitOptions());
  Mesh scan = patch;
  scan.positions = Bumped(patch.positions, 1.0);
  const FitResult first = session.Fit(scan);
  scan.positions = Bumped(patch.positions, 2.0);
  const FitResult second = session.Fit(scan, &first.fitted.positions);
  EXPECT_EQ(first.shell_system.get(), second.shell_system.get());
  const FitResult fresh = Fit(patch, scan, Sim3::Identity(), SmallFitOptions());
  // Different starts, same schedule: both land on the scan.
  EXPECT_LT(second.rms, 0.05);
  EXPECT_LT(fresh.rms, 0.05);
}

TEST(Fit, ASessionOnAnotherSessionsSystemFitsAsAFreshOne) {
  // The operators do not depend on the template's pose, so a session at another similarity
  // (turned, moved, 1e-3 and 1e3 the size) on the first session's system fits like a fresh one.
  const Mesh patch = CurvedPatch();
  Mesh scan = patch;
  scan.positions = Bumped(patch.positions, 2.0);
  const FitSession first(patch, Sim3::Identity(), SmallFitOptions());
  for (const double scale : {1e-3, 1e3}) {
    Sim3 pose;
    pose.scale = scale;
    pose.rotation = Eigen::AngleAxisd(0.4, Eigen::Vector3d(1, 2, 3).normalized()).matrix();
    pose.translation = Eigen::Vector3d(5.0, -3.0, 2.0) * scale;
    Mesh moved = scan;
    moved.positions = pose.Apply(scan.positions);
    FitSession shared(patch, pose, SmallFitOptions(), first.shell_system());
    EXPECT_EQ(shared.shell_system().get(), first.shell_system().get());
    FitSession fresh(patch, pose, SmallFitOptions());
    // The same operators up to rounding.
    const Eigen::SparseMatrix<double>& own = fresh.shell_system()->operators().laplacian;
    const Eigen::SparseMatrix<double>& reused = first.shell_system()->operators().laplacian;
    constexpr double kRounding = 1e-12;
    EXPECT_LT((own - reused).norm(), kRounding * own.norm());
    // So the fits agree too, up to where rounding flips a discrete choice of the iteration (a
    // rejected pair, a rejected extrapolation) and the two slide apart along the surface: at
    // most 1e-3 of the patch's size (2.7e-4 seen at 1e3), while both land on the scan.
    const FitResult reused_fit = shared.Fit(moved);
    const FitResult fresh_fit = fresh.Fit(moved);
    EXPECT_LT((reused_fit.fitted.positions - fresh_fit.fitted.positions).cwiseAbs().maxCoeff(),
              1e-3 * 20.0 * scale);
    EXPECT_LT(reused_fit.rms, 0.05 * scale);
    EXPECT_LT(fresh_fit.rms, 0.05 * scale);
  }
}

TEST(Fit, AStretchedRestShapeKeepsAStretchedFaceAsItIs) {
  // A face with other proportions than the template's: from the stretched pose the rest shape
  // is that face, so d = 0 solves every iteration (rounding remains, as for a template fitted to
  // itself); from the pose's similarity the shell pulls towards the template's proportions and
  // the vertices slide along the surface.
  const Mesh patch = CurvedPatch();
  StretchedSimilarity stretched;
  stretched.rotation = Eigen::AngleAxisd(0.4, Eigen::Vector3d(1, 2, 3).normalized()).matrix();
  stretched.axes = Eigen::AngleAxisd(0.3, Eigen::Vector3d(0, 1, 1).normalized()).matrix();
  stretched.stretch = Eigen::Vector3d(1.15, 0.9, 1.05);
  stretched.translation = Eigen::Vector3d(5.0, -3.0, 2.0);
  Mesh scan = patch;
  scan.positions = stretched.Apply(patch.positions);
  const FitResult kept = FitSession(patch, stretched, SmallFitOptions(), nullptr).Fit(scan);
  constexpr double kRounding = 1e-9;
  EXPECT_LT((kept.fitted.positions - scan.positions).cwiseAbs().maxCoeff(), kRounding * 20.0);

  Sim3 similarity;
  similarity.scale = stretched.MeanScale();
  similarity.rotation = stretched.rotation;
  similarity.translation =
      stretched.Apply(patch.positions).colwise().mean().transpose() -
      similarity.scale * similarity.rotation * patch.positions.colwise().mean().transpose();
  const FitResult pulled = FitSession(patch, similarity, SmallFitOptions(), nullptr).Fit(scan);
  const double slid = (pulled.fitted.positions - scan.positions).rowwise().norm().mean();
  EXPECT_GT(slid, 0.01 * 20.0);  // 0.90 seen: 4.5 % of the patch's side.
  EXPECT_LT(pulled.rms, 0.05);   // It still lies on the scan.
}

TEST(Fit, StageRejectionsReuseOneFactorisationPerStage) {
  // The scan covers the template's left half only: pairs near its edge flip between accepted and
  // rejected as the fit moves. Re-deciding them every iteration updates the factorisation; once
  // per stage, each stage factorises once and solves from that factor alone, and the covered
  // part lands on the scan in both.
  const Mesh grid = testing::MakeGrid(20, 10, 20.0, 10.0);
  Mesh scan = testing::MakeGrid(10, 10, 10.0, 10.0);
  for (int i = 0; i < scan.num_vertices(); ++i) {
    scan.positions(i, 2) = 1.0 + 0.3 * std::sin(0.5 * scan.positions(i, 1));
  }
  ShellFitOptions options = SmallFitOptions();
  options.max_distance = 0.5;
  options.factor_reuse.max_ratio = 1.0;  // Exact solves: every stage factorises once.
  for (const FitSolver solver : {FitSolver::kClosedForm, FitSolver::kCeres}) {
    options.solver = solver;
    options.rejection_refresh = RejectionRefresh::kEveryIteration;
    const FitResult every_iteration = Fit(grid, scan, Sim3::Identity(), options);
    options.rejection_refresh = RejectionRefresh::kEveryStage;
    const FitResult every_stage = Fit(grid, scan, Sim3::Identity(), options);
    if (solver == FitSolver::kClosedForm) {
      EXPECT_GT(every_iteration.shell_system->num_updates(), 0)
          << "the control case should flip some pairs within a stage";
      EXPECT_EQ(every_stage.shell_system->num_factorizations(), options.schedule.stages);
      // The fit's last iteration, and each stage's factor made ahead updated to its weights.
      EXPECT_LE(every_stage.shell_system->num_updates(),
                1 + every_stage.shell_system->num_factorizations_ahead());
    }
    for (const FitResult* result : {&every_iteration, &every_stage}) {
      EXPECT_LT(result->rms, 0.05) << FitSolverName(solver);
    }
    // Both refresh rules reach the same surface where the scan is; they differ at its edge.
    double covered_difference = 0.0;
    for (int i = 0; i < grid.num_vertices(); ++i) {
      if (grid.positions(i, 0) < 8.0) {
        covered_difference = std::max(
            covered_difference,
            (every_stage.fitted.positions.row(i) - every_iteration.fitted.positions.row(i)).norm());
      }
    }
    EXPECT_LT(covered_difference, 0.05) << FitSolverName(solver);
  }
  EXPECT_EQ(ParseRejectionRefresh("stage", "--fit_rejection_refresh"),
            RejectionRefresh::kEveryStage);
  EXPECT_THROW(ParseRejectionRefresh("always", "--fit_rejection_refresh"), InputError);
}

// The default schedule (ks 50 -> 1 in five stages) keeps factors at ratio 8: stages 0 and 3
// factorise, 1, 2 and 4 take CG steps on the factor before them, and the fit is as good as the
// exact one (ratio 1).
TEST(Fit, KeptFactorsFactoriseTwiceAndReachTheExactFit) {
  const Mesh patch = CurvedPatch();
  Mesh scan = patch;
  scan.positions = Bumped(patch.positions, 2.0);
  ShellFitOptions options;
  const FitResult kept = Fit(patch, scan, Sim3::Identity(), options);
  options.factor_reuse.max_ratio = 1.0;
  const FitResult exact = Fit(patch, scan, Sim3::Identity(), options);
  EXPECT_EQ(exact.shell_system->num_factorizations(), options.schedule.stages);
  EXPECT_EQ(exact.shell_system->num_reuses(), 0);
  EXPECT_EQ(kept.shell_system->num_factorizations(), 2);
  EXPECT_GE(kept.shell_system->num_reuses(), 3);
  // The scan is the template moved vertex by vertex, so each vertex has a true place. The two
  // iterations share their fixed points but need not end at the same one (0.62 apart at most
  // here, of a 2-unit bump, where the exact fit slides farther): what must hold is that the kept
  // factors fit as well (measured: mean vertex error 0.256 against 0.679, RMS to the scan 0.01405
  // against 0.01379).
  const auto error = [&](const FitResult& fit) {
    return (fit.fitted.positions - scan.positions).rowwise().norm().mean();
  };
  EXPECT_LT(error(kept), 1.1 * error(exact)) << "exact " << error(exact);
  EXPECT_LT(kept.rms, 1.1 * exact.rms) << "exact " << exact.rms;
}

TEST(Fit, FactorisingAheadChangesWhenTheFactorIsMadeNotTheFit) {
  const Mesh patch = CurvedPatch();
  Mesh scan = patch;
  scan.positions = Bumped(patch.positions, 2.0);
  for (const double ratio : {8.0, 1.0}) {
    ShellFitOptions options;
    options.factor_reuse.max_ratio = ratio;
    const FitResult ahead = Fit(patch, scan, Sim3::Identity(), options);
    options.factorize_ahead = false;
    const FitResult then = Fit(patch, scan, Sim3::Identity(), options);
    const ShellSystem& system = *ahead.shell_system;
    // Kept factors: stage 3 factorises (during stage 2); exact solves: every stage after the
    // first.
    EXPECT_EQ(system.num_factorizations_ahead(), ratio > 1.0 ? 1 : options.schedule.stages - 1)
        << "ratio " << ratio;
    EXPECT_EQ(system.num_factorizations(), then.shell_system->num_factorizations());
    EXPECT_EQ(then.shell_system->num_factorizations_ahead(), 0);
    // A factor made ahead and updated to the stage's weights equals a factorisation of them up to
    // rounding (~1e-13, shell_system_test), which the fit's iterations do not amplify here.
    EXPECT_LT((ahead.fitted.positions - then.fitted.positions).cwiseAbs().maxCoeff(), 1e-8)
        << "ratio " << ratio;
  }
}

// A landmark pulls its vertex toward a target off the scan: with a heavy weight the vertex
// lands near the target, with weight 0 the fit is the plain one, in both solvers.
TEST(Fit, LandmarksPullTheirVerticesWithTheirWeight) {
  const Mesh patch = CurvedPatch();
  Mesh scan = patch;
  scan.positions = Bumped(patch.positions, 1.0);
  const int centre = 10 * 21 + 10;
  const Eigen::RowVector3d target = scan.positions.row(centre) + Eigen::RowVector3d(0, 0, 2.0);
  for (FitSolver solver : {FitSolver::kClosedForm, FitSolver::kCeres}) {
    ShellFitOptions options = SmallFitOptions();
    options.solver = solver;
    const FitResult plain = Fit(patch, scan, Sim3::Identity(), options);
    options.landmark_vertices = {centre};
    options.landmark_positions = target;
    options.landmark_weight = 0.0;
    const FitResult unweighted = Fit(patch, scan, Sim3::Identity(), options);
    EXPECT_LT((unweighted.fitted.positions - plain.fitted.positions).cwiseAbs().maxCoeff(), 1e-9);
    options.landmark_weight = 1000.0;
    const FitResult pulled = Fit(patch, scan, Sim3::Identity(), options);
    const double plain_gap = (plain.fitted.positions.row(centre) - target).norm();
    const double pulled_gap = (pulled.fitted.positions.row(centre) - target).norm();
    EXPECT_GT(plain_gap, 1.5) << FitSolverName(solver);
    EXPECT_LT(pulled_gap, 0.2 * plain_gap) << FitSolverName(solver);
  }
}

TEST(Fit, LandmarksOutOfRangeAreInputErrors) {
  const Mesh patch = CurvedPatch();
  ShellFitOptions options = SmallFitOptions();
  options.landmark_vertices = {0, 1};
  options.landmark_positions = patch.positions.topRows(1);  // One row for two vertices.
  EXPECT_THROW(options.Check(), InputError);
  options.landmark_vertices = {patch.num_vertices()};
  EXPECT_THROW(FitSession(patch, Sim3::Identity(), options), InputError);
}

TEST(Fit, OptionsOutOfRangeAreInputErrors) {
  const auto expect_bad = [](const auto& change) {
    ShellFitOptions options;
    change(options);
    EXPECT_THROW(options.Check(), InputError);
  };
  expect_bad([](ShellFitOptions& o) { o.schedule.ks_end = 100.0; });  // ks_end > ks_start.
  expect_bad([](ShellFitOptions& o) { o.schedule.kb_end = 30.0; });
  expect_bad([](ShellFitOptions& o) { o.schedule.stages = 0; });
  expect_bad([](ShellFitOptions& o) { o.schedule.iterations_per_stage = 0; });
  expect_bad([](ShellFitOptions& o) { o.schedule.kc = 0.0; });
  expect_bad([](ShellFitOptions& o) { o.schedule.kb_start = 0.0; });  // kb_end 1 > 0.
  expect_bad([](ShellFitOptions& o) { o.max_normal_angle_deg = 0.0; });
  expect_bad([](ShellFitOptions& o) { o.max_distance = -1.0; });
  expect_bad([](ShellFitOptions& o) { o.loss = "nonsense"; });
  expect_bad([](ShellFitOptions& o) { o.loss_scale = 0.0; });
  expect_bad([](ShellFitOptions& o) { o.irls_iterations = 0; });
  expect_bad([](ShellFitOptions& o) { o.ceres.num_threads = 0; });
  ShellFitOptions membrane_only;
  membrane_only.schedule.kb_start = membrane_only.schedule.kb_end = 0.0;
  EXPECT_NO_THROW(membrane_only.Check());
}

TEST(Schedule, DecreasesGeometricallyFromStartToEnd) {
  ScheduleOptions options;
  options.stages = 5;
  const std::vector<StageCoefficients> stages = AnnealingSchedule(options);
  ASSERT_EQ(stages.size(), 5u);
  EXPECT_DOUBLE_EQ(stages.front().ks, 50.0);
  EXPECT_DOUBLE_EQ(stages.front().kb, 20.0);
  EXPECT_NEAR(stages.back().ks, 1.0, 1e-12);
  EXPECT_NEAR(stages.back().kb, 1.0, 1e-12);
  for (size_t k = 1; k < stages.size(); ++k) {
    EXPECT_NEAR(stages[k].ks / stages[k - 1].ks, std::pow(1.0 / 50.0, 0.25), 1e-12);
    EXPECT_NEAR(stages[k].kb / stages[k - 1].kb, std::pow(1.0 / 20.0, 0.25), 1e-12);
    EXPECT_DOUBLE_EQ(stages[k].kc, 2.0);
  }
  options.stages = 1;
  EXPECT_DOUBLE_EQ(AnnealingSchedule(options).front().ks, 1.0);  // One stage: the end values.
}

TEST(Schedule, TaperMovesIterationsToTheStiffStagesAndKeepsTheirTotal) {
  auto iterations = [](int stages, int per_stage, double taper) {
    ScheduleOptions options;
    options.stages = stages;
    options.iterations_per_stage = per_stage;
    options.iteration_taper = taper;
    std::vector<int> counts;
    for (const StageCoefficients& stage : AnnealingSchedule(options)) {
      counts.push_back(stage.iterations);
    }
    return counts;
  };
  EXPECT_EQ(iterations(5, 8, 0.5), (std::vector<int>{12, 10, 8, 6, 4}));
  const std::vector<std::pair<int, int>> shapes = {{5, 8}, {10, 10}, {4, 5}, {3, 3}, {7, 1}};
  for (const auto& [stages, per_stage] : shapes) {
    for (const double taper : {0.0, 0.25, 0.5, 0.9}) {
      const std::vector<int> counts = iterations(stages, per_stage, taper);
      int total = 0;
      for (size_t k = 0; k < counts.size(); ++k) {
        EXPECT_GE(counts[k], 1);
        if (k > 0) {
          EXPECT_LE(counts[k], counts[k - 1]) << "stage " << k;
        }
        if (taper == 0.0) {
          EXPECT_EQ(counts[k], per_stage);
        }
        total += counts[k];
      }
      // Rounding moves each stage by at most half an iteration; the floor of 1 adds at most one.
      EXPECT_LE(std::abs(total - stages * per_stage), stages) << stages << " x " << per_stage;
    }
  }
  EXPECT_EQ(iterations(1, 6, 0.5), std::vector<int>{6});  // One stage keeps its count.
  ScheduleOptions bad;
  for (const double taper : {-0.1, 1.0, std::nan("")}) {
    bad.iteration_taper = taper;
    EXPECT_THROW(bad.Check(), InputError) << taper;
  }
}

// The IRLS twin: the closed form with reweighting and Ceres with the loss applied natively
// minimise the same robust energy and reach the same minimiser.
TEST(ShellIrls, MatchesCeresWithTheSameLoss) {
  const Mesh patch = CurvedPatch();
  const int n = patch.num_vertices();
  const ShellOperators ops = ComputeShellOperators(patch.positions, patch.triangles);
  std::mt19937 rng(12);
  std::normal_distribution<double> noise(0.0, 0.1);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  Points targets = Bumped(patch.positions, 1.5) - patch.positions;
  Eigen::VectorXd weights = Eigen::VectorXd::Ones(n);
  for (int i = 0; i < n; ++i) {
    targets.row(i) += Eigen::RowVector3d(noise(rng), noise(rng), noise(rng));
    if (uniform(rng) < 0.08) targets(i, 2) += 4.0;  // Outliers the loss should discount.
    if (uniform(rng) < 0.2) weights[i] = 0.0;
  }
  for (const char* loss_name : {"huber", "cauchy", "soft_l1"}) {
    for (ShellEnergy energy : {ShellEnergy::kPaper, ShellEnergy::kVariational}) {
      const std::unique_ptr<ceres::LossFunction> loss = CreateLoss(loss_name, 0.3);
      ShellSystemOptions system_options;
      system_options.energy = energy;
      ShellSystem system(ops, system_options);
      Points irls = Points::Zero(n, 3);
      const IrlsOutcome outcome =
          SolveShellIrls(&system, 5.0, 2.0, 2.0, targets, weights, loss.get(), 2000, 1e-13, &irls);
      EXPECT_TRUE(outcome.converged) << loss_name << " after " << outcome.solves << " solves";

      Points ceres_d = Points::Zero(n, 3);
      ShellProblem problem(&ceres_d);
      if (energy == ShellEnergy::kPaper) {
        problem.AddPaperShell(system.PaperOperator(5.0, 2.0));
      } else {
        problem.AddStretch(patch.positions, patch.triangles, 5.0);
        problem.AddBend(ops.cotangent, ops.mass, 2.0);
      }
      problem.AddFit(targets, weights, 2.0, loss.get());
      CeresShellOptions ceres_options;
      ceres_options.max_iterations = 500;
      ceres_options.function_tolerance = 1e-16;
      ceres_options.parameter_tolerance = 1e-14;
      ceres_options.gradient_tolerance = 1e-16;
      ceres_options.initial_trust_region_radius = 1e4;  // Nonlinear now: let LM damp.
      const ceres::Solver::Summary summary = problem.Solve(ceres_options);
      ASSERT_TRUE(summary.IsSolutionUsable()) << summary.BriefReport();

      // Both stop at a stationary point of the same smooth energy: IRLS when a step moves no
      // vertex by 1e-13, Ceres at relative cost change 1e-16. 1e-6 relative on the solution
      // (as the task asks) and 1e-9 on the energy leave room for the linear convergence of IRLS.
      constexpr double kSolutionTolerance = 1e-6;
      constexpr double kEnergyTolerance = 1e-9;
      EXPECT_LT((irls - ceres_d).norm(), kSolutionTolerance * ceres_d.norm())
          << loss_name << " " << ShellEnergyName(energy);
      const double irls_energy = system.ShellEnergyAt(irls, 5.0, 2.0) +
                                 RobustFitEnergy(irls, targets, weights, 2.0, loss.get());
      EXPECT_NEAR(irls_energy, problem.Energy(), kEnergyTolerance * irls_energy)
          << loss_name << " " << ShellEnergyName(energy);
      // And the loss did something: the robust solution differs from least squares.
      Points plain = Points::Zero(n, 3);
      SolveShellIrls(&system, 5.0, 2.0, 2.0, targets, weights, nullptr, 1, 0.0, &plain);
      EXPECT_GT((plain - irls).norm(), 1e-3 * plain.norm()) << loss_name;
    }
  }
}

}  // namespace
}  // namespace facefit
