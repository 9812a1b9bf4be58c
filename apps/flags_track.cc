#include "apps/flags_track.h"

#include <string>

#include "apps/flags_common.h"
#include "apps/flags_fit.h"
#include "apps/flags_sicp.h"
#include "apps/flags_transfer.h"
#include "facefit/util/errors.h"

DEFINE_int32(track_iterations, 5,
             "Shell iterations of every frame after the first, from the previous frame's fit, "
             "at the schedule's last stiffness (--ks_end, --kb_end, --kc); >= 1.");
DEFINE_int32(track_rigid_iterations, 10,
             "ICP iterations of the rigid update that moves the previous fit onto each new frame "
             "before its shell iterations (>= 0; 0: none).");

DEFINE_bool(track_reanchor, false,
            "Frames after the first: start from the first frame's fit (moved by the frame's "
            "pose) instead of the previous fit when it meets the frame better (re-anchoring, "
            "against drift).");

DEFINE_bool(track_realign_suspect, false,
            "Frames after the first: when the verdict calls a tracked fit suspect, align and fit "
            "the frame afresh (as the first frame) and keep that fit when its verdict is ok or it "
            "meets the frame better.");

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
  TrackOptions options;
  options.first.fit = ShellFitOptionsFromFlags();
  options.first.sicp = SicpOptionsFromFlags();
  options.first.refine = PoseRefineOptionsFromFlags();
  options.next = options.first.fit;
  options.next.schedule.ks_start = options.next.schedule.ks_end;
  options.next.schedule.kb_start = options.next.schedule.kb_end;
  options.next.schedule.stages = 1;
  options.next.schedule.iterations_per_stage = FLAGS_track_iterations;
  options.rigid_iterations = FLAGS_track_rigid_iterations;
  options.reanchor = FLAGS_track_reanchor;
  options.realign_suspect = FLAGS_track_realign_suspect;
  options.fps = FLAGS_fps;
  options.metres_per_unit = RigMetresPerUnitFromFlags();
  return options;
}

}  // namespace facefit::app
