#include "facefit/pipeline/pose_refine.h"

#include <glog/logging.h>

#include <cmath>
#include <memory>
#include <string>

#include "facefit/util/errors.h"
#include "facefit/util/stopwatch.h"
#include "solvers/closed_form/umeyama.h"

namespace facefit {

void PoseRefineOptions::Check() const {
  if (rounds < 0 || rounds > 20) {
    ThrowExpected("pose refinement rounds", "an integer in [0, 20]", std::to_string(rounds));
  }
  if (probe_stages < 1) {
    ThrowExpected("pose refinement probe stages", "an integer >= 1", std::to_string(probe_stages));
  }
  if (!(tolerance >= 0.0 && std::isfinite(tolerance))) {
    ThrowExpected("pose refinement tolerance", "a finite number >= 0", std::to_string(tolerance));
  }
}

PoseRefineResult RefinePoseByFit(const Mesh& template_mesh, const SurfaceIndex& scan_index,
                                 const Sim3& scan_from_template, const ShellFitOptions& fit_options,
                                 const PoseRefineOptions& options) {
  options.Check();
  const Stopwatch stopwatch;
  PoseRefineResult result;
  result.scan_from_template = scan_from_template;
  ShellFitOptions probe = fit_options;
  probe.schedule.stages = options.probe_stages;
  probe.solver = FitSolver::kClosedForm;
  probe.keep_stage_positions = false;
  probe.initial_positions.resize(0, 3);
  std::shared_ptr<ShellSystem> system;
  for (int round = 0; round < options.rounds; ++round) {
    FitSession session(template_mesh, result.scan_from_template, probe, system);
    system = session.shell_system();
    const FitResult fit = session.Fit(scan_index);
    Eigen::VectorXd weights(template_mesh.num_vertices());
    for (int i = 0; i < weights.size(); ++i) {
      weights(i) = fit.status[i] == PairStatus::kAccepted ? 1.0 : 0.0;
    }
    Sim3 refined = result.scan_from_template;
    if (!EstimateSimilarityPointToPoint(template_mesh.positions, fit.fitted.positions, weights,
                                        ScaleBounds(), /*estimate_scale=*/true, &refined)) {
      LOG(WARNING) << "pose refinement: degenerate accepted vertices; keeping the pose";
      break;
    }
    const double motion =
        (refined.Apply(template_mesh.positions) - result.scan_from_template.Apply(template_mesh.positions))
            .rowwise()
            .norm()
            .mean();
    result.scan_from_template = refined;
    result.history.push_back(refined);
    result.vertex_motion.push_back(motion);
    VLOG(1) << "pose refinement round " << round << ": scale " << refined.scale
            << ", mean vertex motion " << motion << " (h = " << fit.template_size << ")";
    if (motion < options.tolerance * fit.template_size) break;
  }
  if (system != nullptr) {
    VLOG(1) << "pose refinement: " << system->num_factorizations() << " factorisations ("
            << system->factorization_seconds() << " s), " << system->num_updates()
            << " factor updates (" << system->update_seconds() << " s)";
  }
  result.system = std::move(system);
  result.seconds = stopwatch.Seconds();
  return result;
}

RefinedFitResult RefineAndFit(const Mesh& template_mesh, const Mesh& scan,
                              const Sim3& scan_from_template, const ShellFitOptions& fit_options,
                              const PoseRefineOptions& options,
                              const StretchedSimilarity* rest_pose) {
  if (scan.num_triangles() == 0) ThrowExpected("scan", "a triangle mesh", "no triangles");
  const Stopwatch stopwatch;
  const auto scan_index = std::make_shared<const SurfaceIndex>(scan);
  const double index_seconds = stopwatch.Seconds();
  RefinedFitResult result;
  result.refinement =
      RefinePoseByFit(template_mesh, *scan_index, scan_from_template, fit_options, options);
  result.rest_pose = rest_pose != nullptr && result.refinement.history.empty()
                         ? *rest_pose
                         : StretchedSimilarity::FromSim3(result.refinement.scan_from_template);
  FitSession session(template_mesh, result.rest_pose, fit_options, result.refinement.system);
  result.fit = session.Fit(*scan_index);
  result.fit.scan_index = scan_index;
  result.fit.setup_seconds += index_seconds;
  result.fit.seconds += index_seconds;
  return result;
}

}  // namespace facefit
