#include "apps/track.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <nlohmann/json.hpp>
#include <numeric>
#include <regex>
#include <set>
#include <string>
#include <vector>

#include "apps/batch.h"
#include "facefit/correspond/pairs.h"
#include "facefit/geometry/closest_point.h"
#include "facefit/io/gltf.h"
#include "facefit/io/landmarks.h"
#include "facefit/io/read_mesh.h"
#include "facefit/io/transform_json.h"
#include "facefit/mesh/normals.h"
#include "facefit/pipeline/align.h"
#include "facefit/pipeline/verdict.h"
#include "facefit/render/plot.h"
#include "facefit/render/viewer.h"
#include "facefit/util/atomic_file.h"
#include "facefit/util/errors.h"
#include "facefit/util/natural_order.h"
#include "facefit/util/stopwatch.h"
#include "solvers/closed_form/umeyama.h"

namespace facefit::app {
namespace {

namespace fs = std::filesystem;

double Diagonal(const Mesh& mesh) {
  return (mesh.positions.colwise().maxCoeff() - mesh.positions.colwise().minCoeff()).norm();
}

// What the next frame starts from.
struct TrackState {
  bool started = false;
  Sim3 pose;              // scan_from_template of the last fitted frame.
  Points positions;       // Its fitted vertices (scan frame).
  double diagonal = 0.0;  // Its scan's bounding-box diagonal (a unit check).
  double rms = 0.0;       // Its fit's RMS over accepted pairs.
  // The first fitted frame's face in the template's frame (its pose undone): re-anchoring's
  // other start, and with TrackOptions::rest_on_first_fit the later frames' rest shape.
  Mesh anchor;
  // The last two fitted faces in the template's frame (the smoothness terms' history; `shape`
  // the last, `previous_shape` the one before, empty until there is one).
  Points shape, previous_shape;
  std::shared_ptr<ShellSystem> system;  // The template's (null: the next session builds it).
  std::shared_ptr<ShellSystem> anchor_system;  // The anchor's, as a rest shape (null: as above).

  // Whether there are two fits, so a frame-to-frame motion to go on with.
  bool HasMotion() const { return previous_shape.rows() == shape.rows(); }
  // The last face moved on by `fraction` of the last frame-to-frame motion (1: the
  // constant-velocity prediction), in the template's frame; the last face while there is no motion.
  Points Extrapolated(double fraction) const {
    return HasMotion() ? Points(shape + fraction * (shape - previous_shape)) : shape;
  }
};

// Records the frame just fitted as what the next one starts from.
void Advance(const Sim3& pose, const Mesh& fitted, double diagonal, double rms, TrackState* state) {
  state->previous_shape = std::move(state->shape);
  state->shape = pose.Inverse().Apply(fitted.positions);
  if (!state->started) {
    state->anchor.positions = state->shape;
    state->anchor.triangles = fitted.triangles;
  }
  state->started = true;
  state->pose = pose;
  state->positions = fitted.positions;
  state->diagonal = diagonal;
  state->rms = rms;
}

// The closest-point misfit of `positions` on the frame, robust to what the scan lacks: the sum
// over a sample of about kMisfitSample vertices (every vertex of a smaller template) of
// min(d^2, tau^2), a rejected pair counting tau^2. The sample only ranks starts: on the seed
// table's whole heads (README, "Per-frame stages") every third vertex of the ICT template
// picked the start all vertices did on every frame, at 3 ms against 8 a start on 30k points
// (every ninth, 1.3 ms, did too, but picked others on the 2k-vertex synthetic face).
constexpr int kMisfitSample = 3000;
double StartMisfit(const FitSession& session, const SurfaceIndex& index, const Points& rest,
                   const Points& positions, double tau) {
  const int stride = std::max(1, static_cast<int>(positions.rows()) / kMisfitSample);
  const Pairs pairs = session.FindPairs(index, positions - rest, nullptr, stride);
  double misfit = 0.0;
  for (int i = 0; i < pairs.size(); ++i) {
    misfit += pairs.weight(i) > 0.0 ? std::min(pairs.distance(i) * pairs.distance(i), tau * tau)
                                    : tau * tau;
  }
  return misfit;
}

// The previous run's frames 0..k-1 when they match `frames`; fills `state` from the last fitted
// one. Returns k.
int ResumePoint(const std::string& dir, const std::vector<std::string>& frames, TrackState* state) {
  int k = 0;
  for (; k < static_cast<int>(frames.size()); ++k) {
    std::ifstream in(FramePath(dir, k, "json"));
    if (!in) break;
    const nlohmann::json record = nlohmann::json::parse(in, nullptr, false);
    if (!record.is_object() || record.value("source", "") != frames[k]) break;
    if (record.value("status", "") == "skipped") continue;
    if (!fs::is_regular_file(FramePath(dir, k, "obj"))) break;
    Advance(Sim3FromJson(record.at("scan_from_template"), FramePath(dir, k, "json")),
            ReadMesh(FramePath(dir, k, "obj")), record.at("scan_diagonal").get<double>(),
            record.at("rms").get<double>(), state);
  }
  return k;
}

std::set<fs::path> CanonicalPaths(const std::vector<std::string>& paths) {
  std::set<fs::path> canonical;
  for (const std::string& path : paths) canonical.insert(fs::weakly_canonical(path));
  return canonical;
}

// Throws InputError when an output of the run would be one of the frames (inputs are never
// overwritten).
void CheckOutputsAreNotFrames(const std::string& out_dir, const std::set<fs::path>& frames,
                              int count) {
  std::vector<std::string> outputs = {(fs::path(out_dir) / "metrics.json").string(),
                                      (fs::path(out_dir) / "sequence.glb").string()};
  for (int k = 0; k < count; ++k) {
    for (const char* extension : {"obj", "mtl", "json"}) {
      outputs.push_back(FramePath(out_dir, k, extension));
    }
  }
  for (const std::string& output : outputs) {
    if (frames.count(fs::weakly_canonical(output)) > 0) {
      ThrowExpected(output,
                    "an output that is not one of the frames (inputs are never overwritten)",
                    "a frame of --frames");
    }
  }
}

// Deletes an earlier run's frame outputs (frame_NNNNN.obj, .mtl, .json) in `dir`, never a frame.
void RemoveFrameOutputs(const std::string& dir, const std::set<fs::path>& frames) {
  static const std::regex output_name(R"(frame_\d{5}\.(obj|mtl|json))");
  for (const fs::directory_entry& entry : fs::directory_iterator(dir)) {
    if (entry.is_regular_file() &&
        std::regex_match(entry.path().filename().string(), output_name) &&
        frames.count(fs::weakly_canonical(entry.path())) == 0) {
      fs::remove(entry.path());
    }
  }
}

// options.next with the soft targets of the frame to fit at `pose`, as the fit's landmark terms:
// the smoothness terms, every vertex pulled toward the face the last fits predict, in the
// template's frame (head motion is the rigid update's): wv |x - y1|^2 + wa |x - (2 y1 - y2)|^2,
// i.e. (wv + wa) |x - (wv y1 + wa (2 y1 - y2)) / (wv + wa)|^2 up to a constant (until there are
// two fits the acceleration term predicts y1); and the frame's own `landmarks` (scan frame, one
// per options.template_landmarks vertex, or none) at the fit's landmark weight.
ShellFitOptions FrameFitOptions(const TrackOptions& options, const TrackState& state,
                                const Sim3& pose, const Points& landmarks) {
  ShellFitOptions next = options.next;
  next.landmark_vertices.clear();
  next.landmark_positions.resize(0, 3);
  next.landmark_weights.clear();
  const double weight = options.velocity_weight + options.acceleration_weight;
  if (weight > 0.0) {
    const Points predicted = state.Extrapolated(options.acceleration_weight / weight);
    next.landmark_vertices.resize(predicted.rows());
    std::iota(next.landmark_vertices.begin(), next.landmark_vertices.end(), 0);
    next.landmark_positions = pose.Apply(predicted);
    next.landmark_weights.assign(predicted.rows(), weight);
  }
  const Eigen::Index smooth = next.landmark_positions.rows();
  next.landmark_positions.conservativeResize(smooth + landmarks.rows(), 3);
  next.landmark_positions.bottomRows(landmarks.rows()) = landmarks;
  for (Eigen::Index l = 0; l < landmarks.rows(); ++l) {
    next.landmark_vertices.push_back(options.template_landmarks[l]);
    next.landmark_weights.push_back(options.next.landmark_weight);
  }
  return next;
}

// The landmark file beside `frame` (its path with the extension .bnd, else .csv), or "".
std::string LandmarksBeside(const std::string& frame) {
  for (const char* extension : {".bnd", ".csv"}) {
    const fs::path candidate = fs::path(frame).replace_extension(extension);
    if (fs::is_regular_file(candidate)) return candidate.string();
  }
  return "";
}

// The rigid motion (scan frame to scan frame) that moves the last fit, `previous`, onto the new
// frame: point-to-plane ICP of a sample of its vertices on the frame's surface, pairs rejected
// by the fit's rules (`size`: the template size h in scan units), `iterations` rounds of pairing
// and one solve, fewer when a round stops moving.
Sim3 RigidUpdate(const Points& previous, const Triangles& triangles, const SurfaceIndex& scan,
                 const ShellFitOptions& fit, double size, int iterations) {
  constexpr int kSample = 1000;  // Queries per round: ~1 ms, and plenty for 6 unknowns.
  const int stride = std::max<int>(1, static_cast<int>(previous.rows()) / kSample);
  const auto sampled = Eigen::seqN(0, (previous.rows() + stride - 1) / stride, stride);
  const Points source = previous(sampled, Eigen::all);
  const Points normals = VertexNormals(previous, triangles)(sampled, Eigen::all);
  PairOptions rules;
  rules.max_normal_angle_deg = fit.max_normal_angle_deg;
  rules.reject_scan_boundary = fit.reject_scan_boundary;
  rules.max_distance = fit.max_distance * size;
  PointToPlaneSolveOptions solve;
  solve.estimate_scale = false;
  Sim3 motion;
  NearbyTriangles nearby;  // The sample moves little from round to round.
  for (int round = 0; round < iterations; ++round) {
    const Points moved = motion.Apply(source);
    const Pairs pairs = FindPairs(moved, motion.Rotate(normals), {}, scan, rules, &nearby);
    if (pairs.NumAccepted() < 6) break;
    Sim3 step;
    if (!EstimateSimilarityPointToPlane(moved, pairs.target, pairs.target_normal, pairs.weight,
                                        solve, &step)) {
      break;
    }
    motion = step * motion;
    const double turn = Eigen::AngleAxisd(step.rotation).angle();
    if (turn * size + step.translation.norm() < 1e-6 * size) break;  // Converged.
  }
  return motion;
}

// out_dir/report/: index.html (per-frame RMS and accepted fraction, the frame table) and
// viewer.html (the tracked face, `sequence`'s targets, playing over the first fitted frame's scan).
void WriteTrackReport(const std::string& out_dir, const std::vector<std::string>& frames,
                      const nlohmann::json& metrics, const MorphRig& sequence,
                      const ReportOptions& options) {
  const fs::path report_dir = fs::path(out_dir) / "report";
  MakeDirectories(report_dir.string());
  int first = -1;
  PlotSeries rms, accepted;
  rms.label = "RMS of accepted pairs";
  accepted.label = "accepted fraction";
  std::string rows;
  char cell[256];
  for (int k = 0; k < static_cast<int>(frames.size()); ++k) {
    const nlohmann::json& record = metrics["frames"][k];
    const std::string status = record.at("status").get<std::string>();
    std::string detail;
    if (status == "skipped") {
      detail = "<td colspan=\"2\">" + HtmlEscape(record.value("error", "")) + "</td>";
    } else {
      if (first < 0) first = k;
      rms.x.push_back(k);
      rms.y.push_back(record.at("rms").get<double>());
      accepted.x.push_back(k);
      accepted.y.push_back(record.at("accepted_fraction").get<double>());
      std::snprintf(cell, sizeof(cell), "<td>%.4g</td><td>%.1f %%</td>", rms.y.back(),
                    100.0 * accepted.y.back());
      detail = cell;
    }
    std::snprintf(cell, sizeof(cell), "<td>%.3f</td>", record.at("seconds").get<double>());
    rows += "<tr><td>" + std::to_string(k) + "</td><td>" + HtmlEscape(frames[k]) + "</td><td>" +
            HtmlEscape(status) + "</td>" + detail + cell + "</tr>\n";
  }
  CHECK_GE(first, 0) << "a track report needs a fitted frame";
  PlotOptions plot;
  plot.x_label = "frame";
  plot.integer_x = true;
  plot.title = "RMS of the accepted pairs per frame";
  plot.y_label = "RMS (scan units)";
  WritePng((report_dir / "track_rms.png").string(), PlotImage({rms}, plot));
  WriteFileAtomically((report_dir / "track_rms.svg").string(), PlotSvg({rms}, plot));
  plot.title = "Accepted fraction of the template's vertices per frame";
  plot.y_label = "accepted fraction";
  WritePng((report_dir / "track_accepted.png").string(), PlotImage({accepted}, plot));

  std::string viewer_line;
  if (options.viewer && ViewerBuilt()) {
    const Sim3 pose = Sim3FromJson(metrics["frames"][first].at("scan_from_template"),
                                   FramePath(out_dir, first, "json"));
    const ViewFrame view_frame = options.template_frame.Rotated(pose.rotation);
    ViewerScene scene;
    scene.title = options.title;
    scene.views = ReportViewerCameras(sequence.base.positions, view_frame, options.pictures);
    ViewerLayer scan;
    scan.id = "scan";
    scan.name = "Scan of frame " + std::to_string(first);
    scan.visible = false;
    scan.color = options.pictures.scan_color;
    scan.mesh = ReadMesh(frames[first]);
    scan.kind =
        scan.mesh.num_triangles() > 0 ? ViewerLayer::Kind::kMesh : ViewerLayer::Kind::kPoints;
    scan.mesh.uvs.resize(0, 2);
    scan.mesh.uv_triangles.resize(0, 3);
    scene.layers.push_back(std::move(scan));
    ViewerLayer tracked;
    tracked.id = "tracked";
    tracked.name = "Tracked face";
    tracked.color = options.pictures.template_color;
    tracked.mesh = sequence.base;
    tracked.mesh.colors.resize(0, 3);
    tracked.frames = sequence.targets;
    tracked.frame_labels = sequence.target_names;
    tracked.fps = sequence.animation_fps;
    scene.layers.push_back(std::move(tracked));
    scene.notes.push_back("Skipped frames hold the last fitted pose; the scan shown is frame " +
                          std::to_string(first) + "'s.");
    WriteViewerHtml((report_dir / "viewer.html").string(), scene, options.viewer_options);
    std::snprintf(cell, sizeof(cell), "%g", sequence.animation_fps);
    viewer_line = std::string(
                      "<p><a href=\"viewer.html\"><b>Interactive 3D view</b></a>: the tracked face "
                      "playing at ") +
                  cell + " frames/s, with a frame slider.</p>\n";
  } else if (options.viewer) {
    viewer_line = "<p>No 3D view: " + HtmlEscape(ViewerBuildNote()) + ".</p>\n";
  }
  std::snprintf(cell, sizeof(cell), "%d frames: %d fitted (%d suspect), %d skipped; %.2f frames/s.",
                static_cast<int>(frames.size()), metrics.at("fitted").get<int>(),
                metrics.at("suspect").get<int>(), metrics.at("skipped").get<int>(),
                metrics.at("frames_per_second").get<double>());
  const std::string html =
      HtmlPageStart(options.title, "img{max-width:100%}") + "<h1>" + HtmlEscape(options.title) +
      "</h1>\n<p>" + cell +
      " Frames and their records: <code>../frame_NNNNN.obj</code>, "
      "<code>../frame_NNNNN.json</code>, "
      "<code>../metrics.json</code>, <code>../sequence.glb</code>.</p>\n" +
      viewer_line +
      "<p><img src=\"track_rms.png\" alt=\"RMS per frame\"> <img src=\"track_accepted.png\" "
      "alt=\"accepted "
      "fraction per frame\"> <a "
      "href=\"track_rms.svg\">SVG</a></p>\n<table>\n<tr><th>frame</th><th>source</th>"
      "<th>status</th><th>RMS</th><th>accepted</th><th>seconds</th></tr>\n" +
      rows + "</table>\n" + HtmlPageEnd();
  WriteFileAtomically((report_dir / "index.html").string(), html);
}

}  // namespace

std::vector<std::string> ListFrames(const std::string& spec) {
  std::vector<std::string> frames;
  if (fs::is_directory(spec)) {
    for (const fs::directory_entry& entry : fs::directory_iterator(spec)) {
      if (entry.is_regular_file() && !MeshExtensionOf(entry.path().string()).empty()) {
        frames.push_back(entry.path().string());
      }
    }
    std::sort(frames.begin(), frames.end(), NaturalLess);
  } else {
    for (const std::string& path : GlobFiles(spec)) {
      if (!MeshExtensionOf(path).empty()) frames.push_back(path);
    }
  }
  return frames;
}

std::string FramePath(const std::string& dir, int k, const char* extension) {
  char name[32];
  std::snprintf(name, sizeof(name), "frame_%05d.%s", k, extension);
  return (fs::path(dir) / name).string();
}

TrackSummary TrackSequence(const Mesh& template_mesh, const std::string& template_path,
                           const std::vector<std::string>& frames, const std::string& out_dir,
                           const TrackOptions& options) {
  const std::set<fs::path> inputs = CanonicalPaths(frames);
  CheckOutputsAreNotFrames(out_dir, inputs, static_cast<int>(frames.size()));
  MakeDirectories(out_dir);
  TrackState state;
  int start = 0;
  if (options.resume) {
    start = ResumePoint(out_dir, frames, &state);
  } else {
    RemoveFrameOutputs(out_dir, inputs);
  }
  RemoveStrayTemporaries(out_dir);
  const double template_radius =
      std::sqrt((template_mesh.positions.rowwise() - template_mesh.positions.colwise().mean())
                    .rowwise()
                    .squaredNorm()
                    .mean());
  const VerdictOptions verdict_options;
  const VerdictTemplate judged = MakeVerdictTemplate(template_mesh, verdict_options);
  std::printf("facefit track: %zu frames (%s ...), template %s (%d vertices)%s\n", frames.size(),
              frames.front().c_str(), template_path.c_str(), template_mesh.num_vertices(),
              start > 0 ? (", resuming at frame " + std::to_string(start)).c_str() : "");

  CheckIndicesInRange(options.template_landmarks, template_mesh.num_vertices(),
                      "--template_landmarks");
  const Stopwatch clock;
  for (int k = start; k < static_cast<int>(frames.size()); ++k) {
    const Stopwatch frame_clock;
    nlohmann::json record = {{"frame", k}, {"source", frames[k]}};
    try {
      const Stopwatch load_clock;
      const Mesh scan = ReadMesh(frames[k]);
      record["load_seconds"] = load_clock.Seconds();
      const double diagonal = Diagonal(scan);
      if (state.started && (diagonal > 3.0 * state.diagonal || diagonal < state.diagonal / 3.0)) {
        ThrowExpected(frames[k], "a frame in the units of the previous ones",
                      "a scan " + std::to_string(diagonal / state.diagonal) + " times their size");
      }
      // The frame's landmarks (scan frame), when a file sits beside it; and the options of a
      // full alignment and fit of it (the first frame, or a realigned one) that use them.
      ScanFitOptions full = options.first;
      if (!options.template_landmarks.empty()) {
        const std::string file = LandmarksBeside(frames[k]);
        if (!file.empty()) {
          UseScanLandmarks(template_mesh, options.template_landmarks, file, &full);
          record["landmarks"] = file;
        }
      }
      const Points& landmarks = full.fit.landmark_positions;
      FitResult fit;
      std::shared_ptr<ShellSystem>* fit_system = &state.system;  // Where `fit`'s system is kept.
      Sim3 pose;
      nlohmann::json verdict;
      if (!state.started) {
        ScanFit result = AlignAndFitScan(template_mesh, scan, full);
        pose = result.align.scan_from_template;
        record["alignment"] = result.alignment;
        verdict = result.verdict;  // As `fit` judges it, the alignment's warning included.
        fit = std::move(result.run.fit);
        record["temporal"] = {{"start", "full alignment and fit"}};
      } else {
        const Stopwatch index_clock;
        const SurfaceIndex index(scan);  // The rigid update's and the fit's.
        const double index_seconds = index_clock.Seconds();
        const Stopwatch rigid_clock;
        const double size = state.pose.scale * template_radius;
        Sim3 motion = RigidUpdate(state.positions, template_mesh.triangles, index, options.next,
                                  size, options.rigid_iterations);
        pose = motion * state.pose;
        Points initial = motion.Apply(state.positions);
        const Mesh& rest_mesh = options.rest_on_first_fit ? state.anchor : template_mesh;
        std::shared_ptr<ShellSystem>& rest_system =
            options.rest_on_first_fit ? state.anchor_system : state.system;
        fit_system = &rest_system;
        // The starts that compete by their misfit on the frame: the previous fit (rigidly
        // moved), its prediction from the last two fits, the first frame's fit (re-anchoring).
        const bool predicts = options.predict && state.HasMotion();
        std::string start = "previous fit, rigidly moved";
        if (options.reanchor || predicts) {
          const FitSession probe(rest_mesh, pose, options.next, rest_system);  // Pairs only.
          rest_system = probe.shell_system();
          const Points rest = pose.Apply(rest_mesh.positions);
          const double tau = 3.0 * state.rms;
          double best = StartMisfit(probe, index, rest, initial, tau);
          if (predicts) {
            Points predicted = pose.Apply(state.Extrapolated(1.0));
            const double misfit = StartMisfit(probe, index, rest, predicted, tau);
            if (misfit < best) {
              best = misfit;
              initial = std::move(predicted);
              start = "prediction from the last two fits";
            }
          }
          if (options.reanchor) {
            // The first frame's face, rigidly moved onto this frame too, when it meets the frame
            // better: a face back at rest stops carrying what the frames between left.
            const Sim3 anchor_motion =
                RigidUpdate(state.pose.Apply(state.anchor.positions), template_mesh.triangles,
                            index, options.next, size, options.rigid_iterations);
            const Sim3 anchor_pose = anchor_motion * state.pose;
            Points anchor = anchor_pose.Apply(state.anchor.positions);
            if (StartMisfit(probe, index, rest, anchor, tau) < best) {
              motion = anchor_motion;
              pose = anchor_pose;
              initial = std::move(anchor);
              start = "first frame's fit, re-anchored";
            }
          }
        }
        const double rigid_seconds = rigid_clock.Seconds();
        FitSession session(rest_mesh, pose, FrameFitOptions(options, state, pose, landmarks),
                           rest_system);
        std::string tracked_failure;  // Why the tracked fit could not be made, if it could not.
        try {
          fit = session.Fit(index, &initial);
        } catch (const InputError& error) {
          if (!options.realign_suspect) throw;
          tracked_failure = error.what();
        }
        record["index_seconds"] = index_seconds;
        const Eigen::AngleAxisd turn(motion.rotation);
        record["temporal"] = {
            {"start", start},
            {"reanchor", options.reanchor},
            {"predict", options.predict},
            {"normal_angle_deg", options.next.max_normal_angle_deg},
            {"rest", options.rest_on_first_fit ? "first frame's fit" : "template"},
            {"rigid_iterations", options.rigid_iterations},
            {"rigid_seconds", rigid_seconds},
            {"rigid_rotation_deg", turn.angle() * 180.0 / M_PI},
            {"rigid_translation", motion.translation.norm()},
            {"shell_stages", options.next.schedule.stages},
            {"shell_iterations", options.next.schedule.iterations_per_stage},
            {"iteration_taper", options.next.schedule.iteration_taper},
            {"stiffness_ratio", options.next.schedule.stiffness_ratio()},
            {"factor_updates", options.next.factor_reuse.update_own},
            {"velocity_weight", options.velocity_weight},
            {"acceleration_weight", options.acceleration_weight}};
        if (tracked_failure.empty()) {
          verdict =
              VerdictToJson(JudgeFit(template_mesh, judged, StretchedSimilarity::FromSim3(pose),
                                     fit, "", verdict_options),
                            verdict_options);
        }
        if (options.realign_suspect && (!tracked_failure.empty() || verdict.at("status") != "ok")) {
          full.print = false;  // A realigned frame prints one progress line.
          ScanFit fresh = AlignAndFitScan(template_mesh, scan, full);
          const bool fresh_ok = fresh.verdict.at("status") == "ok";
          const bool taken = !tracked_failure.empty() || fresh_ok ||
                             (fresh.run.fit.accepted_fraction >= fit.accepted_fraction &&
                              fresh.run.fit.rms < fit.rms);
          record["temporal"]["realigned"] = {{"taken", taken},
                                             {"fresh_status", fresh.verdict.at("status")}};
          if (tracked_failure.empty()) {
            record["temporal"]["realigned"]["tracked_verdict"] = verdict;
          } else {
            record["temporal"]["realigned"]["tracked_error"] = tracked_failure;
          }
          if (taken) {
            pose = fresh.align.scan_from_template;
            record["alignment"] = fresh.alignment;
            record["temporal"]["start"] = "full alignment and fit (the tracked fit was suspect)";
            verdict = fresh.verdict;
            fit = std::move(fresh.run.fit);
            fit_system = &state.system;
          }
        }
      }
      WriteMesh(FramePath(out_dir, k, "obj"), fit.fitted);
      Advance(pose, fit.fitted, diagonal, fit.rms, &state);
      *fit_system = fit.shell_system;
      record["status"] = verdict.at("status");
      record["verdict"] = verdict;
      record["rms"] = fit.rms;
      record["accepted_fraction"] = fit.accepted_fraction;
      record["scan_from_template"] = Sim3ToJson(pose);
      record["scan_diagonal"] = diagonal;
      record["scan_vertices"] = scan.num_vertices();
      record["fit_seconds"] = fit.seconds;
      record["setup_seconds"] = fit.setup_seconds;
      record["pair_seconds"] = fit.pair_seconds;
      record["solve_seconds"] = fit.solve_seconds;
      record["factorization_seconds"] = fit.factorization_seconds;
      record["update_seconds"] = fit.update_seconds;
      record["triangular_solve_seconds"] = fit.triangular_solve_seconds;
    } catch (const InputError& error) {
      record["status"] = "skipped";
      record["error"] = error.what();
      std::fprintf(stderr, "facefit track: frame %d skipped: %s\n", k, error.what());
    }
    record["seconds"] = frame_clock.Seconds();
    WriteFileAtomically(FramePath(out_dir, k, "json"), record.dump(2) + "\n");
    if (options.stop_on_error && record["status"] == "skipped") {
      throw InputError(record["error"].get<std::string>() + " (--stop_on_error)");
    }
    const int done = k - start + 1, left = static_cast<int>(frames.size()) - k - 1;
    const double rate = done / clock.Seconds();
    std::printf("frame %d/%zu %s: %s", k + 1, frames.size(), frames[k].c_str(),
                record["status"].get<std::string>().c_str());
    if (record.contains("rms")) {
      std::printf(", rms %.4g, %.1f%% paired", record["rms"].get<double>(),
                  100.0 * record["accepted_fraction"].get<double>());
    }
    if (record.contains("temporal") && record["temporal"].contains("realigned")) {
      std::printf(record["temporal"]["realigned"]["taken"].get<bool>()
                      ? " (tracked fit suspect: realigned)"
                      : " (tracked fit suspect: a fresh alignment did no better)");
    }
    std::printf("; %.2f frames/s, ETA %s\n", rate, FormatClock(left / rate).c_str());
    std::fflush(stdout);
  }

  TrackSummary summary;
  summary.frames = static_cast<int>(frames.size());
  summary.resumed_at = start;
  summary.seconds = clock.Seconds();

  // The whole sequence from the frame records: metrics.json and sequence.glb.
  nlohmann::json metrics = {{"frames", nlohmann::json::array()},
                            {"fps", options.fps},
                            {"template", template_path},
                            {"units", "lengths in scan units, times in seconds"}};
  MorphRig rig;
  rig.metres_per_unit = options.metres_per_unit;
  rig.animation_fps = options.fps;
  int fitted = 0, skipped = 0, suspect = 0;
  double seconds = 0.0;
  for (int k = 0; k < static_cast<int>(frames.size()); ++k) {
    std::ifstream in(FramePath(out_dir, k, "json"));
    const nlohmann::json record = nlohmann::json::parse(in);
    metrics["frames"].push_back(record);
    seconds += record.at("seconds").get<double>();
    if (record.at("status") == "skipped") {
      ++skipped;
      if (!rig.targets.empty()) rig.targets.push_back(rig.targets.back());  // Holds the last pose.
    } else {
      ++fitted;
      suspect += record.at("status") == "suspect";
      const Mesh mesh = ReadMesh(FramePath(out_dir, k, "obj"));
      if (rig.targets.empty()) {
        rig.base = mesh;
        for (int j = 0; j < k; ++j) rig.targets.push_back(mesh.positions);  // Before the first fit.
      }
      rig.targets.push_back(mesh.positions);
    }
    char name[32];
    std::snprintf(name, sizeof(name), "frame_%05d", k);
    rig.target_names.push_back(name);
  }
  metrics["fitted"] = fitted;
  metrics["skipped"] = skipped;
  metrics["suspect"] = suspect;
  metrics["frames_per_second"] = seconds > 0.0 ? frames.size() / seconds : 0.0;
  WriteFileAtomically((fs::path(out_dir) / "metrics.json").string(), metrics.dump(2) + "\n");
  if (fitted > 0) {
    rig.base.normals.resize(0, 3);
    WriteRigGlb((fs::path(out_dir) / "sequence.glb").string(), rig);
    if (options.report) WriteTrackReport(out_dir, frames, metrics, rig, options.report_options);
  }
  std::printf(
      "facefit track: %d frames fitted (%d suspect), %d skipped, %.2f frames/s; wrote "
      "%s/frame_*.obj, metrics.json%s%s\n",
      fitted, suspect, skipped, frames.size() / std::max(seconds, 1e-9), out_dir.c_str(),
      fitted > 0 ? ", sequence.glb" : "",
      fitted > 0 && options.report ? ", report/index.html" : "");
  if (fitted == 0) {
    ThrowExpected("the frames", "at least one that could be fitted",
                  "none (metrics.json says why)");
  }
  summary.fitted = fitted;
  summary.skipped = skipped;
  summary.suspect = suspect;
  return summary;
}

}  // namespace facefit::app
