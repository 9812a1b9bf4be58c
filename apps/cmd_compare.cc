// facefit compare: one template, one scan, one alignment, and the shell fit done by every solver
// variant side by side, in one table (and optionally a CSV).
//
// Two kinds of variants:
//   linear_*  The first linear problem of the fit: the pairs found from the aligned template and
//             the first stage's ks, kb, kc, solved once by each backend (closed-form CHOLMOD,
//             LDLT, CG; Ceres with several linear solvers and trust regions). Same pairs, same
//             energy, so every row must reach the same minimiser; the reference is the CHOLMOD
//             solution and direct solvers must agree with it to 1e-6 relative.
//   fit_*     The whole annealed fit (every stage and iteration, correspondences re-found) with
//             one thing changed: Ceres LM or dogleg instead of the closed form, the other
//             energy, a robust loss. The reference is the closed-form CHOLMOD fit with no loss
//             and --energy.
// Differences from the reference are on displacements from the aligned template, d = x - p:
//   max_rel_diff  = max_i |d_i - dref_i| / max_i |dref_i|
//   mean_abs_diff = mean_i |d_i - dref_i|   (scan units).
// A variant that throws says so in its status; the other rows still run.

#include <gflags/gflags.h>
#include <glog/logging.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "apps/command.h"
#include "apps/flags_common.h"
#include "apps/flags_fit.h"
#include "apps/flags_sicp.h"
#include "facefit/geometry/closest_point.h"
#include "facefit/io/read_mesh.h"
#include "facefit/io/transform_json.h"
#include "facefit/pipeline/align.h"
#include "facefit/pipeline/fit.h"
#include "facefit/pipeline/schedule.h"
#include "facefit/util/atomic_file.h"
#include "facefit/util/errors.h"
#include "facefit/util/stopwatch.h"
#include "solvers/ceres/loss_registry.h"
#include "solvers/ceres/shell_problem.h"
#include "solvers/closed_form/shell_system.h"

DECLARE_string(transform);  // apps/cmd_fit.cc: a known pose skips the alignment.

DEFINE_string(ground_truth, "",
              "Optional mesh in the template's topology and the scan's frame (vertex i = where "
              "template vertex i belongs, e.g. a synth-scan case's ground_truth.ply): adds the "
              "mean and 95th-percentile vertex error (scan units) of every row.");
DEFINE_string(
    variants,
    "linear_cholmod,linear_ldlt,linear_cg,linear_ceres_sparse_normal_cholesky,linear_ceres_cgnr,"
    "linear_ceres_iterative_schur,linear_ceres_dense_qr,linear_ceres_dogleg,fit_reference,"
    "fit_ceres_lm,fit_ceres_dogleg,fit_paper,fit_variational,fit_huber,fit_cauchy,fit_tukey,"
    "fit_soft_l1",
    "Comma-separated variants, in table order. linear_* solve the fit's first linear problem "
    "(pairs from the aligned template, first stage's coefficients, --energy): linear_cholmod "
    "(the reference), linear_ldlt, linear_cg, linear_ceres_<sparse_normal_cholesky|cgnr|"
    "iterative_schur|dense_qr> (Levenberg-Marquardt), linear_ceres_dogleg (dogleg, "
    "sparse_normal_cholesky). fit_* run the whole fit: fit_reference (closed form, CHOLMOD, no "
    "loss, --energy), fit_ceres_lm, fit_ceres_dogleg (Ceres, --ceres_linear_solver), "
    "fit_paper, fit_variational (closed form with that energy), fit_<loss>[@SCALE] (closed form "
    "with a robust loss of the table, at --fit_loss_scale or SCALE, a fraction of the template "
    "size). max_rel_diff = max_i |d_i - dref_i| / max_i |dref_i| over the displacements d from "
    "the aligned template; mean_abs_diff = mean_i |d_i - dref_i| (scan units).");
DEFINE_double(compare_ceres_tolerance, 1e-16,
              "Ceres' function and parameter tolerance for the linear_ceres_* rows, in (0, 1). "
              "Below the fit's 1e-12 because CGNR and ITERATIVE_SCHUR take inexact steps: at "
              "1e-12 they stop about 1e-5 (relative) from the minimiser on a 2k-vertex face, at "
              "1e-16 within 3e-7, at 1.5x the time.");
DEFINE_string(out_csv, "",
              "Optional CSV of the table (written atomically), columns variant,solver,"
              "linear_solver,energy,loss,seconds,iterations,final_energy,"
              "max_rel_diff_vs_reference,mean_abs_diff_vs_reference,gt_mean_error,gt_p95_error,"
              "status; empty cells where a value does not apply.");

namespace facefit::app {
namespace {

// The agreement the direct solvers of the same linear problem must reach.
constexpr double kAgreementTolerance = 1e-6;

// A variant that does not apply to this input (its row says why).
struct SkippedVariant : std::runtime_error {
  using std::runtime_error::runtime_error;
};

struct Variant {
  std::string name;
  bool linear = false;
  FitSolver solver = FitSolver::kClosedForm;
  ShellLinearSolver backend = ShellLinearSolver::kCholmodSupernodal;
  ceres::LinearSolverType ceres_linear_solver = ceres::SPARSE_NORMAL_CHOLESKY;
  ceres::TrustRegionStrategyType trust_region = ceres::LEVENBERG_MARQUARDT;
  ShellEnergy energy = ShellEnergy::kPaper;
  std::string loss = "none";
  double loss_scale = 0.0;  // Fraction of the template size.
};

std::string ValidVariantsText() {
  std::string losses;
  for (const std::string& name : LossNames()) losses += (losses.empty() ? "" : "|") + name;
  return "a comma-separated list of linear_<cholmod|ldlt|cg>, linear_ceres_<sparse_normal_"
         "cholesky|cgnr|iterative_schur|dense_qr|dogleg>, fit_<reference|ceres_lm|ceres_dogleg|"
         "paper|variational>, fit_<" +
         losses + ">[@SCALE]";
}

// `base`: the options from the fit flags (energy, Ceres linear solver, loss scale).
Variant ParseVariant(const std::string& name, const ShellFitOptions& base) {
  Variant v;
  v.name = name;
  v.energy = base.shell.energy;
  v.ceres_linear_solver = base.ceres.linear_solver;
  v.loss_scale = base.loss_scale;
  auto unknown = [&]() -> Variant {
    ThrowExpected("--variants", ValidVariantsText(), "unknown variant '" + name + "'");
  };
  const std::string linear = "linear_", linear_ceres = "linear_ceres_", fit = "fit_";
  if (name.rfind(linear_ceres, 0) == 0) {
    v.linear = true;
    v.solver = FitSolver::kCeres;
    const std::string rest = name.substr(linear_ceres.size());
    if (rest == "dogleg") {
      v.ceres_linear_solver = ceres::SPARSE_NORMAL_CHOLESKY;
      v.trust_region = ceres::DOGLEG;
    } else if (rest == "sparse_normal_cholesky" || rest == "cgnr" || rest == "iterative_schur" ||
               rest == "dense_qr") {
      v.ceres_linear_solver = ParseCeresLinearSolver(rest, "--variants");
    } else {
      return unknown();
    }
  } else if (name.rfind(linear, 0) == 0) {
    v.linear = true;
    const std::string rest = name.substr(linear.size());
    if (rest != "cholmod" && rest != "ldlt" && rest != "cg") return unknown();
    v.backend = ParseShellLinearSolver(rest, "--variants");
  } else if (name.rfind(fit, 0) == 0) {
    std::string rest = name.substr(fit.size());
    if (rest == "reference") {
    } else if (rest == "ceres_lm" || rest == "ceres_dogleg") {
      v.solver = FitSolver::kCeres;
      v.trust_region = rest == "ceres_lm" ? ceres::LEVENBERG_MARQUARDT : ceres::DOGLEG;
    } else if (rest == "paper" || rest == "variational") {
      v.energy = ParseShellEnergy(rest, "--variants");
    } else {
      const size_t at = rest.find('@');
      if (at != std::string::npos) {
        const std::string scale = rest.substr(at + 1);
        char* end = nullptr;
        v.loss_scale = std::strtod(scale.c_str(), &end);
        if (scale.empty() || *end != '\0' || !(v.loss_scale > 0.0) ||
            !std::isfinite(v.loss_scale)) {
          ThrowExpected("--variants", "a positive loss scale after '@'",
                        "'" + scale + "' in '" + name + "'");
        }
        rest = rest.substr(0, at);
      }
      if (!IsLossName(rest)) return unknown();
      v.loss = rest;
    }
  } else {
    return unknown();
  }
  return v;
}

std::vector<Variant> ParseVariants(const std::string& text, const ShellFitOptions& base) {
  std::vector<Variant> variants;
  std::stringstream stream(text);
  std::string item;
  while (std::getline(stream, item, ',')) {
    if (item.empty()) continue;
    for (const Variant& v : variants) {
      if (v.name == item) ThrowExpected("--variants", "each variant once", "'" + item + "' twice");
    }
    variants.push_back(ParseVariant(item, base));
  }
  if (variants.empty()) ThrowExpected("--variants", "at least one variant", "an empty list");
  return variants;
}

struct Row {
  std::string variant, solver, linear_solver, energy, loss;
  // NaN where a value does not apply (or the variant failed).
  double seconds = NAN, final_energy = NAN, max_rel_diff = NAN, mean_abs_diff = NAN;
  double gt_mean = NAN, gt_p95 = NAN;
  int iterations = -1;
  std::string status;
};

struct Difference {
  double max_rel = NAN, mean_abs = NAN;
};
// See the file comment. d, reference: #V by 3 displacements.
Difference DifferenceOf(const Points& d, const Points& reference) {
  Difference diff;
  const Eigen::VectorXd per_vertex = (d - reference).rowwise().norm();
  const double scale = reference.rowwise().norm().maxCoeff();
  diff.max_rel = scale > 0.0 ? per_vertex.maxCoeff() / scale : per_vertex.maxCoeff();
  diff.mean_abs = per_vertex.mean();
  return diff;
}

// Mean and 95th percentile of |x_i - g_i| (scan units).
void GroundTruthErrors(const Points& positions, const Points& truth, Row* row) {
  if (truth.rows() == 0) return;
  const Eigen::VectorXd errors = (positions - truth).rowwise().norm();
  std::vector<double> sorted(errors.data(), errors.data() + errors.size());
  std::sort(sorted.begin(), sorted.end());
  row->gt_mean = errors.mean();
  row->gt_p95 = sorted[static_cast<size_t>(0.95 * (sorted.size() - 1))];
}

// The first linear problem of the fit (see the file comment).
struct LinearProblem {
  const FitSession* session = nullptr;
  StageCoefficients k;
  Points targets;           // t_i = c_i - p_i.
  Eigen::VectorXd weights;  // 1 accepted, 0 rejected.
};

// Solves `problem` with the closed-form backend of `v`; fills seconds and iterations.
Points SolveClosedForm(const LinearProblem& problem, const Variant& v, ShellEnergy energy,
                       Row* row) {
  ShellSystemOptions options = problem.session->options().shell;
  options.energy = energy;
  options.linear_solver = v.backend;
  ShellSystem system(problem.session->shell_system()->operators(), options);
  const Stopwatch stopwatch;
  system.Factorize(problem.k.ks, problem.k.kb, problem.k.kc, problem.weights);
  Points d = system.Solve(problem.targets);
  row->seconds = stopwatch.Seconds();
  row->iterations = v.backend == ShellLinearSolver::kConjugateGradient
                        ? system.last_cg_iterations()
                        : system.num_factorizations();
  return d;
}

// Solves `problem` with Ceres as `v` says, from d = 0 (the fit's first iteration starts there).
Points SolveCeres(const LinearProblem& problem, const Variant& v, ShellEnergy energy, Row* row) {
  const FitSession& session = *problem.session;
  CeresShellOptions options = session.options().ceres;
  options.linear_solver = v.ceres_linear_solver;
  options.trust_region = v.trust_region;
  options.function_tolerance = FLAGS_compare_ceres_tolerance;
  options.parameter_tolerance = FLAGS_compare_ceres_tolerance;
  const int n = session.aligned_template().num_vertices();
  if ((v.ceres_linear_solver == ceres::DENSE_QR ||
       v.ceres_linear_solver == ceres::DENSE_NORMAL_CHOLESKY) &&
      n > CeresShellOptions::kMaxDenseVertices) {
    throw SkippedVariant("skipped: " + std::to_string(n) + " vertices > " +
                         std::to_string(CeresShellOptions::kMaxDenseVertices) +
                         " (dense Jacobian)");
  }
  Points d = Points::Zero(n, 3);
  const Stopwatch stopwatch;
  ShellProblem shell(&d);
  const ShellOperators& ops = session.shell_system()->operators();
  if (energy == ShellEnergy::kPaper) {
    shell.AddPaperShell(session.shell_system()->PaperOperator(problem.k.ks, problem.k.kb));
  } else {
    shell.AddStretch(session.aligned_template().positions, session.aligned_template().triangles,
                     problem.k.ks);
    shell.AddBend(ops.cotangent, ops.mass, problem.k.kb);
  }
  shell.AddFit(problem.targets, problem.weights, problem.k.kc, nullptr);
  const ceres::Solver::Summary summary = shell.Solve(options);
  row->seconds = stopwatch.Seconds();
  row->iterations = summary.num_successful_steps + summary.num_unsuccessful_steps;
  VLOG(1) << v.name << ":\n" << summary.FullReport();
  if (!summary.IsSolutionUsable()) {
    throw std::runtime_error("Ceres found no usable solution: " + summary.BriefReport());
  }
  return d;
}

Row BaseRow(const Variant& v, const ShellFitOptions& base) {
  Row row;
  row.variant = v.name;
  row.solver = FitSolverName(v.solver);
  row.linear_solver = v.solver == FitSolver::kCeres ? CeresName(v.ceres_linear_solver)
                      : v.linear                    ? ShellLinearSolverName(v.backend)
                                 : ShellLinearSolverName(base.shell.linear_solver);
  row.energy = ShellEnergyName(v.energy);
  row.loss = v.loss;
  return row;
}

// Runs `work`, turning an exception into the row's status so that the table goes on.
void Guarded(Row* row, const std::function<void()>& work) {
  try {
    work();
  } catch (const SkippedVariant& skipped) {
    row->status = skipped.what();
  } catch (const std::exception& e) {
    row->status = std::string("failed: ") + e.what();
  }
}

std::string Cell(double value) {
  if (!std::isfinite(value)) return "";
  char text[32];
  std::snprintf(text, sizeof(text), "%.10g", value);
  return text;
}

std::string CsvField(const std::string& text) {
  if (text.find_first_of(",\"\n") == std::string::npos) return text;
  std::string quoted = "\"";
  for (char c : text) quoted += c == '"' ? std::string("\"\"") : std::string(1, c);
  return quoted + "\"";
}

std::string Csv(const std::vector<Row>& rows) {
  std::string csv =
      "variant,solver,linear_solver,energy,loss,seconds,iterations,final_energy,"
      "max_rel_diff_vs_reference,mean_abs_diff_vs_reference,gt_mean_error,gt_p95_error,status\n";
  for (const Row& r : rows) {
    const std::vector<std::string> fields = {r.variant,
                                             r.solver,
                                             r.linear_solver,
                                             r.energy,
                                             r.loss,
                                             Cell(r.seconds),
                                             r.iterations >= 0 ? std::to_string(r.iterations) : "",
                                             Cell(r.final_energy),
                                             Cell(r.max_rel_diff),
                                             Cell(r.mean_abs_diff),
                                             Cell(r.gt_mean),
                                             Cell(r.gt_p95),
                                             r.status};
    for (size_t k = 0; k < fields.size(); ++k) csv += (k ? "," : "") + CsvField(fields[k]);
    csv += "\n";
  }
  return csv;
}

std::string Printed(double value, const char* format) {
  if (!std::isfinite(value)) return "-";
  char text[32];
  std::snprintf(text, sizeof(text), format, value);
  return text;
}

void PrintTable(const std::vector<Row>& rows) {
  std::printf("%-36s %-11s %-22s %-11s %-8s %8s %6s %12s %12s %12s %9s %9s  %s\n", "variant",
              "solver", "linear_solver", "energy", "loss", "seconds", "iters", "final_energy",
              "max_rel_diff", "mean_abs_dif", "gt_mean", "gt_p95", "status");
  for (const Row& r : rows) {
    std::printf("%-36s %-11s %-22s %-11s %-8s %8s %6s %12s %12s %12s %9s %9s  %s\n",
                r.variant.c_str(), r.solver.c_str(), r.linear_solver.c_str(), r.energy.c_str(),
                r.loss.c_str(), Printed(r.seconds, "%.3f").c_str(),
                r.iterations >= 0 ? std::to_string(r.iterations).c_str() : "-",
                Printed(r.final_energy, "%.6g").c_str(), Printed(r.max_rel_diff, "%.3g").c_str(),
                Printed(r.mean_abs_diff, "%.3g").c_str(), Printed(r.gt_mean, "%.4f").c_str(),
                Printed(r.gt_p95, "%.4f").c_str(), r.status.c_str());
  }
}

int RunCompare(const std::vector<std::string>& positional) {
  if (!positional.empty())
    ThrowExpected("facefit compare", "flags only", "'" + positional[0] + "'");
  if (FLAGS_template.empty()) ThrowExpected("--template", "a template mesh path", "nothing");
  if (FLAGS_scan.empty()) ThrowExpected("--scan", "a scan mesh path", "nothing");
  std::vector<std::string> inputs = {FLAGS_template, FLAGS_scan};
  if (!FLAGS_transform.empty()) inputs.push_back(FLAGS_transform);
  if (!FLAGS_ground_truth.empty()) inputs.push_back(FLAGS_ground_truth);
  if (!FLAGS_out_csv.empty()) CheckOutputIsNotInput(FLAGS_out_csv, inputs);

  if (!(FLAGS_compare_ceres_tolerance > 0.0 && FLAGS_compare_ceres_tolerance < 1.0)) {
    ThrowExpected("--compare_ceres_tolerance", "a number in (0, 1)",
                  std::to_string(FLAGS_compare_ceres_tolerance));
  }
  ShellFitOptions base = ShellFitOptionsFromFlags();
  // The reference is the plain closed form with CHOLMOD; variants change one thing from it.
  base.solver = FitSolver::kClosedForm;
  base.shell.linear_solver = ShellLinearSolver::kCholmodSupernodal;
  // Every iteration solved exactly, as Ceres does, so that the fit rows differ by their solver
  // alone (a kept factor's CG steps would differ from both).
  base.factor_reuse.max_ratio = 1.0;
  const std::string base_loss = base.loss;
  base.loss = "none";
  const std::vector<Variant> variants = ParseVariants(FLAGS_variants, base);
  if (base_loss != "none") {
    std::printf("note: --fit_loss=%s ignored; losses are variants (fit_%s)\n", base_loss.c_str(),
                base_loss.c_str());
  }
  const SicpOptions sicp_options = SicpOptionsFromFlags();

  const Mesh template_mesh = ReadMesh(FLAGS_template);
  const Mesh scan = ReadMesh(FLAGS_scan);
  if (scan.num_triangles() == 0) ThrowExpected("--scan", "a triangle mesh", "no triangles");
  Points truth;
  if (!FLAGS_ground_truth.empty()) {
    truth = ReadMesh(FLAGS_ground_truth).positions;
    if (truth.rows() != template_mesh.num_vertices()) {
      ThrowExpected("--ground_truth",
                    std::to_string(template_mesh.num_vertices()) + " vertices (the template's)",
                    std::to_string(truth.rows()));
    }
  }
  std::printf("facefit compare: template %s (%d vertices), scan %s (%d vertices)\n",
              FLAGS_template.c_str(), template_mesh.num_vertices(), FLAGS_scan.c_str(),
              scan.num_vertices());

  Sim3 scan_from_template;
  if (!FLAGS_transform.empty()) {
    scan_from_template = ReadSim3Json(FLAGS_transform);
    std::printf("alignment: from %s (scale %.6g)\n", FLAGS_transform.c_str(),
                scan_from_template.scale);
  } else {
    const AlignResult align = Align(template_mesh, scan, sicp_options);
    scan_from_template = align.scan_from_template;
    std::printf("alignment: SICP, %d iterations, scale %.6g, %.3f s%s (shared by every row)\n",
                align.iterations, scan_from_template.scale, align.seconds,
                align.converged ? "" : " (not converged)");
  }

  const SurfaceIndex scan_index(scan);
  FitSession session(template_mesh, scan_from_template, base);
  const int n = template_mesh.num_vertices();
  const Points& rest = session.aligned_template().positions;
  const double h = session.template_size();

  std::vector<Row> rows;
  const bool any_linear =
      std::any_of(variants.begin(), variants.end(), [](const Variant& v) { return v.linear; });
  const bool any_fit =
      std::any_of(variants.begin(), variants.end(), [](const Variant& v) { return !v.linear; });

  LinearProblem problem;
  Points linear_reference;
  std::unique_ptr<ShellSystem> energy_system;  // Evaluates every linear row's energy.
  Row linear_reference_row;
  if (any_linear) {
    problem.session = &session;
    problem.k = AnnealingSchedule(base.schedule).front();
    const Pairs pairs = session.FindPairs(scan_index, Points::Zero(n, 3));
    problem.targets = pairs.target - rest;
    problem.weights = pairs.weight;
    std::printf(
        "linear problem: pairs from the aligned template (%d of %d accepted), ks %g, kb %g, kc "
        "%g, %s energy; reference linear_cholmod\n",
        pairs.NumAccepted(), n, problem.k.ks, problem.k.kb, problem.k.kc,
        ShellEnergyName(base.shell.energy).c_str());
    Variant reference = ParseVariant("linear_cholmod", base);
    linear_reference_row = BaseRow(reference, base);
    linear_reference =
        SolveClosedForm(problem, reference, base.shell.energy, &linear_reference_row);
    energy_system = std::make_unique<ShellSystem>(session.shell_system()->operators(), base.shell);
    energy_system->Factorize(problem.k.ks, problem.k.kb, problem.k.kc, problem.weights);
  }
  FitResult fit_reference;
  if (any_fit) {
    std::printf(
        "fits: %d stages x %d iterations (taper %g; ks %g -> %g, kb %g -> %g, kc %g); loss scale "
        "%g of the template size %.4g; reference fit_reference\n",
        base.schedule.stages, base.schedule.iterations_per_stage, base.schedule.iteration_taper,
        base.schedule.ks_start, base.schedule.ks_end, base.schedule.kb_start, base.schedule.kb_end,
        base.schedule.kc, base.loss_scale, h);
    fit_reference = session.Fit(scan_index);
  }
  std::fflush(stdout);

  for (const Variant& v : variants) {
    Row row = BaseRow(v, base);
    Guarded(&row, [&] {
      if (v.linear) {
        if (v.name == "linear_cholmod") {
          row = linear_reference_row;
        }
        const Points d = v.name == "linear_cholmod" ? linear_reference
                         : v.solver == FitSolver::kCeres
                             ? SolveCeres(problem, v, v.energy, &row)
                             : SolveClosedForm(problem, v, v.energy, &row);
        row.final_energy = energy_system->Energy(d, problem.targets).total();
        const Difference diff = DifferenceOf(d, linear_reference);
        row.max_rel_diff = diff.max_rel;
        row.mean_abs_diff = diff.mean_abs;
        GroundTruthErrors(rest + d, truth, &row);
        row.status = v.name == "linear_cholmod"            ? "reference"
                     : diff.max_rel <= kAgreementTolerance ? "ok: agrees to 1e-6"
                                                           : "DIFFERS: max_rel_diff > 1e-6";
        return;
      }
      ShellFitOptions options = base;
      options.solver = v.solver;
      options.ceres.trust_region = v.trust_region;
      options.shell.energy = v.energy;
      options.loss = v.loss;
      options.loss_scale = v.loss_scale;
      const bool same_as_reference =
          v.solver == FitSolver::kClosedForm && v.energy == base.shell.energy && v.loss == "none";
      FitResult fit;
      if (same_as_reference) {
        fit = fit_reference;
      } else {
        fit = FitSession(template_mesh, scan_from_template, options).Fit(scan_index);
      }
      row.seconds = fit.seconds;
      row.iterations = 0;
      for (const StageReport& s : fit.stages) row.iterations += s.solver_iterations;
      row.final_energy = fit.energy;
      const Difference diff =
          DifferenceOf(fit.fitted.positions - rest, fit_reference.fitted.positions - rest);
      row.max_rel_diff = diff.max_rel;
      row.mean_abs_diff = diff.mean_abs;
      GroundTruthErrors(fit.fitted.positions, truth, &row);
      row.status = v.name == "fit_reference" ? "reference"
                   : same_as_reference       ? "ok (same options as fit_reference)"
                                             : "ok";
    });
    rows.push_back(row);
  }

  std::printf(
      "\ncolumns: seconds = the linear solve (linear_*) or the whole fit incl. setup (fit_*); "
      "iters = factorisations, CG iterations (3 columns) or Ceres steps (linear_*), reweighted "
      "solves or Ceres iterations summed over the fit (fit_*); final_energy = the linear "
      "problem's energy (linear_*) or the last stage's closest-point energy incl. the loss "
      "(fit_*), scan units^2; max_rel_diff = max_i |d_i - dref_i| / max_i |dref_i|, "
      "mean_abs_dif = mean_i |d_i - dref_i| (scan units) against the reference of the group; "
      "gt_mean/gt_p95 = vertex error vs --ground_truth (scan units)\n");
  PrintTable(rows);
  int compared = 0, agreeing = 0;
  for (const Row& r : rows) {
    if (r.solver == "ceres" && r.variant.rfind("linear_", 0) == 0 &&
        std::isfinite(r.max_rel_diff)) {
      ++compared;
      agreeing += r.max_rel_diff <= kAgreementTolerance;
    }
  }
  if (compared > 0) {
    std::printf("Ceres vs closed form on the same linear problem: %d of %d rows agree to %g\n",
                agreeing, compared, kAgreementTolerance);
  }
  if (!FLAGS_out_csv.empty()) {
    WriteFileAtomically(FLAGS_out_csv, Csv(rows));
    std::printf("wrote %s\n", FLAGS_out_csv.c_str());
  }
  return 0;
}

}  // namespace

FACEFIT_REGISTER_COMMAND(
    "compare", "Run the same fit with every solver variant side by side (one table)",
    "--template=T.obj --scan=S.ply [--ground_truth=G.ply] [--variants=LIST] [--out_csv=C.csv] "
    "[--transform=X.json]",
    {"cmd_compare.cc", "flags_fit.cc", "flags_sicp.cc", "flags_loss.cc", "template", "scan",
     "transform"},
    RunCompare);

}  // namespace facefit::app
