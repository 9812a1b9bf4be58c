// facefit bench-fit: accuracy and speed of the shell fit against ground truth (method.md section
// 6), for both energies and both solvers, from the exact pose and from SICP's.
//
// Sets (--bench_fit_sets):
//   synth     FaceModel identities (synth/face_model.h) scanned by synth/synth_case.h, with the
//             model's mean face as the template: exact truth and landmarks.
//   meshmonk  MeshMonk's Template.obj fitted to scans of its SIMPOP simulated faces (same
//             topology, so every vertex has a true position).
//   ict       ICT-FaceKit's neutral.obj fitted to scans of its expression shapes; the 68
//             landmarks of landmarks68.txt.
//   demoface  MeshMonk's Template.obj fitted to the real demoFace.obj from SICP's pose (there is
//             no true pose): the fitted-to-scan RMS and the error of MeshMonk's 5 landmarks
//             (TemplateLandmarks.csv followed through the fit, against DemoFaceLandmarks.csv).
//             That CSV is not in demoFace.obj's frame (its points lie 19-66 mm off the surface,
//             about 100 mm behind it), so the landmark error is measured after the best rigid
//             motion between the two landmark sets, which absorbs 6 of their 15 coordinates: a
//             lower bound on the true landmark error.
//   head      Whole heads of other people (synth/head_case.h from the shared ict-head folder:
//             identities, anisotropic scale, a third with expressions, yaw/pitch up to 20 deg,
//             roll up to 10, units mm/cm/m) fitted with ICT's neutral.obj; the truth is the
//             head's first 9409 vertices, the exact pose their least-squares similarity; the 68
//             landmarks of landmarks68.txt. The summary adds the pose penalty: the mean error
//             from SICP's pose minus that from the exact pose, per case.
//   speed     Align + fit of a ~100k-point scan with the 9.4k-vertex ICT template, closed form
//             with exact solves (the baseline), with kept factors (the default) and Ceres (its
//             solves are exact too), time per stage, per iteration split into pairs, numeric
//             factorisation, factor updates, triangular solves and the rest, and peak memory
//             (scripts/bench.sh fits how each part grows with scan and template size).
// The "exact" pose of the mesh sets is the case's true scan_from_face composed with the
// least-squares similarity from the template to the true face over all (corresponding) vertices.
// Errors are in millimetres (every case is scanned in mm) and as a percentage of the face width.
// The fit options come from the fit flags (so a --flagfile preset can be benchmarked); the
// energies and solvers listed here override --energy and --solver.

#include <gflags/gflags.h>
#include <glog/logging.h>
#include <sys/resource.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "apps/command.h"
#include "apps/flags_common.h"
#include "apps/flags_fit.h"
#include "apps/scan_fit.h"
#include "apps/flags_sicp.h"
#include "facefit/geometry/closest_point.h"
#include "facefit/io/landmarks.h"
#include "facefit/io/read_mesh.h"
#include "facefit/pipeline/align.h"
#include "facefit/pipeline/fit.h"
#include "facefit/pipeline/verdict.h"
#include "facefit/synth/head_case.h"
#include "facefit/synth/synth_case.h"
#include "facefit/util/atomic_file.h"
#include "facefit/util/errors.h"
#include "facefit/util/stopwatch.h"
#include "solvers/closed_form/umeyama.h"

DEFINE_string(bench_fit_sets, "synth,meshmonk,ict,demoface,speed",
              "Comma-separated benchmark sets. Options are: synth|meshmonk|ict|head|demoface|"
              "speed (head: whole heads from the shared ict-head folder).");
DEFINE_int32(bench_fit_cases, 3,
             "Cases per accuracy set (synth seeds, SIMPOP faces, ICT expressions, heads), 1..57.");
DEFINE_string(bench_fit_poses, "exact,sicp",
              "Comma-separated starting poses. Options are: exact|sicp (exact: the true pose; "
              "demoface uses the landmark similarity).");
DEFINE_string(bench_fit_energies, "paper,variational",
              "Comma-separated energies. Options are: paper|variational.");
DEFINE_string(bench_fit_solvers, "closed_form,ceres",
              "Comma-separated solvers. Options are: closed_form|ceres.");
DEFINE_int32(bench_fit_ceres_cases, 1,
             "Accuracy cases per set also run with --solver=ceres (it is ~25x slower), 0..57.");
DEFINE_string(bench_fit_ict_expressions,
              "mouthSmile_L,browInnerUp_L,cheekPuff_L,jawOpen,eyeBlink_L,mouthPucker,"
              "mouthFrown_R,noseSneer_L,jawLeft,mouthStretch_R",
              "ICT expression shapes the ict set scans, in order (names of expressions/*.obj).");
DEFINE_string(bench_fit_data_dir, "../shared/data",
              "Folder of the shared data (ict-face/, meshmonk/); relative to the working "
              "directory.");
DEFINE_string(bench_fit_out, "", "Optional JSON file with every row of the tables.");

namespace facefit::app {
namespace {

// User + system CPU seconds of this process so far (all threads). Reported beside wall times
// because the reference machine is shared: wall time then includes waiting for a core.
double CpuSeconds() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return usage.ru_utime.tv_sec + usage.ru_stime.tv_sec +
         1e-6 * (usage.ru_utime.tv_usec + usage.ru_stime.tv_usec);
}

double PeakMemoryMb() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return usage.ru_maxrss / 1024.0;
}

struct Stats {
  double mean = NAN, median = NAN, p95 = NAN;  // NaN when there is no ground truth.
};
Stats StatsOf(std::vector<double> values) {
  Stats stats;
  if (values.empty()) return stats;
  std::sort(values.begin(), values.end());
  stats.mean = 0.0;
  for (double v : values) stats.mean += v;
  stats.mean /= values.size();
  stats.median = values[values.size() / 2];
  stats.p95 = values[static_cast<size_t>(0.95 * (values.size() - 1))];
  return stats;
}

// A point on the template surface, followed through a fit by its barycentric coordinates.
struct SurfaceLandmark {
  int triangle = -1;
  Eigen::Vector3d barycentric = Eigen::Vector3d::Zero();
};

struct BenchCase {
  std::string set;
  std::string name;
  std::shared_ptr<const Mesh> template_mesh;
  Mesh scan;
  double mm_per_unit = 1.0;
  Sim3 reference_pose;
  // Truth in template topology (scan frame), and which vertices the scan measured; empty for
  // real scans.
  Points truth;
  std::vector<std::uint8_t> visible;
  double face_width_mm = 0.0;
  // Landmarks: template surface points and their true positions (scan frame).
  std::vector<SurfaceLandmark> landmarks;
  Points landmark_truth;
  // The true pose is unknown (real scans): only "sicp" rows.
  bool has_reference_pose = true;
  // landmark_truth is in another frame: measure after the best rigid motion between the sets.
  bool landmarks_up_to_rigid_motion = false;
};

struct Row {
  std::string set, name, pose, energy, solver;
  Stats all, visible;
  double landmark_mean = NAN;
  double rms_mm = 0.0, accepted = 0.0, align_seconds = 0.0, fit_seconds = 0.0;
  double face_width_mm = 0.0;
  double pose_rotation_deg = NAN, pose_translation_mm = NAN, pose_scale_ratio = NAN;
  std::string verdict;  // The fit's verdict (pipeline/verdict.h): "ok" or "suspect".
};

Sim3 LeastSquaresSimilarity(const Points& from, const Points& to) {
  Sim3 to_from_from;
  CHECK(EstimateSimilarityPointToPoint(from, to, Eigen::VectorXd::Ones(from.rows()), ScaleBounds(),
                                       true, &to_from_from));
  return to_from_from;
}

double FaceWidthMm(const Points& truth, const Sim3& scan_from_template, double mm_per_unit) {
  const Eigen::Vector3d axis = scan_from_template.rotation.col(0);
  const Eigen::VectorXd along = truth * axis;
  return (along.maxCoeff() - along.minCoeff()) * mm_per_unit;
}

// A case of a mesh set: `face` (template topology) scanned in mm with distractors.
BenchCase MeshCase(const std::string& set, const std::string& name,
                   const std::shared_ptr<const Mesh>& template_mesh, const Mesh& face,
                   std::uint64_t seed) {
  const FaceScene scene =
      MeshFaceScene(face, MeshFrameOptions(), FaceColorMode::kSkin, SynthSkin(seed));
  const CaseOptions case_options;
  const ScanCase scan_case = MakeScanCase(scene, case_options, seed);
  BenchCase c;
  c.set = set;
  c.name = name;
  c.template_mesh = template_mesh;
  c.scan = scan_case.scan;
  c.mm_per_unit = 1.0 / case_options.ScanUnitsPerMm();
  c.reference_pose = scan_case.scan_from_template *
                     LeastSquaresSimilarity(template_mesh->positions, face.positions);
  c.truth = scan_case.ground_truth.positions;
  c.visible = scan_case.ground_truth_visible;
  c.face_width_mm = FaceWidthMm(c.truth, c.reference_pose, c.mm_per_unit);
  return c;
}

std::vector<SurfaceLandmark> VertexLandmarks(const Triangles& triangles,
                                             const std::vector<int>& vertices) {
  // A vertex as a surface point: a corner of any triangle using it.
  std::vector<SurfaceLandmark> landmarks;
  for (int v : vertices) {
    for (int f = 0; f < triangles.rows(); ++f) {
      for (int k = 0; k < 3; ++k) {
        if (triangles(f, k) != v) continue;
        SurfaceLandmark landmark;
        landmark.triangle = f;
        landmark.barycentric[k] = 1.0;
        landmarks.push_back(landmark);
        f = static_cast<int>(triangles.rows());
        break;
      }
    }
  }
  return landmarks;
}

Points FollowLandmarks(const std::vector<SurfaceLandmark>& landmarks, const Mesh& mesh) {
  Points out(landmarks.size(), 3);
  for (size_t k = 0; k < landmarks.size(); ++k) {
    const SurfaceLandmark& l = landmarks[k];
    out.row(k).setZero();
    for (int c = 0; c < 3; ++c) {
      out.row(k) += l.barycentric[c] * mesh.positions.row(mesh.triangles(l.triangle, c));
    }
  }
  return out;
}

std::vector<BenchCase> SynthCases(int count) {
  const FaceModel model;
  auto template_mesh = std::make_shared<const Mesh>(model.template_mesh());
  std::vector<BenchCase> cases;
  for (int k = 0; k < count; ++k) {
    const std::uint64_t seed = 1 + k;
    const CaseOptions case_options;
    const ScanCase scan_case = MakeSynthScanCase(model, SynthFaceOptions(), case_options, seed);
    BenchCase c;
    c.set = "synth";
    c.name = "seed_" + std::to_string(seed);
    c.template_mesh = template_mesh;
    c.scan = scan_case.scan;
    c.mm_per_unit = 1.0 / case_options.ScanUnitsPerMm();
    c.reference_pose = scan_case.scan_from_template;
    c.truth = scan_case.ground_truth.positions;
    c.visible = scan_case.ground_truth_visible;
    c.face_width_mm = FaceWidthMm(c.truth, c.reference_pose, c.mm_per_unit);
    std::vector<int> vertices;
    for (const NamedLandmark& l : scan_case.landmarks) vertices.push_back(l.vertex);
    c.landmarks = VertexLandmarks(template_mesh->triangles, vertices);
    c.landmark_truth = scan_case.landmark_positions;
    cases.push_back(std::move(c));
  }
  return cases;
}

std::string DataPath(const std::string& relative) {
  return DataPathIn(FLAGS_bench_fit_data_dir, "--bench_fit_data_dir", relative);
}

std::vector<BenchCase> MeshMonkCases(int count) {
  auto template_mesh = std::make_shared<const Mesh>(ReadMesh(DataPath("meshmonk/Template.obj")));
  std::vector<BenchCase> cases;
  for (int k = 1; k <= std::min(count, 10); ++k) {
    char name[32];
    std::snprintf(name, sizeof(name), "SIMPOP_%02d", k);
    const Mesh face = ReadMesh(DataPath(std::string("meshmonk/simulated_faces/") + name + ".obj"));
    cases.push_back(MeshCase("meshmonk", name, template_mesh, face, 100 + k));
  }
  return cases;
}

// Template vertices as landmarks, their truth the case's true positions of those vertices.
void SetVertexLandmarks(const std::vector<int>& vertices, BenchCase* c) {
  c->landmarks = VertexLandmarks(c->template_mesh->triangles, vertices);
  c->landmark_truth.resize(vertices.size(), 3);
  for (size_t l = 0; l < vertices.size(); ++l) c->landmark_truth.row(l) = c->truth.row(vertices[l]);
}

std::vector<BenchCase> IctCases(int count) {
  auto template_mesh = std::make_shared<const Mesh>(ReadMesh(DataPath("ict-face/neutral.obj")));
  const std::vector<int> landmark_vertices =
      ReadVertexIndexList(DataPath("ict-face/landmarks68.txt"));
  std::vector<BenchCase> cases;
  const std::vector<std::string> names =
      SplitList(FLAGS_bench_fit_ict_expressions, "--bench_fit_ict_expressions", {});
  for (int k = 0; k < std::min<int>(count, names.size()); ++k) {
    const Mesh face = ReadMesh(DataPath("ict-face/expressions/" + names[k] + ".obj"));
    BenchCase c = MeshCase("ict", names[k], template_mesh, face, 200 + k);
    SetVertexLandmarks(landmark_vertices, &c);
    cases.push_back(std::move(c));
  }
  return cases;
}

std::vector<BenchCase> HeadCases(int count) {
  auto template_mesh = std::make_shared<const Mesh>(ReadMesh(DataPath("ict-face/neutral.obj")));
  const HeadModel model = ReadHeadModel(DataPath("ict-head"));
  const std::vector<int> landmark_vertices =
      ReadVertexIndexList(DataPath("ict-face/landmarks68.txt"));
  std::vector<BenchCase> cases;
  for (int k = 0; k < count; ++k) {
    const HeadCase head = MakeHeadCase(model, *template_mesh, 300 + k);
    BenchCase c;
    c.set = "head";
    c.name = "head_" + std::to_string(k);
    c.template_mesh = template_mesh;
    c.scan = head.scan_case.scan;
    c.mm_per_unit = head.scan_case.unit == "mm" ? 1.0 : head.scan_case.unit == "cm" ? 10.0 : 1000.0;
    c.truth = head.scan_case.ground_truth.positions;
    c.visible = head.scan_case.ground_truth_visible;
    c.reference_pose = LeastSquaresSimilarity(template_mesh->positions, c.truth);
    c.face_width_mm = FaceWidthMm(c.truth, c.reference_pose, c.mm_per_unit);
    SetVertexLandmarks(landmark_vertices, &c);
    cases.push_back(std::move(c));
  }
  return cases;
}

BenchCase DemoFaceCase() {
  auto template_mesh = std::make_shared<const Mesh>(ReadMesh(DataPath("meshmonk/Template.obj")));
  BenchCase c;
  c.set = "demoface";
  c.name = "demoFace";
  c.template_mesh = template_mesh;
  c.scan = ReadMesh(DataPath("meshmonk/demoFace.obj"));
  const Points template_landmarks = ReadLandmarkCsv(DataPath("meshmonk/TemplateLandmarks.csv"));
  c.landmark_truth = ReadLandmarkCsv(DataPath("meshmonk/DemoFaceLandmarks.csv"));
  const SurfaceIndex template_surface(*template_mesh);
  for (int k = 0; k < template_landmarks.rows(); ++k) {
    const SurfacePoint p = template_surface.Closest(template_landmarks.row(k).transpose());
    c.landmarks.push_back({p.triangle, p.barycentric});
  }
  c.has_reference_pose = false;
  c.landmarks_up_to_rigid_motion = true;
  c.mm_per_unit = 1.0;  // MeshMonk's data are in mm.
  return c;
}

Row RunCase(const BenchCase& c, const std::string& pose, ShellFitOptions options,
            const SicpOptions& sicp_options) {
  Row row;
  row.set = c.set;
  row.name = c.name;
  row.pose = pose;
  row.energy = ShellEnergyName(options.shell.energy);
  row.solver = FitSolverName(options.solver);
  row.face_width_mm = c.face_width_mm;
  Sim3 start = c.reference_pose;
  // Only SICP's pose is refined; the reference pose is the truth.
  PoseRefineOptions refine;
  std::string alignment_warning;
  StretchedSimilarity aligned = StretchedSimilarity::FromSim3(start);
  if (pose == "sicp") {
    const AlignResult align = Align(*c.template_mesh, c.scan, sicp_options);
    start = align.scan_from_template;
    aligned = align.stretched;
    row.align_seconds = align.seconds;
    alignment_warning = align.warning;
    refine = PoseRefineOptionsFromFlags();
  }
  const RefinedFitResult run =
      RefineAndFit(*c.template_mesh, c.scan, start, options, refine,
                   pose == "sicp" && StretchedRestFromFlags() ? &aligned : nullptr);
  start = run.refinement.scan_from_template;
  if (refine.rounds > 0) {
    row.align_seconds += run.refinement.seconds;
    aligned = StretchedSimilarity::FromSim3(start);
  }
  if (pose == "sicp" && c.has_reference_pose) {
    row.pose_rotation_deg = RotationAngleDeg(start.rotation, c.reference_pose.rotation);
    row.pose_scale_ratio = start.scale / c.reference_pose.scale;
    // Translation error at the template's centroid (where it matters), in mm.
    const Eigen::Vector3d centroid = c.template_mesh->positions.colwise().mean().transpose();
    row.pose_translation_mm =
        (start * centroid - c.reference_pose * centroid).norm() * c.mm_per_unit;
  }
  const FitResult& fit = run.fit;
  row.fit_seconds = fit.seconds;
  const VerdictOptions verdict_options;
  row.verdict = JudgeFit(*c.template_mesh, MakeVerdictTemplate(*c.template_mesh, verdict_options),
                         aligned, fit, alignment_warning, verdict_options)
                        .ok
                    ? "ok"
                    : "suspect";
  row.rms_mm = fit.rms * c.mm_per_unit;
  row.accepted = fit.accepted_fraction;
  if (c.truth.rows() > 0) {
    std::vector<double> all, visible;
    for (int i = 0; i < c.truth.rows(); ++i) {
      const double e = (fit.fitted.positions.row(i) - c.truth.row(i)).norm() * c.mm_per_unit;
      all.push_back(e);
      if (c.visible[i]) visible.push_back(e);
    }
    row.all = StatsOf(all);
    row.visible = StatsOf(visible);
  }
  if (!c.landmarks.empty()) {
    Points followed = FollowLandmarks(c.landmarks, fit.fitted);
    if (c.landmarks_up_to_rigid_motion) {
      Sim3 truth_from_scan;
      CHECK(EstimateSimilarityPointToPoint(followed, c.landmark_truth,
                                           Eigen::VectorXd::Ones(followed.rows()), ScaleBounds(),
                                           /*estimate_scale=*/false, &truth_from_scan));
      followed = truth_from_scan.Apply(followed);
    }
    row.landmark_mean = (followed - c.landmark_truth).rowwise().norm().mean() * c.mm_per_unit;
  }
  return row;
}

nlohmann::json RowToJson(const Row& r) {
  auto number = [](double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(); };
  return {{"set", r.set},
          {"case", r.name},
          {"pose", r.pose},
          {"energy", r.energy},
          {"solver", r.solver},
          {"error_mean_mm", r.all.mean},
          {"error_median_mm", r.all.median},
          {"error_p95_mm", r.all.p95},
          {"visible_error_mean_mm", r.visible.mean},
          {"visible_error_p95_mm", r.visible.p95},
          {"landmark_error_mean_mm", number(r.landmark_mean)},
          {"rms_mm", r.rms_mm},
          {"accepted_fraction", r.accepted},
          {"face_width_mm", r.face_width_mm},
          {"align_seconds", r.align_seconds},
          {"fit_seconds", r.fit_seconds},
          {"pose_rotation_error_deg", number(r.pose_rotation_deg)},
          {"pose_translation_error_mm", number(r.pose_translation_mm)},
          {"pose_scale_ratio", number(r.pose_scale_ratio)},
          {"verdict", r.verdict}};
}

void PrintRowHeader() {
  std::printf(
      "columns: mean/median/p95 = vertex error over all template vertices (mm); vis = mean over "
      "the vertices the scan measured; %%width = mean as %% of the face width; lmk = mean "
      "landmark error (mm); rms = fitted-to-scan RMS of the accepted pairs (mm); acc%% = accepted "
      "pairs; rot/trans/scale = SICP pose error against the true pose (deg, mm at the template "
      "centroid, scale ratio)\n");
  std::printf("%-9s %-14s %-6s %-11s %-11s %7s %7s %7s %7s %7s %7s %8s %6s %7s %7s %6s %7s %7s %s\n",
              "set", "case", "pose", "energy", "solver", "mean", "median", "p95", "vis", "%width",
              "lmk", "rms", "acc%", "align_s", "fit_s", "rot", "trans", "scale", "verdict");
}

void PrintRow(const Row& r) {
  const double width_pct = r.face_width_mm > 0.0 ? 100.0 * r.all.mean / r.face_width_mm : NAN;
  std::printf(
      "%-9s %-14s %-6s %-11s %-11s %7.3f %7.3f %7.3f %7.3f %7.3f %7.3f %8.4f %6.1f %7.2f "
      "%7.2f %6.2f %7.2f %7.4f %s\n",
      r.set.c_str(), r.name.c_str(), r.pose.c_str(), r.energy.c_str(), r.solver.c_str(), r.all.mean,
      r.all.median, r.all.p95, r.visible.mean, width_pct, r.landmark_mean, r.rms_mm,
      100.0 * r.accepted, r.align_seconds, r.fit_seconds, r.pose_rotation_deg,
      r.pose_translation_mm, r.pose_scale_ratio, r.verdict.c_str());
}

// Means over the cases of one (set, pose, energy, solver).
void PrintSummary(const std::vector<Row>& rows) {
  std::printf("\nsummary (means over cases; errors in mm)\n");
  std::printf("%-9s %-6s %-11s %-11s %5s %7s %7s %7s %7s %7s %7s %8s %7s\n", "set", "pose",
              "energy", "solver", "cases", "mean", "median", "p95", "vis", "%width", "lmk", "rms",
              "fit_s");
  std::vector<std::string> keys;
  for (const Row& r : rows) {
    const std::string key = r.set + "|" + r.pose + "|" + r.energy + "|" + r.solver;
    if (std::find(keys.begin(), keys.end(), key) == keys.end()) keys.push_back(key);
  }
  for (const std::string& key : keys) {
    int n = 0;
    Row sum;
    double width = 0.0, lmk = 0.0;
    int lmk_n = 0, width_n = 0;
    for (const Row& r : rows) {
      if (r.set + "|" + r.pose + "|" + r.energy + "|" + r.solver != key) continue;
      if (n == 0) {
        sum = r;
        sum.all.mean = sum.all.median = sum.all.p95 = sum.visible.mean = 0.0;
        sum.rms_mm = sum.fit_seconds = 0.0;
      }
      ++n;
      sum.all.mean += r.all.mean;
      sum.all.median += r.all.median;
      sum.all.p95 += r.all.p95;
      sum.visible.mean += r.visible.mean;
      sum.rms_mm += r.rms_mm;
      sum.fit_seconds += r.fit_seconds;
      if (r.face_width_mm > 0.0) width += 100.0 * r.all.mean / r.face_width_mm, ++width_n;
      if (std::isfinite(r.landmark_mean)) lmk += r.landmark_mean, ++lmk_n;
    }
    std::printf("%-9s %-6s %-11s %-11s %5d %7.3f %7.3f %7.3f %7.3f %7.3f %7.3f %8.4f %7.2f\n",
                sum.set.c_str(), sum.pose.c_str(), sum.energy.c_str(), sum.solver.c_str(), n,
                sum.all.mean / n, sum.all.median / n, sum.all.p95 / n, sum.visible.mean / n,
                width_n > 0 ? width / width_n : NAN, lmk_n > 0 ? lmk / lmk_n : NAN, sum.rms_mm / n,
                sum.fit_seconds / n);
  }
}

// Per set, energy and solver with both poses: the pose penalty per case (error from SICP's pose
// minus from the exact one), median and worst.
void PrintPosePenalty(const std::vector<Row>& rows) {
  std::map<std::string, std::vector<double>> penalties;
  for (const Row& sicp : rows) {
    if (sicp.pose != "sicp") continue;
    for (const Row& exact : rows) {
      if (exact.pose == "exact" && exact.set == sicp.set && exact.name == sicp.name &&
          exact.energy == sicp.energy && exact.solver == sicp.solver) {
        penalties[sicp.set + " " + sicp.energy + " " + sicp.solver].push_back(sicp.all.mean -
                                                                              exact.all.mean);
      }
    }
  }
  if (penalties.empty()) return;
  std::printf("\npose penalty (mean error from SICP's pose minus from the exact pose, mm)\n");
  for (auto& [key, values] : penalties) {
    std::sort(values.begin(), values.end());
    std::printf("%-34s cases %3zu  median %7.3f  worst %7.3f\n", key.c_str(), values.size(),
                values[values.size() / 2], values.back());
  }
}

// A fit's wall time per iteration, in ms: closest-point pairs (with the extra searches of
// rejected extrapolations), numeric factorisations, low-rank factor updates, triangular solves,
// and the rest (energies, normals, extrapolation); the one-time setup is left out.
struct IterationSplit {
  double pairs_ms = 0.0, factorization_ms = 0.0, update_ms = 0.0, solve_ms = 0.0, rest_ms = 0.0,
         total_ms = 0.0;
  std::string Format() const {
    char text[200];
    std::snprintf(text, sizeof(text),
                  "pairs %.1f + factorisation %.1f + updates %.1f + solves %.1f + rest %.1f = %.1f",
                  pairs_ms, factorization_ms, update_ms, solve_ms, rest_ms, total_ms);
    return text;
  }
  nlohmann::json ToJson() const {
    return {{"pairs", pairs_ms},    {"factorisation", factorization_ms},
            {"updates", update_ms}, {"solves", solve_ms},
            {"rest", rest_ms},      {"total", total_ms}};
  }
};

IterationSplit SplitOf(const FitResult& fit) {
  IterationSplit split;
  if (fit.iterations == 0) return split;
  const double per = 1e3 / fit.iterations;
  split.total_ms = per * (fit.seconds - fit.setup_seconds);
  split.pairs_ms = per * fit.pair_seconds;
  split.factorization_ms = per * fit.factorization_seconds;
  split.update_ms = per * fit.update_seconds;
  // Ceres' solves are not split.
  split.solve_ms =
      per * (fit.triangular_solve_seconds > 0.0 ? fit.triangular_solve_seconds : fit.solve_seconds);
  split.rest_ms =
      split.total_ms - split.pairs_ms - split.factorization_ms - split.update_ms - split.solve_ms;
  return split;
}

// Align + fit of the ICT template on a ~100k-point scan: the closed form solving every iteration
// exactly (the baseline), with the flags' kept factors (ShellFitOptions::factor_reuse; ratio 8
// when the flags solve exactly), and Ceres.
nlohmann::json RunSpeed(const ShellFitOptions& base, const SicpOptions& sicp_options,
                        const std::vector<std::string>& solvers) {
  std::vector<BenchCase> cases = IctCases(1);
  const BenchCase& c = cases.front();
  std::printf("\nspeed: ICT template (%d vertices) on a scan of %s (%d vertices)\n",
              c.template_mesh->num_vertices(), c.name.c_str(), c.scan.num_vertices());
  nlohmann::json result = nlohmann::json::array();
  double closed_form_seconds = NAN;
  struct Run {
    std::string solver;
    double reuse_ratio;
  };
  std::vector<Run> runs;
  for (const std::string& solver : solvers) {
    runs.push_back({solver, 1.0});
    if (solver == "closed_form") {
      runs.push_back(
          {"kept_factor", base.factor_reuse.max_ratio > 1.0 ? base.factor_reuse.max_ratio : 8.0});
    }
  }
  // A first fit warms the allocator's pages, so that no timed row pays the process's first page
  // faults (they made the first of two identical fits ~10 % slower).
  Fit(*c.template_mesh, c.scan, Align(*c.template_mesh, c.scan, sicp_options).scan_from_template,
      base);
  for (const Run& run : runs) {
    const std::string& solver = run.solver;
    ShellFitOptions options = base;
    options.solver =
        ParseFitSolver(solver == "kept_factor" ? "closed_form" : solver, "--bench_fit_solvers");
    options.factor_reuse.max_ratio = run.reuse_ratio;
    const Stopwatch stopwatch;
    const double start_cpu = CpuSeconds();
    const AlignResult align = Align(*c.template_mesh, c.scan, sicp_options);
    const double align_seconds = stopwatch.Seconds();
    const FitResult fit =
        FitSession(*c.template_mesh, FitRestPose(align, StretchedRestFromFlags()), options, nullptr)
            .Fit(c.scan);
    const double total = stopwatch.Seconds(), total_cpu = CpuSeconds() - start_cpu;
    if (solver == "closed_form") closed_form_seconds = total;
    std::printf("  %-11s %s energy: align %.3f s + fit %.3f s = %.3f s wall, %.3f s CPU",
                solver.c_str(), fit.energy_name.c_str(), align_seconds, fit.seconds, total,
                total_cpu);
    if (std::isfinite(closed_form_seconds) && solver != "closed_form") {
      std::printf(" (%.2fx the closed form's wall time)", total / closed_form_seconds);
    }
    std::printf("; setup %.3f, pairs %.3f, solve %.3f; peak memory so far %.0f MB\n",
                fit.setup_seconds, fit.pair_seconds, fit.solve_seconds, PeakMemoryMb());
    if (fit.shell_system != nullptr && solver != "ceres") {
      std::printf("    %d factorisations, %d of them during the stage before (%.3f s there)\n",
                  fit.shell_system->num_factorizations(),
                  fit.shell_system->num_factorizations_ahead(),
                  fit.shell_system->factorization_ahead_seconds());
    }
    const IterationSplit split = SplitOf(fit);
    if (solver != "ceres") {
      std::printf("    per iteration (ms, %d iterations): %s\n", fit.iterations,
                  split.Format().c_str());
    }
    std::printf("    stage seconds:");
    nlohmann::json stages = nlohmann::json::array();
    for (const StageReport& s : fit.stages) {
      std::printf(" %.3f", s.seconds);
      stages.push_back(s.seconds);
    }
    std::printf("\n");
    const ShellSystem* system = fit.shell_system.get();
    result.push_back({{"solver", solver},
                      {"factor_reuse_ratio", run.reuse_ratio},
                      {"energy", fit.energy_name},
                      {"align_seconds", align_seconds},
                      {"fit_seconds", fit.seconds},
                      {"total_seconds", total},
                      {"total_cpu_seconds", total_cpu},
                      {"setup_seconds", fit.setup_seconds},
                      {"pair_seconds", fit.pair_seconds},
                      {"solve_seconds", fit.solve_seconds},
                      {"factorizations", system ? system->num_factorizations() : 0},
                      {"factorizations_ahead", system ? system->num_factorizations_ahead() : 0},
                      {"stage_seconds", stages},
                      {"iteration_ms", split.ToJson()},
                      {"peak_memory_mb", PeakMemoryMb()}});
  }
  return result;
}

int RunBenchFit(const std::vector<std::string>& positional) {
  if (!positional.empty())
    ThrowExpected("facefit bench-fit", "flags only", "'" + positional[0] + "'");
  if (FLAGS_bench_fit_cases < 1 || FLAGS_bench_fit_cases > 57) {
    ThrowExpected("--bench_fit_cases", "an integer in [1, 57]",
                  std::to_string(FLAGS_bench_fit_cases));
  }
  if (FLAGS_bench_fit_ceres_cases < 0 || FLAGS_bench_fit_ceres_cases > 57) {
    ThrowExpected("--bench_fit_ceres_cases", "an integer in [0, 57]",
                  std::to_string(FLAGS_bench_fit_ceres_cases));
  }
  const auto sets = SplitList(FLAGS_bench_fit_sets, "--bench_fit_sets",
                              {"synth", "meshmonk", "ict", "head", "demoface", "speed"});
  const auto poses = SplitList(FLAGS_bench_fit_poses, "--bench_fit_poses", {"exact", "sicp"});
  const auto energies =
      SplitList(FLAGS_bench_fit_energies, "--bench_fit_energies", {"paper", "variational"});
  const auto solvers =
      SplitList(FLAGS_bench_fit_solvers, "--bench_fit_solvers", {"closed_form", "ceres"});
  if (!FLAGS_bench_fit_out.empty()) CheckOutputIsNotInput(FLAGS_bench_fit_out, {});
  const ShellFitOptions base = ShellFitOptionsFromFlags();
  const SicpOptions sicp_options = SicpOptionsFromFlags();
  std::printf(
      "facefit bench-fit: schedule ks %g -> %g, kb %g -> %g, kc %g, %d stages x %d "
      "iterations (taper %g); normalisation %s; rejections re-decided every %s\n",
      base.schedule.ks_start, base.schedule.ks_end, base.schedule.kb_start, base.schedule.kb_end,
      base.schedule.kc, base.schedule.stages, base.schedule.iterations_per_stage,
      base.schedule.iteration_taper, ShellNormalizationName(base.operators.normalization).c_str(),
      RejectionRefreshName(base.rejection_refresh).c_str());

  nlohmann::json out;
  std::vector<Row> rows;
  bool header = false;
  for (const std::string& set : sets) {
    if (set == "speed") continue;
    std::vector<BenchCase> cases;
    if (set == "synth") cases = SynthCases(FLAGS_bench_fit_cases);
    if (set == "meshmonk") cases = MeshMonkCases(FLAGS_bench_fit_cases);
    if (set == "ict") cases = IctCases(FLAGS_bench_fit_cases);
    if (set == "head") cases = HeadCases(FLAGS_bench_fit_cases);
    if (set == "demoface") cases.push_back(DemoFaceCase());
    if (!header) PrintRowHeader(), header = true;
    for (size_t k = 0; k < cases.size(); ++k) {
      for (const std::string& pose : poses) {
        for (const std::string& energy : energies) {
          for (const std::string& solver : solvers) {
            if (solver == "ceres" && static_cast<int>(k) >= FLAGS_bench_fit_ceres_cases) continue;
            if (pose == "exact" && !cases[k].has_reference_pose) continue;
            ShellFitOptions options = base;
            options.shell.energy = ParseShellEnergy(energy, "--bench_fit_energies");
            options.solver = ParseFitSolver(solver, "--bench_fit_solvers");
            Row row = RunCase(cases[k], pose, options, sicp_options);
            PrintRow(row);
            std::fflush(stdout);
            rows.push_back(row);
            out["rows"].push_back(RowToJson(row));
          }
        }
      }
    }
  }
  if (!rows.empty()) {
    PrintSummary(rows);
    PrintPosePenalty(rows);
  }
  if (std::find(sets.begin(), sets.end(), "speed") != sets.end()) {
    out["speed"] = RunSpeed(base, sicp_options, solvers);
  }
  out["peak_memory_mb"] = PeakMemoryMb();
  std::printf("peak memory %.0f MB\n", PeakMemoryMb());
  if (!FLAGS_bench_fit_out.empty()) WriteFileAtomically(FLAGS_bench_fit_out, out.dump(2) + "\n");
  return 0;
}

}  // namespace

FACEFIT_REGISTER_COMMAND(
    "bench-fit", "Benchmark the shell fit: accuracy vs ground truth and speed",
    "[--bench_fit_sets=synth,meshmonk,ict,demoface,speed] [--flagfile=configs/paper.flags]",
    {"cmd_bench_fit.cc", "flags_fit.cc", "flags_sicp.cc", "flags_loss.cc"}, RunBenchFit);

}  // namespace facefit::app
