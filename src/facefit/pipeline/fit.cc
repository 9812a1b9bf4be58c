#include "facefit/pipeline/fit.h"

#include <glog/logging.h>

#include <cmath>
#include <memory>
#include <utility>

#include "facefit/mesh/normals.h"
#include "facefit/mesh/topology.h"
#include "facefit/pipeline/anderson.h"
#include "facefit/pipeline/shell_irls.h"
#include "facefit/util/errors.h"
#include "facefit/util/stopwatch.h"
#include "solvers/ceres/loss_registry.h"

namespace facefit {
namespace {

bool IsNonNegativeFinite(double value) { return value >= 0.0 && std::isfinite(value); }

// RMS distance of the points from their centroid.
double RmsRadius(const Points& points) {
  const Eigen::RowVector3d centroid = points.colwise().mean();
  return std::sqrt((points.rowwise() - centroid).rowwise().squaredNorm().mean());
}

}  // namespace

std::string FitSolverName(FitSolver solver) {
  return solver == FitSolver::kClosedForm ? "closed_form" : "ceres";
}

FitSolver ParseFitSolver(const std::string& name, const std::string& where) {
  if (name == "closed_form") return FitSolver::kClosedForm;
  if (name == "ceres") return FitSolver::kCeres;
  ThrowExpected(where, "one of closed_form|ceres", "'" + name + "'");
}

std::string RejectionRefreshName(RejectionRefresh refresh) {
  return refresh == RejectionRefresh::kEveryIteration ? "iteration" : "stage";
}

RejectionRefresh ParseRejectionRefresh(const std::string& name, const std::string& where) {
  if (name == "iteration") return RejectionRefresh::kEveryIteration;
  if (name == "stage") return RejectionRefresh::kEveryStage;
  ThrowExpected(where, "one of iteration|stage", "'" + name + "'");
}

void ShellFitOptions::Check() const {
  shell.Check();
  factor_reuse.Check();
  schedule.Check();
  ceres.Check();
  if (!(max_normal_angle_deg > 0.0 && max_normal_angle_deg <= 180.0)) {
    ThrowExpected("ShellFitOptions::max_normal_angle_deg", "a value in (0, 180] degrees",
                  std::to_string(max_normal_angle_deg));
  }
  if (!IsNonNegativeFinite(max_distance)) {
    ThrowExpected("ShellFitOptions::max_distance",
                  ">= 0 (a fraction of the template size; 0 disables)",
                  std::to_string(max_distance));
  }
  if (!IsNonNegativeFinite(max_distance_median_multiple)) {
    ThrowExpected("ShellFitOptions::max_distance_median_multiple", ">= 0 (0 disables)",
                  std::to_string(max_distance_median_multiple));
  }
  if (!IsLossName(loss)) {
    std::string valid;
    for (const std::string& name : LossNames()) valid += (valid.empty() ? "" : "|") + name;
    ThrowExpected("ShellFitOptions::loss", "one of " + valid, "'" + loss + "'");
  }
  if (!(loss_scale > 0.0 && std::isfinite(loss_scale))) {
    ThrowExpected("ShellFitOptions::loss_scale", "a positive fraction of the template size",
                  std::to_string(loss_scale));
  }
  if (irls_iterations < 1) {
    ThrowExpected("ShellFitOptions::irls_iterations", "an integer >= 1",
                  std::to_string(irls_iterations));
  }
  if (anderson_depth < 0 || anderson_depth > 50) {
    ThrowExpected("ShellFitOptions::anderson_depth", "an integer in [0, 50] (0 disables)",
                  std::to_string(anderson_depth));
  }
  if (!IsNonNegativeFinite(irls_tolerance)) {
    ThrowExpected("ShellFitOptions::irls_tolerance", ">= 0", std::to_string(irls_tolerance));
  }
  if (landmark_positions.rows() != static_cast<Eigen::Index>(landmark_vertices.size()) ||
      !landmark_positions.allFinite()) {
    ThrowExpected("ShellFitOptions::landmark_positions",
                  std::to_string(landmark_vertices.size()) + " finite rows (one per landmark vertex)",
                  std::to_string(landmark_positions.rows()) + " rows");
  }
  if (!IsNonNegativeFinite(landmark_weight)) {
    ThrowExpected("ShellFitOptions::landmark_weight", ">= 0", std::to_string(landmark_weight));
  }
  if (!landmark_weights.empty() && landmark_weights.size() != landmark_vertices.size()) {
    ThrowExpected(
        "ShellFitOptions::landmark_weights",
        "none or one per landmark vertex (" + std::to_string(landmark_vertices.size()) + ")",
        std::to_string(landmark_weights.size()));
  }
  for (const double weight : landmark_weights) {
    if (!IsNonNegativeFinite(weight)) {
      ThrowExpected("ShellFitOptions::landmark_weights", "weights >= 0", std::to_string(weight));
    }
  }
  if (initial_positions.rows() > 0 && !initial_positions.allFinite()) {
    ThrowExpected("ShellFitOptions::initial_positions", "finite positions", "NaN or infinity");
  }
}

FitSession::FitSession(const Mesh& template_mesh, const Sim3& scan_from_template,
                       const ShellFitOptions& options)
    : FitSession(template_mesh, scan_from_template, options, nullptr) {}

FitSession::FitSession(const Mesh& template_mesh, const Sim3& scan_from_template,
                       const ShellFitOptions& options, std::shared_ptr<ShellSystem> system)
    : FitSession(template_mesh, StretchedSimilarity::FromSim3(scan_from_template), options,
                 std::move(system)) {}

FitSession::FitSession(const Mesh& template_mesh, const StretchedSimilarity& rest_pose,
                       const ShellFitOptions& options, std::shared_ptr<ShellSystem> system)
    : template_(template_mesh), options_(options), system_(std::move(system)) {
  const Stopwatch stopwatch;
  options_.Check();
  if (template_.num_triangles() == 0) ThrowExpected("template", "a triangle mesh", "no triangles");
  template_.CheckConsistent();
  aligned_ = template_;
  aligned_.positions = rest_pose.Apply(template_.positions);
  if (aligned_.has_normals()) aligned_.normals = rest_pose.ApplyToNormals(template_.normals);
  template_size_ = RmsRadius(aligned_.positions);
  // Collinear or coincident vertices span no surface, and the shell operators would divide by
  // zero areas. The bound is relative to the template's squared size, so it holds in any unit.
  constexpr double kMinAreaOverSquaredSize = 1e-9;
  if (!(FaceAreas(aligned_.positions, aligned_.triangles).sum() >
        kMinAreaOverSquaredSize * template_size_ * template_size_)) {
    ThrowExpected("template", "triangles spanning a surface",
                  "only degenerate (zero-area) triangles, e.g. all vertices on one line");
  }
  for (const int v : options_.landmark_vertices) {
    if (v < 0 || v >= template_.num_vertices()) {
      ThrowExpected("landmark vertices", "indices in [0, " + std::to_string(template_.num_vertices()) + ")",
                    std::to_string(v));
    }
  }
  template_boundary_ = BoundaryVertexFlags(template_.triangles, template_.num_vertices());
  if (system_ == nullptr) {
    system_ = std::make_shared<ShellSystem>(
        ComputeShellOperators(template_.positions, template_.triangles, options_.operators),
        options_.shell);
  } else {
    CHECK_EQ(system_->num_vertices(), template_.num_vertices()) << "a system of another template";
    CHECK(system_->options().energy == options_.shell.energy &&
          system_->options().linear_solver == options_.shell.linear_solver)
        << "a system built with other shell options";
  }
  setup_seconds_ = stopwatch.Seconds();
}

FitResult FitSession::Fit(const Mesh& scan, const Points* initial_positions) {
  const Stopwatch stopwatch;
  if (scan.num_triangles() == 0) ThrowExpected("scan", "a triangle mesh", "no triangles");
  const auto index = std::make_shared<const SurfaceIndex>(scan);
  const double index_seconds = stopwatch.Seconds();
  FitResult result = Fit(*index, initial_positions);
  result.scan_index = index;
  result.setup_seconds += index_seconds;
  result.seconds += index_seconds;
  return result;
}

Pairs FitSession::FindPairs(const SurfaceIndex& scan_index, const Points& displacements,
                            NearbyTriangles* nearby, int stride) const {
  CHECK_GE(stride, 1);
  PairOptions pair_options;
  pair_options.max_normal_angle_deg = options_.max_normal_angle_deg;
  pair_options.reject_scan_boundary = options_.reject_scan_boundary;
  pair_options.reject_template_boundary = options_.reject_template_boundary;
  pair_options.max_distance = options_.max_distance * template_size_;
  pair_options.max_distance_median_multiple = options_.max_distance_median_multiple;
  const Points positions = aligned_.positions + displacements;
  const Points normals = VertexNormals(positions, aligned_.triangles);
  if (stride == 1) {
    return facefit::FindPairs(positions, normals, template_boundary_, scan_index, pair_options,
                              nearby);
  }
  const Eigen::Index count = (positions.rows() + stride - 1) / stride;
  const auto sampled = Eigen::seqN(0, count, stride);
  std::vector<bool> sample_boundary(count);
  for (Eigen::Index k = 0; k < count; ++k) sample_boundary[k] = template_boundary_[k * stride];
  return facefit::FindPairs(positions(sampled, Eigen::all), normals(sampled, Eigen::all),
                            sample_boundary, scan_index, pair_options, nearby);
}

FitResult FitSession::Fit(const SurfaceIndex& scan, const Points* initial_positions) {
  const Stopwatch stopwatch;
  const int n = aligned_.num_vertices();
  const Points& rest = aligned_.positions;
  const double h = template_size_;
  const bool closed_form = options_.solver == FitSolver::kClosedForm;

  Points d = Points::Zero(n, 3);
  const Points* start = initial_positions != nullptr            ? initial_positions
                        : options_.initial_positions.rows() > 0 ? &options_.initial_positions
                                                                : nullptr;
  if (start != nullptr) {
    if (start->rows() != n || !start->allFinite()) {
      ThrowExpected("initial positions", std::to_string(n) + " finite rows (the template's)",
                    std::to_string(start->rows()) + " rows");
    }
    d = *start - rest;
  }

  const std::unique_ptr<ceres::LossFunction> loss =
      CreateLoss(options_.loss, options_.loss_scale * h, "fit loss");

  FitResult result;
  result.template_size = h;
  result.setup_seconds = setup_seconds_;
  result.energy_name = ShellEnergyName(options_.shell.energy);
  result.solver = closed_form
                      ? "closed_form (" + ShellLinearSolverName(options_.shell.linear_solver) + ")"
                      : "ceres (" + CeresName(options_.ceres.linear_solver) + ", " +
                            CeresName(options_.ceres.trust_region) + ")";
  result.shell_system = system_;
  const double factorization_start = system_->factorization_seconds();
  const double update_start = system_->update_seconds();
  const double solve_start = system_->solve_seconds();

  // Each iteration moves the vertices a little: most keep the closest triangle of the triangles
  // listed near them the last time.
  NearbyTriangles nearby;
  auto find_pairs = [&](const Points& displacements) {
    const Stopwatch pair_stopwatch;
    Pairs pairs = FindPairs(scan, displacements, &nearby);
    result.pair_seconds += pair_stopwatch.Seconds();
    return pairs;
  };
  // The closest-point energy the iteration decreases: shell(d) + fit with the pairs found from d.
  struct Objective {
    double shell = 0.0, fit = 0.0;
    double total() const { return shell + fit; }
  };
  const std::vector<int>& landmarks = options_.landmark_vertices;
  auto landmark_weight = [this](size_t l) {
    return options_.landmark_weights.empty() ? options_.landmark_weight
                                             : options_.landmark_weights[l];
  };
  auto objective = [&](const Points& displacements, const Pairs& pairs,
                       const StageCoefficients& k) {
    Objective e;
    e.shell = system_->ShellEnergyAt(displacements, k.ks, k.kb);
    e.fit = RobustFitEnergy(displacements, pairs.target - rest, pairs.weight, k.kc, loss.get());
    for (size_t l = 0; l < landmarks.size(); ++l) {
      const int v = landmarks[l];
      e.fit +=
          k.kc * landmark_weight(l) *
          (rest.row(v) + displacements.row(v) - options_.landmark_positions.row(l)).squaredNorm();
    }
    return e;
  };
  auto flatten = [](const Points& points) {
    return Eigen::VectorXd(Eigen::Map<const Eigen::VectorXd>(points.data(), points.size()));
  };

  Pairs pairs = find_pairs(d);
  result.initial_distance = pairs.distance;
  result.initial_rms = pairs.AcceptedRms();
  result.initial_accepted_fraction = static_cast<double>(pairs.NumAccepted()) / n;
  const ShellOperators& ops = system_->operators();
  const std::vector<StageCoefficients> schedule = AnnealingSchedule(options_.schedule);
  const bool factorize_ahead =
      closed_form && options_.factorize_ahead && loss == nullptr &&
      options_.shell.linear_solver == ShellLinearSolver::kCholmodSupernodal;
  for (const StageCoefficients& coefficients : schedule) {
    const bool last_stage = &coefficients == &schedule.back();
    const Stopwatch stage_stopwatch;
    StageReport report;
    report.stage = static_cast<int>(result.stages.size());
    report.ks = coefficients.ks;
    report.kb = coefficients.kb;
    report.kc = coefficients.kc;
    report.iterations = coefficients.iterations;
    Eigen::SparseMatrix<double, Eigen::RowMajor> paper_operator;
    if (!closed_form && options_.shell.energy == ShellEnergy::kPaper) {
      paper_operator = system_->PaperOperator(coefficients.ks, coefficients.kb);
    }
    // The coefficients define a new fixed-point map: the old secants do not apply.
    std::unique_ptr<AndersonAccelerator> anderson;
    if (options_.anderson_depth > 0) {
      anderson = std::make_unique<AndersonAccelerator>(options_.anderson_depth);
    }
    Objective energy = objective(d, pairs, coefficients);
    Eigen::VectorXd stage_weights;  // kEveryStage: the weights of the stage's first iteration.
    for (int iteration = 0; iteration < coefficients.iterations; ++iteration) {
      // A landmark's term joins its vertex's pair term: w |d - t|^2 + m |d - q|^2 is
      // (w + m) |d - (w t + m q) / (w + m)|^2 plus a constant (exact without a robust loss;
      // with one, the merged term is reweighted as a pair).
      Points targets = pairs.target - rest;
      Eigen::VectorXd weights = pairs.weight;
      for (size_t l = 0; l < landmarks.size(); ++l) {
        const int v = landmarks[l];
        const double total = weights(v) + landmark_weight(l);
        if (!(total > 0.0)) continue;
        targets.row(v) = (weights(v) * targets.row(v) +
                          landmark_weight(l) * (options_.landmark_positions.row(l) - rest.row(v))) /
                         total;
        weights(v) = total;
      }
      if (factorize_ahead && !last_stage && iteration == std::min(1, coefficients.iterations - 1)) {
        // The next stage factorises (it cannot keep this one's factor): from the second
        // iteration, with the weights of the pairs so far, the rest of this stage hides it.
        const StageCoefficients& next = schedule[report.stage + 1];
        if (!system_->KeepsFactor(next.ks, next.kb, next.kc, options_.factor_reuse)) {
          system_->FactorizeAhead(next.ks, next.kb, next.kc, weights);
        }
      }
      if (options_.rejection_refresh == RejectionRefresh::kEveryStage) {
        // The fit's last solve takes the final rules too, so the result's pairs are the ones
        // fitted.
        if (iteration == 0 || (last_stage && iteration + 1 == coefficients.iterations)) {
          stage_weights = weights;
        }
        for (int i = 0; i < n; ++i) {
          if (stage_weights(i) > 0.0 && !(weights(i) > 0.0)) targets.row(i) = d.row(i);
        }
        weights = stage_weights;
      }
      const Stopwatch solve_stopwatch;
      // image = G(d): the minimiser for the pairs found from d, warm-started at d.
      Points image = d;
      if (closed_form) {
        const IrlsOutcome outcome =
            SolveShellIrls(system_.get(), coefficients.ks, coefficients.kb, coefficients.kc,
                           targets, weights, loss.get(), options_.irls_iterations,
                           options_.irls_tolerance * h, &image, &options_.factor_reuse);
        report.solver_iterations += outcome.solves;
      } else {
        ShellProblem problem(&image);
        if (options_.shell.energy == ShellEnergy::kPaper) {
          problem.AddPaperShell(paper_operator);
        } else {
          problem.AddStretch(rest, aligned_.triangles, coefficients.ks);
          problem.AddBend(ops.cotangent, ops.mass, coefficients.kb);
        }
        problem.AddFit(targets, weights, coefficients.kc, loss.get());
        const ceres::Solver::Summary summary = problem.Solve(options_.ceres);
        VLOG(1) << "stage " << report.stage << " iteration " << iteration << ":\n"
                << summary.FullReport();
        if (!summary.IsSolutionUsable()) {
          throw std::runtime_error("Ceres found no usable shell solution: " +
                                   summary.BriefReport());
        }
        result.ceres_report = summary.FullReport();
        report.solver_iterations += static_cast<int>(summary.iterations.size());
      }
      result.solve_seconds += solve_stopwatch.Seconds();

      Points next = image;
      bool accelerated = false;
      if (anderson != nullptr) {
        const Eigen::VectorXd extrapolated = anderson->Next(flatten(d), flatten(image));
        accelerated = anderson->history() > 0;
        next = Eigen::Map<const Points>(extrapolated.data(), n, 3);
      }
      Pairs next_pairs = find_pairs(next);
      Objective next_energy = objective(next, next_pairs, coefficients);
      if (accelerated && !(next_energy.total() <= energy.total())) {
        // The extrapolation overshot: take the plain step, which never raises the energy.
        anderson->Reset();
        ++report.rejected_accelerations;
        next = image;
        next_pairs = find_pairs(next);
        next_energy = objective(next, next_pairs, coefficients);
      }
      VLOG(2) << "stage " << report.stage << " iteration " << iteration << ": vertices moved "
              << std::sqrt((next - d).rowwise().squaredNorm().mean()) / h << " h (RMS)";
      d = std::move(next);
      pairs = std::move(next_pairs);
      energy = next_energy;
      ++result.iterations;
    }
    report.shell_energy = energy.shell;
    report.fit_energy = energy.fit;
    report.energy = energy.total();
    report.rms = pairs.AcceptedRms();
    report.accepted_fraction = static_cast<double>(pairs.NumAccepted()) / n;
    if (options_.keep_stage_positions) {
      report.positions = rest + d;
      report.distance = pairs.distance;
    }
    report.seconds = stage_stopwatch.Seconds();
    VLOG(1) << "stage " << report.stage << ": ks " << report.ks << " kb " << report.kb << " rms "
            << report.rms << " accepted " << report.accepted_fraction << " energy " << report.energy
            << ", " << report.rejected_accelerations << " accelerations rejected ("
            << report.seconds << " s)";
    result.stages.push_back(std::move(report));
  }

  result.distance = pairs.distance;
  result.status = pairs.status;
  result.rms = pairs.AcceptedRms();
  result.accepted_fraction = static_cast<double>(pairs.NumAccepted()) / n;
  result.energy = result.stages.empty() ? 0.0 : result.stages.back().energy;
  result.fitted = template_;
  result.fitted.positions = rest + d;
  if (template_.has_normals()) {
    result.fitted.normals = VertexNormals(result.fitted.positions, result.fitted.triangles);
  }
  result.factorization_seconds = system_->factorization_seconds() - factorization_start;
  result.update_seconds = system_->update_seconds() - update_start;
  result.triangular_solve_seconds = system_->solve_seconds() - solve_start;
  result.seconds = stopwatch.Seconds() + setup_seconds_;
  return result;
}

FitResult Fit(const Mesh& template_mesh, const Mesh& scan, const Sim3& scan_from_template,
              const ShellFitOptions& options) {
  FitSession session(template_mesh, scan_from_template, options);
  return session.Fit(scan);
}

}  // namespace facefit
