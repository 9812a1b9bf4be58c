#include "apps/scan_fit.h"

#include <sys/resource.h>

#include <cstdio>

#include "apps/run_report.h"
#include "facefit/io/landmarks.h"
#include "facefit/io/transform_json.h"
#include "facefit/pipeline/figures.h"
#include "facefit/util/errors.h"

namespace facefit::app {
namespace {

void PrintReport(const FitResult& fit) {
  std::printf("fit: %s energy, %s, template size %.4g (scan units)\n", fit.energy_name.c_str(),
              fit.solver.c_str(), fit.template_size);
  std::printf("  start   rms %.4g, %.1f%% of vertices paired\n", fit.initial_rms,
              100.0 * fit.initial_accepted_fraction);
  std::printf(
      "  stage       ks       kb      kc  iters        rms  accepted      energy  seconds\n");
  for (const StageReport& s : fit.stages) {
    std::printf("  %5d %8.3f %8.3f %7.3f %6d %10.4g %8.1f%% %11.4g %8.3f\n", s.stage, s.ks, s.kb,
                s.kc, s.iterations, s.rms, 100.0 * s.accepted_fraction, s.energy, s.seconds);
  }
  std::printf(
      "  total: %d iterations, %.3f s (setup %.3f, pairs %.3f, solve %.3f); final rms "
      "%.4g, %.1f%% paired; peak memory %.0f MB\n",
      fit.iterations, fit.seconds, fit.setup_seconds, fit.pair_seconds, fit.solve_seconds, fit.rms,
      100.0 * fit.accepted_fraction, PeakMemoryMb());
}

}  // namespace

double PeakMemoryMb() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return usage.ru_maxrss / 1024.0;  // Linux reports kilobytes.
}

void UseScanLandmarks(const Mesh& template_mesh, const std::vector<int>& template_vertices,
                      const std::string& file, ScanFitOptions* options) {
  Points landmarks = ReadLandmarkPositions(file);
  if (landmarks.rows() != static_cast<Eigen::Index>(template_vertices.size())) {
    ThrowExpected(file,
                  "one landmark per template landmark vertex (" +
                      std::to_string(template_vertices.size()) + ")",
                  std::to_string(landmarks.rows()) + " landmarks");
  }
  options->landmark_start = LandmarkStart(template_mesh, template_vertices, landmarks);
  options->fit.landmark_vertices = template_vertices;
  options->fit.landmark_positions = std::move(landmarks);
}

StretchedSimilarity FitRestPose(const AlignResult& align, bool stretched_rest) {
  return stretched_rest ? align.stretched : StretchedSimilarity::FromSim3(align.scan_from_template);
}

ScanFit AlignAndFitScan(const Mesh& template_mesh, const Mesh& scan,
                        const ScanFitOptions& options) {
  ScanFit result;
  AlignResult& align = result.align;
  Sim3 scan_from_template;
  if (options.given_pose != nullptr) {
    scan_from_template = *options.given_pose;
    align.scan_from_template = scan_from_template;
    align.stretched = StretchedSimilarity::FromSim3(scan_from_template);
    align.initial_scan_from_template = scan_from_template;
    align.converged = true;  // A given pose is taken as final.
    result.alignment["source"] = options.given_pose_source;
    if (options.print) {
      std::printf("alignment: from %s (scale %.6g)\n", options.given_pose_source.c_str(),
                  scan_from_template.scale);
    }
  } else {
    align = Align(template_mesh, scan, options.sicp,
                  options.landmark_start ? &*options.landmark_start : nullptr);
    scan_from_template = align.scan_from_template;
    result.alignment = AlignResultToJson(align);
    result.alignment["source"] =
        options.landmark_start ? "sicp from the landmarks' similarity" : "sicp";
    if (options.print) {
      std::printf("alignment: SICP, %d iterations, rms %.4g, scale %.6g, %.3f s%s\n",
                  align.iterations, align.rms_history.empty() ? 0.0 : align.rms_history.back(),
                  scan_from_template.scale, align.seconds,
                  align.converged ? "" : " (not converged)");
      if (!align.warning.empty()) std::printf("alignment warning: %s\n", align.warning.c_str());
    }
  }
  const StretchedSimilarity rest_pose = FitRestPose(align, options.stretched_rest);
  result.run = RefineAndFit(template_mesh, scan, scan_from_template, options.fit, options.refine,
                            &rest_pose);
  if (options.refine.rounds > 0) {
    const PoseRefineResult& refined = result.run.refinement;
    result.alignment["before_refinement"] = Sim3ToJson(scan_from_template);
    result.alignment["refinement_rounds"] = refined.history.size();
    result.alignment["refinement_seconds"] = refined.seconds;
    scan_from_template = refined.scan_from_template;
    align.scan_from_template = scan_from_template;
    align.stretched = StretchedSimilarity::FromSim3(scan_from_template);
    if (options.print) {
      std::printf("pose refined by %zu probe fits: scale %.6g, %.3f s\n", refined.history.size(),
                  scan_from_template.scale, refined.seconds);
    }
  }
  result.alignment["scan_from_template"] = Sim3ToJson(scan_from_template);
  const Eigen::Vector3d& stretch = result.run.rest_pose.stretch;
  result.alignment["rest_shape"] = stretch.isConstant(stretch(0)) ? "similarity" : "stretched";
  if (options.print) PrintReport(result.run.fit);
  result.verdict = VerdictJson(template_mesh, align, result.run.fit, options.print);
  return result;
}

nlohmann::json ScanFitMetrics(const ScanFit& result, const ScanFitOptions& options,
                              const std::string& template_path, const std::string& scan_path,
                              const Mesh& template_mesh, const Mesh& scan) {
  const FitResult& fit = result.run.fit;
  nlohmann::json metrics = FitResultToJson(fit);
  metrics["template"] = template_path;
  metrics["scan"] = scan_path;
  metrics["template_vertices"] = template_mesh.num_vertices();
  metrics["scan_vertices"] = scan.num_vertices();
  metrics["alignment"] = result.alignment;
  metrics["verdict"] = result.verdict;
  metrics["normalization"] = ShellNormalizationName(options.fit.operators.normalization);
  metrics["factorizations"] = fit.shell_system->num_factorizations();
  metrics["factorizations_ahead"] = fit.shell_system->num_factorizations_ahead();
  metrics["factor_updates"] = fit.shell_system->num_updates();
  metrics["factor_reuses"] = fit.shell_system->num_reuses();
  metrics["peak_memory_mb"] = PeakMemoryMb();
  metrics["units"] = "lengths in scan units, energies in scan units squared, times in seconds";
  return metrics;
}

}  // namespace facefit::app
