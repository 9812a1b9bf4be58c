#pragma once
// Tracking a 4D scan sequence (method.md section 5), shared by `facefit track` and
// `facefit bench-track`. The first readable frame is aligned and fitted in full; every later
// frame starts from the previous fit, moved onto the new frame by a short rigid ICP (head motion
// stays motion, not deformation), and is fitted by a few shell iterations at the schedule's last
// stiffness on the first frame's shell system. Frames that fail to read, or come in other units,
// are reported and skipped (the next frame starts from the last fitted one).
//
// Outputs in `out_dir`: frame_NNNNN.obj (template topology; frame and units of the frame) and
// frame_NNNNN.json per frame (written as each frame ends, so a run can resume), metrics.json (all
// frames) and sequence.glb (the first fit with one morph target per frame, animated at fps);
// with TrackOptions::report, report/index.html and report/viewer.html.

#include <string>
#include <vector>

#include "apps/scan_fit.h"
#include "facefit/mesh/mesh.h"
#include "facefit/render/report.h"

namespace facefit::app {

struct TrackOptions {
  // The first frame's alignment and fit (the `fit` flags).
  ScanFitOptions first;
  // Every later frame's fit: first.fit with one stage at the last stage's coefficients (and the
  // normal test of --track_normal_angle_deg when set).
  ShellFitOptions next;
  // Rounds of the rigid update (point-to-plane ICP of the previous fit onto the frame, the fit's
  // pair rules); 0 skips it.
  int rigid_iterations = 10;
  // Re-anchoring: start each frame from the first frame's fit (under the frame's pose) instead of
  // the previous fit when its closest-point misfit on the frame is lower. Default false.
  bool reanchor = false;
  // Prediction: the place the last two fits' motion predicts (constant velocity, in the template's
  // frame, under the frame's pose) is a third start, taken when its closest-point misfit on the
  // frame is the lowest of the starts. A face in motion moves along its own surface (an opening
  // jaw slides the chin down itself), where closest points see little, so a fit that starts
  // where the last frame was falls behind. Default false.
  bool predict = false;
  // The shell's rest shape of frames after the first: the first frame's fit (under the frame's
  // pose) instead of the template, so that the shell holds each frame to that face and measures
  // only what moved since, not the person's difference from the template (its operators are built
  // once, on the first tracked frame). Default false.
  bool rest_on_first_fit = false;
  // A frame whose tracked fit the verdict calls suspect, or that cannot be fitted from the
  // previous fit at all (a jump the rigid update cannot follow, a cut in the recording), is
  // aligned and fitted afresh, as the first frame is; the fresh fit is kept when the tracked one
  // failed, when its verdict is ok, or when both are suspect and it meets the frame better
  // (lower RMS over at least as many accepted pairs). Default false.
  bool realign_suspect = false;
  // Temporal smoothness of frames after the first, relative to one accepted pair (>= 0; 0 off):
  // every vertex is pulled toward its place in the last fit (velocity) and toward the place the
  // last two fits' motion predicts (acceleration), both in the template's frame, so that head
  // motion is left to the rigid update. Defaults 0.
  double velocity_weight = 0.0;
  double acceleration_weight = 0.0;
  // The template's landmark vertices (e.g. ict-face/landmarks68.txt); empty: none. A frame with a
  // landmark file beside it (its path with the extension .bnd or .csv, e.g. BU-4DFE's .bnd; one
  // landmark per vertex here, in this order) is fitted with them as soft constraints at
  // first.fit.landmark_weight, and the first frame's alignment starts from their similarity.
  std::vector<int> template_landmarks;
  double fps = 25.0;               // Of the glb's animation, > 0.
  double metres_per_unit = 0.001;  // The glb's scale.
  bool resume = false;             // Continue after the last complete frame in out_dir.
  bool stop_on_error = false;      // A frame that cannot be fitted ends the run (InputError).
  // Also write out_dir/report/: index.html (per-frame RMS, accepted fraction and times, the
  // frame table) and viewer.html (the tracked face playing at fps, over the first frame's scan).
  bool report = false;
  ReportOptions report_options;
};

// The frames named by `spec`: every mesh file of a folder, or the mesh files a pattern matches;
// natural name order.
std::vector<std::string> ListFrames(const std::string& spec);

struct TrackSummary {
  int frames = 0, fitted = 0, skipped = 0, suspect = 0;
  int resumed_at = 0;    // First frame this run fitted (0 unless resumed).
  double seconds = 0.0;  // Wall time of the frames this run fitted, loading included.
};

// Tracks `frames` into `out_dir` (created), printing a progress line per frame. Throws InputError
// when no frame could be fitted.
TrackSummary TrackSequence(const Mesh& template_mesh, const std::string& template_path,
                           const std::vector<std::string>& frames, const std::string& out_dir,
                           const TrackOptions& options);

// out_dir/frame_NNNNN.<extension> of frame k.
std::string FramePath(const std::string& out_dir, int k, const char* extension);

}  // namespace facefit::app
