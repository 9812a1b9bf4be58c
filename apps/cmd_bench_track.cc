// facefit bench-track: tracking accuracy, drift, jitter and speed on a 4D sequence with exact
// ground truth per frame (synth-sequence, or a whole head of the ict-head model:
// WriteHeadSequence), optionally with landmark files beside the frames, against fitting every
// frame from scratch (its own alignment and the full schedule) in the same run; or a real
// capture whose frames share one topology (--bench_track_capture), scored by its own
// correspondence.

#include <gflags/gflags.h>
#include <glog/logging.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "apps/command.h"
#include "apps/flags_common.h"
#include "apps/flags_track.h"
#include "apps/run_self.h"
#include "apps/scan_fit.h"
#include "apps/track.h"
#include "facefit/geometry/closest_point.h"
#include "facefit/io/landmarks.h"
#include "facefit/io/read_mesh.h"
#include "facefit/pipeline/align.h"
#include "facefit/synth/head_case.h"
#include "facefit/synth/random.h"
#include "facefit/util/atomic_file.h"
#include "facefit/util/errors.h"
#include "facefit/util/stopwatch.h"

DEFINE_int32(bench_track_frames, 30, "Frames of the sequence (>= 2).");
DEFINE_int32(bench_track_resolution, 2000, "Template and face model vertices (synth-template).");
DEFINE_string(bench_track_expression, "jaw_open:0:1,smile_left:0:0.8",
              "The sequence's expression ramps (synth-sequence --expression).");
DEFINE_double(bench_track_head_motion_deg, 5.0,
              "The head's motion over the sequence (synth-sequence --head_motion_deg), degrees.");
DEFINE_double(bench_track_pixel_mm, 0.7,
              "The scanner's pixel footprint, mm in (0, 100] (synth-sequence --scanner_pixel_mm): "
              "0.7 scans a whole head at 80-85k points a frame and the synthetic face at 72-77k, "
              "1.15 at about 30k.");
DEFINE_uint64(bench_track_seed, 5, "The sequence's identity and noise (synth-sequence --seed).");
DEFINE_bool(bench_track_from_scratch, true,
            "Also fit every frame from scratch, the baseline (false: tracking only, quicker).");
DEFINE_string(bench_track_head_model, "",
              "Track a whole head of the head model in this folder (the layout of the shared "
              "data's ict-head: head_neutral.obj, identity modes, expression deltas) instead of "
              "the synthetic face, with --bench_track_template (a prefix of the head) and ramps "
              "of the model's expression names (e.g. jawOpen:0:1:0,mouthSmile_L:0:0.8:0).");
DEFINE_string(bench_track_template, "",
              "With --bench_track_head_model: the template, whose vertices are the head's first "
              "ones (e.g. ict-face/neutral.obj for ict-head).");
DEFINE_string(bench_track_capture, "",
              "Track a real capture instead: its frames in this order, comma-separated mesh files "
              "of one topology (e.g. spacetime-faces' neutral.ply,smile.ply,disgust.ply,"
              "surprise.ply), with --bench_track_template; scored by how far each tracked vertex "
              "lies from where its barycentric position on the first frame moved.");
DEFINE_bool(bench_track_landmarks, false,
            "Write a landmark file beside every frame (scan.csv: the true positions of the "
            "template's landmark vertices plus --bench_track_landmark_noise_mm of noise), and "
            "track and fit from scratch with them: the synthetic template's own landmarks, or "
            "--template_landmarks (e.g. ict-face/landmarks68.txt with the head model).");
DEFINE_double(bench_track_landmark_noise_mm, 1.0,
              "With --bench_track_landmarks: standard deviation of each landmark coordinate's "
              "noise (mm, >= 0), a landmark detector's error.");
DEFINE_string(bench_track_work_dir, "",
              "Folder for the sequence and outputs (kept). Default: a temporary folder, removed.");

namespace facefit::app {
namespace {

namespace fs = std::filesystem;

double MeanError(const Points& fitted, const Points& truth) {
  return (fitted - truth).rowwise().norm().mean();
}

// RMS over vertices and interior frames of e_{k+1} - 2 e_k + e_{k-1} (e_k: #V by 3 per frame);
// 0 with fewer than three frames.
double Jitter(const std::vector<Points>& errors) {
  double sum = 0.0;
  long count = 0;
  for (size_t k = 1; k + 1 < errors.size(); ++k) {
    sum += (errors[k + 1] - 2.0 * errors[k] + errors[k - 1]).rowwise().squaredNorm().sum();
    count += errors[k].rows();
  }
  return count > 0 ? std::sqrt(sum / count) : 0.0;
}

// Mean, median and 90th percentile of `values` (not empty).
struct Spread {
  double mean = 0.0, median = 0.0, p90 = 0.0;
};
Spread SpreadOf(std::vector<double> values) {
  CHECK(!values.empty());
  Spread spread;
  for (const double v : values) spread.mean += v / values.size();
  std::sort(values.begin(), values.end());
  spread.median = values[values.size() / 2];
  spread.p90 = values[std::min(values.size() - 1, static_cast<size_t>(0.9 * values.size()))];
  return spread;
}

// A real capture whose frames share one topology has no ground truth for the template, but it
// has its own correspondence: the point at barycentric b of triangle f on the first frame is
// at b of triangle f on frame k. A template vertex that the first frame's fit put there should
// follow it. Measured on the template vertices whose closest point on the first frame is off
// its boundary and within three times the median closest-point distance (the rest of the
// template, e.g. ears and neck on a face-only capture, has no scan under it).
struct CaptureScore {
  Spread correspondence;  // |fitted vertex - its moved barycentric point|, scan units.
  double surface = 0.0;   // Mean distance of the measured vertices to the frame's surface.
};
class CaptureCorrespondence {
 public:
  CaptureCorrespondence(const Mesh& first_frame, const Points& first_fit) {
    const SurfaceIndex surface(first_frame);
    anchors_ = surface.ClosestAll(first_fit);
    std::vector<double> distances;
    for (const SurfacePoint& a : anchors_) distances.push_back(a.distance);
    const double bound = 3.0 * SpreadOf(distances).median;
    for (size_t i = 0; i < anchors_.size(); ++i) {
      if (!anchors_[i].on_boundary && anchors_[i].distance <= bound) {
        measured_.push_back(static_cast<int>(i));
      }
    }
  }
  int measured() const { return static_cast<int>(measured_.size()); }
  // `surface`: frame's index (one per frame serves every fit scored on it).
  CaptureScore Score(const Mesh& frame, const SurfaceIndex& surface, const Points& fit) const {
    std::vector<double> errors;
    CaptureScore score;
    for (const int i : measured_) {
      const SurfacePoint& a = anchors_[i];
      Eigen::Vector3d moved = Eigen::Vector3d::Zero();
      for (int c = 0; c < 3; ++c) {
        moved += a.barycentric(c) * frame.positions.row(frame.triangles(a.triangle, c)).transpose();
      }
      const Eigen::Vector3d vertex = fit.row(i).transpose();
      errors.push_back((vertex - moved).norm());
      score.surface += surface.Closest(vertex).distance / measured_.size();
    }
    score.correspondence = SpreadOf(errors);
    return score;
  }

 private:
  std::vector<SurfacePoint> anchors_;  // Per template vertex, on the first frame.
  std::vector<int> measured_;
};

// How the frames after the first are tracked, as the flags that set it.
std::string TrackedFlags(const TrackOptions& options) {
  const ScheduleOptions& schedule = options.next.schedule;
  char text[512];
  std::snprintf(text, sizeof(text),
                "--track_stages=%d, --track_iterations=%d, --track_iteration_taper=%g, "
                "--track_stiffness_ratio=%g, --track_factor_updates=%s, "
                "--track_rigid_iterations=%d, --track_reanchor=%s, --track_predict=%s, normal "
                "test %g degrees",
                schedule.stages, schedule.iterations_per_stage, schedule.iteration_taper,
                schedule.stiffness_ratio(), options.next.factor_reuse.update_own ? "true" : "false",
                options.rigid_iterations, options.reanchor ? "true" : "false",
                options.predict ? "true" : "false", options.next.max_normal_angle_deg);
  return text;
}

// bench-track --bench_track_capture: tracks the capture's frames, then fits each from scratch,
// both scored by CaptureCorrespondence against the first frame's fit.
void BenchCapture(const std::string& template_path, const TrackOptions& options,
                  const ScanFitOptions& alone_options, const fs::path& work) {
  const std::vector<std::string> frames =
      SplitList(FLAGS_bench_track_capture, "--bench_track_capture", {});
  if (frames.size() < 2) {
    ThrowExpected("--bench_track_capture", "at least two frames", std::to_string(frames.size()));
  }
  std::vector<Mesh> meshes;
  for (const std::string& frame : frames) {
    meshes.push_back(ReadMesh(frame));
    if (meshes.back().num_vertices() != meshes[0].num_vertices() ||
        meshes.back().triangles != meshes[0].triangles) {
      ThrowExpected("--bench_track_capture", "frames of one topology (those of " + frames[0] + ")",
                    frame + " with " + std::to_string(meshes.back().num_vertices()) +
                        " vertices and other triangles");
    }
  }
  const Mesh template_mesh = ReadMesh(template_path);
  const std::string out = (work / "track").string();
  const TrackSummary summary = TrackSequence(template_mesh, template_path, frames, out, options);
  std::vector<Points> tracked;
  for (size_t k = 0; k < frames.size(); ++k) {
    tracked.push_back(ReadMesh(FramePath(out, static_cast<int>(k), "obj")).positions);
  }
  const CaptureCorrespondence correspondence(meshes[0], tracked[0]);
  std::printf(
      "\nfacefit bench-track: the capture %s (%zu frames of %d vertices, one topology), "
      "%d-vertex template; tracked (%s) against a fit of every frame from scratch. "
      "Correspondence error: "
      "how far a tracked vertex lies from where its barycentric point on the first frame moved, "
      "over the %d template vertices on the first frame's surface; surface: their mean distance "
      "to the frame. Scan units.\n\n",
      FLAGS_bench_track_capture.c_str(), frames.size(), meshes[0].num_vertices(),
      template_mesh.num_vertices(), TrackedFlags(options).c_str(), correspondence.measured());
  std::printf(
      "| frame | tracked: correspondence mean | median | p90 | surface | from scratch: "
      "correspondence mean | median | p90 | surface | from scratch verdict |\n"
      "|---|---|---|---|---|---|---|---|---|---|\n");
  for (size_t k = 0; k < frames.size(); ++k) {
    const SurfaceIndex surface(meshes[k]);
    const CaptureScore track_score = correspondence.Score(meshes[k], surface, tracked[k]);
    const ScanFit alone = AlignAndFitScan(template_mesh, meshes[k], alone_options);
    const CaptureScore alone_score =
        correspondence.Score(meshes[k], surface, alone.run.fit.fitted.positions);
    std::printf("| %s | %.3f | %.3f | %.3f | %.3f | %.3f | %.3f | %.3f | %.3f | %s |\n",
                fs::path(frames[k]).filename().c_str(), track_score.correspondence.mean,
                track_score.correspondence.median, track_score.correspondence.p90,
                track_score.surface, alone_score.correspondence.mean,
                alone_score.correspondence.median, alone_score.correspondence.p90,
                alone_score.surface, alone.verdict.value("status", std::string("?")).c_str());
  }
  std::printf("\ntracked: %.2f frames/s wall (loading, pairs, solves, outputs)\n",
              summary.frames / summary.seconds);
}

int RunBenchTrack(const std::vector<std::string>& positional) {
  if (!positional.empty())
    ThrowExpected("facefit bench-track", "flags only", "'" + positional[0] + "'");
  if (FLAGS_bench_track_frames < 2) {
    ThrowExpected("--bench_track_frames", ">= 2", std::to_string(FLAGS_bench_track_frames));
  }
  if (!(FLAGS_bench_track_pixel_mm > 0.0 && FLAGS_bench_track_pixel_mm <= 100.0)) {
    ThrowExpected("--bench_track_pixel_mm", "a size in (0, 100] mm",
                  std::to_string(FLAGS_bench_track_pixel_mm));
  }
  TrackOptions options = TrackOptionsFromFlags();
  ScanFitOptions alone_options = options.first;
  alone_options.print = false;
  const bool temporary = FLAGS_bench_track_work_dir.empty();
  const fs::path work =
      temporary ? fs::temp_directory_path() / ("facefit_bench_track." + std::to_string(getpid()))
                : fs::path(FLAGS_bench_track_work_dir);
  MakeDirectories(work.string());
  const bool head = !FLAGS_bench_track_head_model.empty();
  if (FLAGS_bench_track_capture.empty() && head != !FLAGS_bench_track_template.empty()) {
    ThrowExpected("--bench_track_head_model and --bench_track_template", "both or neither",
                  head ? "no template" : "a template without a head model");
  }
  if (!FLAGS_bench_track_capture.empty()) {
    if (FLAGS_bench_track_template.empty() || head) {
      ThrowExpected("--bench_track_capture", "--bench_track_template and no head model",
                    head ? "--bench_track_head_model too" : "no template");
    }
    BenchCapture(FLAGS_bench_track_template, options, alone_options, work);
    if (temporary) fs::remove_all(work);
    return 0;
  }
  std::string template_path = (work / "template.obj").string();
  std::string source;
  if (head) {
    template_path = FLAGS_bench_track_template;
    const HeadModel model = ReadHeadModel(FLAGS_bench_track_head_model);
    const ExpressionRamps ramps = ParseExpressionRamps(
        FLAGS_bench_track_expression, "--bench_track_expression", &model.expression_names);
    HeadCaseOptions head_options;
    head_options.pixel_size_mm = FLAGS_bench_track_pixel_mm;
    WriteHeadSequence((work / "seq").string(), model, ReadMesh(template_path), ramps,
                      FLAGS_bench_track_frames, 25.0, FLAGS_bench_track_head_motion_deg,
                      FLAGS_bench_track_seed, head_options);
    source = "a head of " + FLAGS_bench_track_head_model;
  } else {
    const std::string resolution = "--resolution=" + std::to_string(FLAGS_bench_track_resolution);
    RunSelf({{"synth-template", resolution, "--out_mesh=" + template_path},
             {"synth-sequence", resolution, "--seed=" + std::to_string(FLAGS_bench_track_seed),
              "--num_frames=" + std::to_string(FLAGS_bench_track_frames),
              "--expression=" + FLAGS_bench_track_expression,
              "--head_motion_deg=" + std::to_string(FLAGS_bench_track_head_motion_deg),
              "--scanner_pixel_mm=" + std::to_string(FLAGS_bench_track_pixel_mm),
              "--out_dir=" + (work / "seq").string()}},
            1, (work / "runs.log").string());
    source = "synth-sequence";
  }
  const Mesh template_mesh = ReadMesh(template_path);
  const std::vector<std::string> frames = ListFrames((work / "seq" / "*" / "scan.ply").string());
  if (FLAGS_bench_track_landmarks) {
    if (!(FLAGS_bench_track_landmark_noise_mm >= 0.0)) {
      ThrowExpected("--bench_track_landmark_noise_mm", ">= 0",
                    std::to_string(FLAGS_bench_track_landmark_noise_mm));
    }
    if (options.template_landmarks.empty()) {
      if (head) ThrowExpected("--bench_track_landmarks", "--template_landmarks", "none");
      options.template_landmarks = ReadVertexIndexList((work / "template.landmarks.txt").string());
    }
    CheckIndicesInRange(options.template_landmarks, template_mesh.num_vertices(),
                        "--template_landmarks");
    Random random(FLAGS_bench_track_seed, 17);
    for (const std::string& frame : frames) {
      const fs::path folder = fs::path(frame).parent_path();
      const Points truth = ReadMesh((folder / "ground_truth.ply").string()).positions;
      Points landmarks(static_cast<Eigen::Index>(options.template_landmarks.size()), 3);
      for (Eigen::Index l = 0; l < landmarks.rows(); ++l) {
        for (int c = 0; c < 3; ++c) {
          landmarks(l, c) = truth(options.template_landmarks[l], c) +
                            FLAGS_bench_track_landmark_noise_mm * random.Normal();
        }
      }
      WriteLandmarkCsv((folder / "scan.csv").string(), landmarks);
    }
  }

  const std::string out = (work / "track").string();
  const TrackSummary summary = TrackSequence(template_mesh, template_path, frames, out, options);
  std::printf("\n");

  std::printf(
      "facefit bench-track: %zu frames of %s, --expression=%s "
      "--head_motion_deg=%g --seed=%llu --pixel_mm=%g, %d-vertex template; tracked "
      "(%s, --track_velocity_weight=%g, --track_acceleration_weight=%g%s) against a fit of "
      "every frame "
      "from scratch (its own alignment, full schedule)\n\n",
      frames.size(), source.c_str(), FLAGS_bench_track_expression.c_str(),
      FLAGS_bench_track_head_motion_deg, static_cast<unsigned long long>(FLAGS_bench_track_seed),
      FLAGS_bench_track_pixel_mm, template_mesh.num_vertices(), TrackedFlags(options).c_str(),
      options.velocity_weight, options.acceleration_weight,
      FLAGS_bench_track_landmarks
          ? (", " + std::to_string(options.template_landmarks.size()) +
             " landmarks beside every frame, noise " +
             std::to_string(FLAGS_bench_track_landmark_noise_mm) + " mm, both")
                .c_str()
          : "");
  std::printf(
      "| frame | scan points | tracked error mm | from scratch error mm | from scratch s |\n");
  std::printf("|---|---|---|---|---|\n");
  std::vector<double> tracked, fresh;
  std::vector<Points> tracked_errors, fresh_errors;  // fitted - truth, per frame (jitter).
  double fresh_seconds = 0.0;
  for (size_t k = 0; k < frames.size(); ++k) {
    const fs::path folder = fs::path(frames[k]).parent_path();
    const Points truth = ReadMesh((folder / "ground_truth.ply").string()).positions;
    const Mesh scan = ReadMesh(frames[k]);
    const Points tracked_fit = ReadMesh(FramePath(out, static_cast<int>(k), "obj")).positions;
    tracked.push_back(MeanError(tracked_fit, truth));
    tracked_errors.push_back(tracked_fit - truth);
    double seconds = 0.0;
    if (FLAGS_bench_track_from_scratch) {
      const Stopwatch clock;
      ScanFitOptions frame_options = alone_options;
      if (FLAGS_bench_track_landmarks) {
        UseScanLandmarks(template_mesh, options.template_landmarks, (folder / "scan.csv").string(),
                         &frame_options);
      }
      const ScanFit alone = AlignAndFitScan(template_mesh, scan, frame_options);
      seconds = clock.Seconds();
      fresh.push_back(MeanError(alone.run.fit.fitted.positions, truth));
      fresh_errors.push_back(alone.run.fit.fitted.positions - truth);
    } else {
      fresh.push_back(std::nan(""));
    }
    fresh_seconds += seconds;
    std::printf("| %zu | %d | %.3f | %.3f | %.2f |\n", k, scan.num_vertices(), tracked.back(),
                fresh.back(), seconds);
  }
  double mean_tracked = 0.0, mean_fresh = 0.0;
  for (size_t k = 0; k < frames.size(); ++k) {
    mean_tracked += tracked[k] / frames.size();
    mean_fresh += fresh[k] / frames.size();
  }
  std::printf(
      "\ntracked: mean per-frame error %.3f mm, %+.3f mm above frame 0's (%.3f); drift "
      "(last frame minus first) %+.3f mm; jitter %.3f mm; %.2f frames/s wall (loading, pairs, "
      "solves, outputs)\n",
      mean_tracked, mean_tracked - tracked[0], tracked[0], tracked.back() - tracked[0],
      Jitter(tracked_errors), summary.frames / summary.seconds);
  if (FLAGS_bench_track_from_scratch) {
    std::printf(
        "from scratch: mean per-frame error %.3f mm; jitter %.3f mm; %.2f frames/s (fits only)\n",
        mean_fresh, Jitter(fresh_errors), frames.size() / fresh_seconds);
  }
  std::printf(
      "(jitter: RMS over vertices and frames of the error's second difference in time, "
      "e_{k+1} - 2 e_k + e_{k-1} with e = fitted - truth: the frame-to-frame wobble that the "
      "truth's smooth motion does not have)\n");
  if (temporary) fs::remove_all(work);
  return 0;
}

}  // namespace

FACEFIT_REGISTER_COMMAND("bench-track",
                         "Benchmark tracking: error per frame, drift and speed against fresh fits",
                         "[--bench_track_frames=30] [--bench_track_resolution=2000] "
                         "[--bench_track_expression=NAME:W0:W1,...] [--bench_track_head_model=DIR "
                         "--bench_track_template=T] [--bench_track_capture=F0,F1,... "
                         "--bench_track_template=T] [--track_iterations=5] [...]",
                         {"cmd_bench_track.cc", "flags_track.cc", "flags_fit.cc", "flags_sicp.cc",
                          "flags_loss.cc", "rig_unit", "fps", "template_landmarks"},
                         RunBenchTrack);

}  // namespace facefit::app
