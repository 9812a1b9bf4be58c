#include "apps/flags_track.h"

#include <cmath>
#include <string>
#include <utility>

#include "apps/flags_common.h"
#include "apps/flags_fit.h"
#include "apps/flags_sicp.h"
#include "apps/flags_transfer.h"
#include "facefit/io/landmarks.h"
#include "facefit/util/errors.h"

DEFINE_int32(track_iterations, 5,
             "Shell iterations of every frame after the first, from the previous frame's fit, "
             "in each of its --track_stages stages on average (--track_iteration_taper); >= 1.");
DEFINE_double(track_iteration_taper, 0.0,
              "Frames after the first: moves iterations from their softer stages to the stiffer "
              "ones as --iteration_taper does for a fit, in [0, 1). 0: --track_iterations in "
              "every stage.");
DEFINE_int32(track_stages, 1,
             "Stages of the shell fit of every frame after the first, in [1, 100]: from "
             "--track_stiffness_ratio times the schedule's last stiffness (--ks_end, --kb_end) "
             "down to it, geometrically, --track_iterations each. 1: one stage at the last "
             "stiffness.");
DEFINE_double(track_stiffness_ratio, 4.0,
              "With --track_stages > 1: the first stage's ks and kb over the last stage's, in "
              "[1, 1000]. The stages share one factor and all but one take conjugate-gradient "
              "steps on it (--fit_factor_reuse_cg_steps), so a ratio much above 8 solves them "
              "less exactly.");
DEFINE_bool(track_factor_updates, true,
            "Frames after the first: follow each frame's pairs by exact low-rank updates of the "
            "shell factor the frames share (true), or keep that factor as first made and take "
            "--fit_factor_reuse_cg_steps conjugate-gradient steps on it in every stage (false: "
            "about 90 ms less a whole-head frame of the ICT template, a little less exact).");
DEFINE_int32(track_rigid_iterations, 10,
             "ICP iterations of the rigid update that moves the previous fit onto each new frame "
             "before its shell iterations (>= 0; 0: none).");

DEFINE_double(track_normal_angle_deg, 0.0,
              "Frames after the first: reject a pair when the scan's normal and the vertex's "
              "differ by more than this (degrees, (0, 180]; 0: --fit_reject_normal_angle_deg).");

DEFINE_bool(track_reanchor, false,
            "Frames after the first: start from the first frame's fit (moved by the frame's "
            "pose) instead of the previous fit when it meets the frame better (re-anchoring, "
            "against drift).");

DEFINE_bool(track_predict, false,
            "Frames after the first: also try the start the last two fits' motion predicts "
            "(constant velocity, in the template's frame) and take it when it meets the frame "
            "better than the previous fit (and than the first frame's fit, re-anchoring).");

DEFINE_bool(track_rest_on_first_fit, false,
            "Frames after the first: the shell's rest shape is the first frame's fit (moved by the "
            "frame's pose) instead of the template, so the shell resists only what moved since "
            "the first frame.");

DEFINE_bool(track_realign_suspect, false,
            "Frames after the first: when the verdict calls a tracked fit suspect, align and fit "
            "the frame afresh (as the first frame) and keep that fit when its verdict is ok or it "
            "meets the frame better.");

DEFINE_double(track_velocity_weight, 0.0,
              "Frames after the first: pull every vertex toward its place in the last fit (the "
              "face in the template's frame, so not the head's motion), with this weight relative "
              "to one accepted pair (>= 0; 0: off).");
DEFINE_double(track_acceleration_weight, 0.0,
              "Frames after the first: pull every vertex toward the place the last two fits' "
              "motion predicts (constant velocity, in the template's frame), with this weight "
              "relative to one accepted pair (>= 0; 0: off).");

DECLARE_string(template_landmarks);  // cmd_fit.cc.

namespace facefit::app {

TrackOptions TrackOptionsFromFlags() {
  if (!(FLAGS_fps > 0.0 && FLAGS_fps <= 10000.0)) {
    ThrowExpected("--fps", "a frame rate in (0, 10000]", std::to_string(FLAGS_fps));
  }
  if (FLAGS_track_iterations < 1) {
    ThrowExpected("--track_iterations", ">= 1", std::to_string(FLAGS_track_iterations));
  }
  if (!(FLAGS_track_stages >= 1 && FLAGS_track_stages <= 100)) {
    ThrowExpected("--track_stages", "a number of stages in [1, 100]",
                  std::to_string(FLAGS_track_stages));
  }
  if (!(FLAGS_track_stiffness_ratio >= 1.0 && FLAGS_track_stiffness_ratio <= 1000.0)) {
    ThrowExpected("--track_stiffness_ratio", "a ratio in [1, 1000]",
                  std::to_string(FLAGS_track_stiffness_ratio));
  }
  if (!(FLAGS_track_iteration_taper >= 0.0 && FLAGS_track_iteration_taper < 1.0)) {
    ThrowExpected("--track_iteration_taper", "a value in [0, 1)",
                  std::to_string(FLAGS_track_iteration_taper));
  }
  if (FLAGS_track_rigid_iterations < 0) {
    ThrowExpected("--track_rigid_iterations", ">= 0", std::to_string(FLAGS_track_rigid_iterations));
  }
  for (const auto& [flag, value] :
       {std::pair{"--track_velocity_weight", FLAGS_track_velocity_weight},
        {"--track_acceleration_weight", FLAGS_track_acceleration_weight}}) {
    if (!(value >= 0.0 && std::isfinite(value))) {
      ThrowExpected(flag, "a finite weight >= 0", std::to_string(value));
    }
  }
  TrackOptions options;
  options.first.fit = ShellFitOptionsFromFlags();
  options.first.sicp = SicpOptionsFromFlags();
  options.first.refine = PoseRefineOptionsFromFlags();
  // first.stretched_rest stays false (--stretched_rest is not read): every frame's rest shape is
  // the template under the frame's similarity, the pose a frame record keeps, so a resumed run
  // has the same rest shapes and frame 0's fit and the frames after it pull towards one shape.
  options.next = options.first.fit;
  // A short annealing per frame: a stiffer first stage moves a region (the lips, the chin) with
  // its surroundings before the last stage fits its detail (README, "Tracking 4D sequences").
  const double ratio = FLAGS_track_stages > 1 ? FLAGS_track_stiffness_ratio : 1.0;
  ScheduleOptions& schedule = options.next.schedule;
  schedule.ks_start = ratio * schedule.ks_end;
  schedule.kb_start = ratio * schedule.kb_end;
  schedule.stages = FLAGS_track_stages;
  schedule.iterations_per_stage = FLAGS_track_iterations;
  schedule.iteration_taper = FLAGS_track_iteration_taper;
  // One factor for every frame, of the stiffness it was first made at (the first stage's on a
  // fresh system; the last's on the template's, which frame 0's fit leaves there): it follows
  // the pairs by exact low-rank updates (--track_factor_updates), and the other stages
  // precondition CG steps with it.
  options.next.factor_reuse.max_ratio = ratio;
  options.next.factor_reuse.update_own = FLAGS_track_factor_updates;
  if (FLAGS_track_normal_angle_deg != 0.0) {
    if (!(FLAGS_track_normal_angle_deg > 0.0 && FLAGS_track_normal_angle_deg <= 180.0)) {
      ThrowExpected("--track_normal_angle_deg", "0 or an angle in (0, 180] degrees",
                    std::to_string(FLAGS_track_normal_angle_deg));
    }
    options.next.max_normal_angle_deg = FLAGS_track_normal_angle_deg;
  }
  options.rigid_iterations = FLAGS_track_rigid_iterations;
  options.reanchor = FLAGS_track_reanchor;
  options.predict = FLAGS_track_predict;
  options.rest_on_first_fit = FLAGS_track_rest_on_first_fit;
  options.realign_suspect = FLAGS_track_realign_suspect;
  if (!FLAGS_template_landmarks.empty()) {
    options.template_landmarks = ReadVertexIndexList(FLAGS_template_landmarks);
  }
  options.velocity_weight = FLAGS_track_velocity_weight;
  options.acceleration_weight = FLAGS_track_acceleration_weight;
  options.fps = FLAGS_fps;
  options.metres_per_unit = RigMetresPerUnitFromFlags();
  return options;
}

}  // namespace facefit::app
