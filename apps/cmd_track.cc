// facefit track: one animated mesh in template topology from a 4D scan sequence (apps/track.h).

#include <gflags/gflags.h>

#include <string>
#include <vector>

#include "apps/command.h"
#include "apps/flags_common.h"
#include "apps/flags_report.h"
#include "apps/flags_track.h"
#include "apps/track.h"
#include "facefit/io/read_mesh.h"
#include "facefit/util/errors.h"

DEFINE_string(frames, "",
              "The sequence: a folder (every mesh file in it: .obj .ply .abs .abs.gz .wrl) or a "
              "quoted pattern that facefit expands (e.g. 'seq/*/scan.ply'); frames in natural "
              "name order (frame_2 before frame_10).");
DEFINE_bool(resume, false,
            "Continue an interrupted run in --out_dir after its last complete frame (the frames "
            "must be the same files). Without it, earlier frame outputs there are replaced.");

DEFINE_bool(stop_on_error, false,
            "End the run (exit 2) at the first frame that cannot be read or is in other units; "
            "by default it is reported, skipped (its index kept, no mesh) and the run goes on.");

namespace facefit::app {
namespace {

int RunTrack(const std::vector<std::string>& positional) {
  if (!positional.empty()) ThrowExpected("facefit track", "flags only", "'" + positional[0] + "'");
  if (FLAGS_template.empty()) ThrowExpected("--template", "a template mesh path", "nothing");
  if (FLAGS_frames.empty()) ThrowExpected("--frames", "a folder or a quoted pattern", "nothing");
  if (FLAGS_out_dir.empty()) ThrowExpected("--out_dir", "an output folder", "nothing");
  TrackOptions options = TrackOptionsFromFlags();
  options.resume = FLAGS_resume;
  options.stop_on_error = FLAGS_stop_on_error;
  options.report = FLAGS_report;
  options.report_options = ReportOptionsFromFlags();
  const std::vector<std::string> frames = ListFrames(FLAGS_frames);
  if (frames.empty()) {
    ThrowExpected("--frames", "a folder or pattern with mesh files",
                  "'" + FLAGS_frames + "' without any");
  }
  const Mesh template_mesh = ReadMesh(FLAGS_template);
  TrackSequence(template_mesh, FLAGS_template, frames, FLAGS_out_dir, options);
  return 0;
}

}  // namespace

FACEFIT_REGISTER_COMMAND(
    "track", "Track a 4D scan sequence: one mesh per frame in template topology, and a .glb",
    "--template=T.obj --frames=DIR_OR_'GLOB' --out_dir=D [--fps=25] [--resume] "
    "[--stop_on_error] [--report] [--track_iterations=5] [--track_rigid_iterations=10] "
    "[--rig_unit=mm] "
    "[--flagfile=configs/NAME.flags]",
    {"cmd_track.cc", "flags_track.cc", "flags_report.cc", "flags_fit.cc", "flags_sicp.cc",
     "flags_loss.cc", "rig_unit", "fps", "template", "out_dir", "template_landmarks"},
    RunTrack);

}  // namespace facefit::app
