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
             "at the schedule's last stiffness (--ks_end, --kb_end, --kc); >= 1.");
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
  options.next.schedule.ks_start = options.next.schedule.ks_end;
  options.next.schedule.kb_start = options.next.schedule.kb_end;
  options.next.schedule.stages = 1;
  options.next.schedule.iterations_per_stage = FLAGS_track_iterations;
  // One stiffness for every frame: the factor follows the pairs by exact low-rank updates.
  options.next.factor_reuse.max_ratio = 1.0;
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
