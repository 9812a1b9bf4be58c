// facefit bench-transfer: deformation transfer (method.md section 4) measured three ways.
//   exactness  ICT's 57 expressions carried onto ICT's own neutral, and onto copies of it turned,
//              moved and scaled by 1e-3 and 1e3 (a cm template onto an m or a um target): every
//              expression must come back as the same similarity of itself. Also the Ceres twin on
//              one expression against the closed form.
//   speed      setup (terms, assembly, factorisation) and all 57 expressions, the median of
//              --bench_transfer_repeats runs, and expressions per second; the Ceres twin's time
//              for one expression as the baseline of the same run.
//   heads      ground truth from the shared ict-head folder: a person (synth/head_case.h without
//              expressions) is scanned and fitted from facefit's own alignment with the fit
//              flags; every expression is transferred onto the fit and compared with the same
//              person wearing that expression (the head model's expression offsets on the
//              person, through the scan's similarity). Reported per head: the neutral fit's mean
//              and p95 vertex error, the transferred expressions' (mean over the expressions),
//              what transfer adds (expression error minus neutral error, mean and worst
//              expression), and the same transfer onto the true neutral (the method's own error,
//              without the fit's). Errors in mm over all 9409 template vertices.

#include <gflags/gflags.h>
#include <glog/logging.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "apps/command.h"
#include "apps/flags_common.h"
#include "apps/flags_fit.h"
#include "apps/flags_sicp.h"
#include "apps/flags_transfer.h"
#include "facefit/io/read_mesh.h"
#include "facefit/pipeline/align.h"
#include "facefit/pipeline/expressions.h"
#include "facefit/pipeline/fit.h"
#include "facefit/pipeline/pose_refine.h"
#include "facefit/synth/head_case.h"
#include "facefit/util/errors.h"
#include "facefit/util/stopwatch.h"
#include "solvers/ceres/transfer_problem.h"
#include "solvers/closed_form/deformation_transfer.h"
#include "solvers/closed_form/umeyama.h"

DEFINE_string(bench_transfer_data_dir, "../shared/data",
              "Folder holding ict-face/ (template and expressions) and ict-head/ (people).");
DEFINE_int32(bench_transfer_heads, 8, "People of the heads section (>= 0; 0 skips it).");
DEFINE_int32(bench_transfer_repeats, 3, "Runs of the speed section; the median is reported (>= 1).");
DEFINE_string(bench_transfer_ceres_expression, "jawOpen",
              "The expression the Ceres twin solves (a file stem of ict-face/expressions).");

namespace facefit::app {
namespace {

constexpr double kAddedBoundMm = 0.3;  // The goal for what transfer adds.

std::string DataPath(const std::string& relative) {
  return DataPathIn(FLAGS_bench_transfer_data_dir, "--bench_transfer_data_dir", relative);
}

double Diagonal(const Points& points) {
  return (points.colwise().maxCoeff() - points.colwise().minCoeff()).norm();
}

double MaxVertexError(const Points& a, const Points& b) {
  return (a - b).rowwise().norm().maxCoeff();
}

struct ErrorStats {
  double mean = 0.0;
  double p95 = 0.0;
};

ErrorStats ErrorsMm(const Points& a, const Points& b, double mm_per_unit) {
  std::vector<double> e(a.rows());
  for (int i = 0; i < a.rows(); ++i) e[i] = (a.row(i) - b.row(i)).norm() * mm_per_unit;
  ErrorStats stats;
  for (const double v : e) stats.mean += v / e.size();
  std::sort(e.begin(), e.end());
  stats.p95 = e[static_cast<size_t>(0.95 * (e.size() - 1))];
  return stats;
}

double Median(std::vector<double> values) {
  std::sort(values.begin(), values.end());
  return values[values.size() / 2];
}

Sim3 TurnMoveScale(double scale) {
  Sim3 sim;
  sim.scale = scale;
  sim.rotation = Eigen::AngleAxisd(0.6, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  sim.translation = Eigen::Vector3d(40.0, -25.0, 310.0) * scale;
  return sim;
}

void Exactness(const Mesh& neutral, const ExpressionSet& set) {
  std::printf("## Exactness: %zu expressions onto the source neutral and its similarities\n\n",
              set.shapes.size());
  std::printf("| target | max vertex error / target diagonal | setup s | transfer s |\n");
  std::printf("|---|---|---|---|\n");
  const DeformationTransferOptions options = TransferOptionsFromFlags();
  for (const double scale : {0.0, 1e-3, 1e3}) {
    const Sim3 sim = scale == 0.0 ? Sim3::Identity() : TurnMoveScale(scale);
    Mesh target = neutral;
    target.positions = sim.Apply(neutral.positions);
    const TransferRun run = TransferExpressions(neutral, set, target, options);
    double worst = 0.0;
    for (size_t e = 0; e < set.shapes.size(); ++e) {
      worst = std::max(worst, MaxVertexError(run.shapes[e], sim.Apply(set.shapes[e])));
    }
    std::printf("| %s | %.2e | %.3f | %.3f |\n",
                scale == 0.0 ? "the source neutral"
                             : (std::string("turned 34 deg, moved, scaled by ") +
                                (scale < 1 ? "1e-3" : "1e3"))
                                   .c_str(),
                worst / Diagonal(target.positions), run.setup_seconds, run.transfer_seconds);
  }
  std::printf("\n");
}

void Speed(const Mesh& neutral, const ExpressionSet& set) {
  const DeformationTransferOptions options = TransferOptionsFromFlags();
  // The target: the neutral with a smooth bulge, so the solve is not the trivial one.
  Mesh target = neutral;
  const Eigen::Vector3d center = neutral.positions.colwise().mean();
  const double size = Diagonal(neutral.positions);
  for (int i = 0; i < target.num_vertices(); ++i) {
    const double r = (neutral.positions.row(i).transpose() - center).norm() / size;
    target.positions(i, 2) += 0.03 * size * std::exp(-20.0 * r * r);
  }
  std::vector<double> setup, transfer;
  for (int k = 0; k < std::max(1, FLAGS_bench_transfer_repeats); ++k) {
    const TransferRun run = TransferExpressions(neutral, set, target, options);
    setup.push_back(run.setup_seconds);
    transfer.push_back(run.transfer_seconds);
  }
  const double per_expression = Median(transfer) / set.shapes.size();

  // The Ceres twin on one expression, as this run's baseline.
  int which = 0;
  for (size_t e = 0; e < set.names.size(); ++e) {
    if (set.names[e] == FLAGS_bench_transfer_ceres_expression) which = static_cast<int>(e);
  }
  const DeformationTransfer closed(neutral, target, options);
  Points closed_fourth;
  const Points closed_vertices = closed.Transfer(set.shapes[which], &closed_fourth);
  const TransferTerms& terms = closed.terms();
  CeresTransferInput input;
  input.triangles = terms.triangles;
  input.kept = terms.kept;
  input.operators = terms.operators;
  input.weights = terms.weights;
  input.gradients = TargetGradients(terms, neutral.positions, set.shapes[which]);
  input.anchors = terms.anchors;
  input.start = target.positions;
  const Stopwatch stopwatch;
  Points ceres_vertices, ceres_fourth;
  const ceres::Solver::Summary summary = SolveTransferCeres(input, &ceres_vertices, &ceres_fourth);
  PlaceComponents(terms, target.positions, neutral.positions, set.shapes[which], &ceres_vertices);
  const double ceres_seconds = stopwatch.Seconds();
  const double closed_energy = TransferEnergy(terms, input.gradients, closed_vertices, closed_fourth);

  std::printf("## Speed: %d vertices, %zu expressions, median of %zu runs\n\n",
              neutral.num_vertices(), set.shapes.size(), transfer.size());
  std::printf("| step | seconds | per expression ms | expressions/s |\n|---|---|---|---|\n");
  std::printf("| setup (terms, assembly, factorisation) | %.4f | | |\n", Median(setup));
  std::printf("| %zu expressions, closed form | %.4f | %.2f | %.0f |\n", set.shapes.size(),
              Median(transfer), 1e3 * per_expression, 1.0 / per_expression);
  std::printf("| 1 expression (%s), Ceres twin | %.4f | %.1f | %.1f |\n\n",
              set.names[which].c_str(), ceres_seconds, 1e3 * ceres_seconds, 1.0 / ceres_seconds);
  std::printf(
      "Closed form %.0fx faster per expression than the Ceres twin; the twin's energy %.6g "
      "against the closed form's %.6g (relative difference %.1e), vertices within %.1e of the "
      "diagonal; %d Ceres iterations.\n\n",
      ceres_seconds / per_expression, 2.0 * summary.final_cost, closed_energy,
      std::abs(2.0 * summary.final_cost - closed_energy) / std::max(closed_energy, 1e-300),
      MaxVertexError(ceres_vertices, closed_vertices) / Diagonal(target.positions),
      static_cast<int>(summary.iterations.size()));
}

void Heads(const Mesh& neutral, const ExpressionSet& set) {
  const HeadModel model = ReadHeadModel(DataPath("ict-head"));
  // The template's expressions are the head model's offsets on the template's vertices.
  const std::vector<std::string>& names = model.expression_names;
  std::vector<int> head_expression(set.names.size(), -1);
  double worst_mismatch = 0.0;
  for (size_t e = 0; e < set.names.size(); ++e) {
    const auto it = std::find(names.begin(), names.end(), set.names[e]);
    if (it == names.end()) ThrowExpected("ict-head/expression_names.txt", set.names[e], "no such name");
    head_expression[e] = static_cast<int>(it - names.begin());
    const Points offset = model.expressions[head_expression[e]].topRows(neutral.num_vertices());
    worst_mismatch = std::max(worst_mismatch, MaxVertexError(set.shapes[e] - neutral.positions, offset));
  }
  HeadCaseOptions head_options;
  head_options.expression_probability = 0.0;
  const ShellFitOptions fit_options = ShellFitOptionsFromFlags();
  const SicpOptions sicp_options = SicpOptionsFromFlags();
  const PoseRefineOptions refine_options = PoseRefineOptionsFromFlags();
  const DeformationTransferOptions transfer_options = TransferOptionsFromFlags();

  std::printf("## Heads: %d people of ict-head scanned neutral, fitted, %zu expressions "
              "transferred (template expressions vs the head model's offsets: max %.1e cm apart)\n\n",
              FLAGS_bench_transfer_heads, set.shapes.size(), worst_mismatch);
  std::printf("| head | unit | neutral fit mean / p95 mm | transferred mean / p95 mm | added: mean "
              "/ worst expression mm | expressions adding > %.1f mm | onto the true neutral: mean / "
              "worst expression mm | transfer s |\n", kAddedBoundMm);
  std::printf("|---|---|---|---|---|---|---|---|\n");
  std::vector<double> added_means, added_worsts, oracle_worsts;
  int expressions_over = 0;
  for (int k = 0; k < FLAGS_bench_transfer_heads; ++k) {
    const HeadCase head = MakeHeadCase(model, neutral, 500 + k, head_options);
    const ScanCase& scan_case = head.scan_case;
    const double mm_per_unit = scan_case.unit == "mm" ? 1.0 : scan_case.unit == "cm" ? 10.0 : 1000.0;
    const Points& truth = scan_case.ground_truth.positions;
    const int n = neutral.num_vertices();
    // The scan's similarity of the person (exact: the truth is a similarity of the head).
    Sim3 scan_from_head;
    CHECK(EstimateSimilarityPointToPoint(head.head.topRows(n), truth, Eigen::VectorXd::Ones(n),
                                         ScaleBounds(), true, &scan_from_head));
    CHECK_LT(MaxVertexError(scan_from_head.Apply(head.head.topRows(n)), truth),
             1e-9 * Diagonal(truth));

    const AlignResult align = Align(neutral, scan_case.scan, sicp_options);
    const RefinedFitResult fitted =
        RefineAndFit(neutral, scan_case.scan, align.scan_from_template, fit_options, refine_options);
    const Mesh& fit = fitted.fit.fitted;
    const ErrorStats neutral_error = ErrorsMm(fit.positions, truth, mm_per_unit);
    const TransferRun run = TransferExpressions(neutral, set, fit, transfer_options);
    Mesh true_neutral = neutral;
    true_neutral.positions = truth;
    const TransferRun oracle = TransferExpressions(neutral, set, true_neutral, transfer_options);

    ErrorStats transferred;
    double added_sum = 0.0, added_worst = -1e300, oracle_sum = 0.0, oracle_worst = -1e300;
    std::string worst_name;
    int over = 0;
    for (size_t e = 0; e < set.shapes.size(); ++e) {
      const Points offset = model.expressions[head_expression[e]].topRows(n) *
                            head.axis_scale.asDiagonal();
      const Points wearing = scan_from_head.Apply(head.head.topRows(n) + offset);
      const ErrorStats error = ErrorsMm(run.shapes[e], wearing, mm_per_unit);
      transferred.mean += error.mean / set.shapes.size();
      transferred.p95 += error.p95 / set.shapes.size();
      added_sum += error.mean - neutral_error.mean;
      if (error.mean - neutral_error.mean > added_worst) {
        added_worst = error.mean - neutral_error.mean;
        worst_name = set.names[e];
      }
      if (error.mean - neutral_error.mean > kAddedBoundMm) ++over;
      const double oracle_error = ErrorsMm(oracle.shapes[e], wearing, mm_per_unit).mean;
      oracle_sum += oracle_error;
      oracle_worst = std::max(oracle_worst, oracle_error);
    }
    const double added_mean = added_sum / set.shapes.size();
    added_means.push_back(added_mean);
    added_worsts.push_back(added_worst);
    oracle_worsts.push_back(oracle_worst);
    expressions_over += over;
    std::printf("| head_%d | %s | %.3f / %.3f | %.3f / %.3f | %+.3f / %+.3f (%s) | %d | %.3f / %.3f | %.3f |\n",
                k, scan_case.unit.c_str(), neutral_error.mean, neutral_error.p95, transferred.mean,
                transferred.p95, added_mean, added_worst, worst_name.c_str(), over,
                oracle_sum / set.shapes.size(), oracle_worst, run.transfer_seconds);
    std::fflush(stdout);
  }
  if (!added_means.empty()) {
    std::printf(
        "\nWhat transfer adds to the neutral fit's mean error (mean over the expressions): median "
        "over heads %+.3f mm, worst head %+.3f mm; worst single expression %+.3f mm; %d of %zu "
        "(head, expression) pairs add more than %.1f mm. Onto the true neutral (the method against "
        "the model's additive offsets, no fit error), worst expression %.3f mm.\n\n",
        Median(added_means), *std::max_element(added_means.begin(), added_means.end()),
        *std::max_element(added_worsts.begin(), added_worsts.end()), expressions_over,
        added_means.size() * set.shapes.size(), kAddedBoundMm,
        *std::max_element(oracle_worsts.begin(), oracle_worsts.end()));
  }
}

int RunBenchTransfer(const std::vector<std::string>& positional) {
  if (!positional.empty()) ThrowExpected("facefit bench-transfer", "flags only", "'" + positional[0] + "'");
  if (FLAGS_bench_transfer_heads < 0) {
    ThrowExpected("--bench_transfer_heads", ">= 0", std::to_string(FLAGS_bench_transfer_heads));
  }
  if (FLAGS_bench_transfer_repeats < 1) {
    ThrowExpected("--bench_transfer_repeats", ">= 1", std::to_string(FLAGS_bench_transfer_repeats));
  }
  const std::string neutral_path = DataPath("ict-face/neutral.obj");
  const Mesh neutral = ReadMesh(neutral_path);
  const ExpressionSet set =
      ReadExpressions(ExpressionFiles(DataPath("ict-face/expressions")), neutral, neutral_path);
  std::printf("# bench-transfer: ICT face template, %d vertices, %d triangles, %zu expressions\n\n",
              neutral.num_vertices(), neutral.num_triangles(), set.shapes.size());
  Exactness(neutral, set);
  Speed(neutral, set);
  if (FLAGS_bench_transfer_heads > 0) Heads(neutral, set);
  return 0;
}

}  // namespace

FACEFIT_REGISTER_COMMAND(
    "bench-transfer",
    "Benchmark expression transfer: exactness, speed, and accuracy on whole heads",
    "[--bench_transfer_heads=8] [--bench_transfer_data_dir=../shared/data]",
    {"cmd_bench_transfer.cc", "flags_transfer.cc", "flags_fit.cc", "flags_sicp.cc",
     "flags_loss.cc"},
    RunBenchTransfer);

}  // namespace facefit::app
