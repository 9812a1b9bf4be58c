// facefit bench-align: success rate, error and time of the automatic alignment (pipeline/align.h)
// over generated scans with scalp, hair, ears, neck, shoulders, holes and noise, in random units
// and scale ratios 1e-3..1e3, heads turned up to 30 degrees; every configuration scored on the
// same cases in the same run. Also the landmark error on MeshMonk's real demoFace.
//
// Case sets (each --bench_align_per_set cases; synth-scan's virtual scanner, synth/synth_case.h):
//   synth_mean      the synthetic template's own face wearing a random expression: the true
//                   similarity is exact (the scanner's scan_from_template).
//   synth_identity  a random synthetic identity: no similarity maps the template onto another
//                   face exactly; the truth is the least-squares similarity between template and
//                   true face vertices (same topology), as for simpop.
//   ict             scan-mesh of the ICT-FaceKit expressions, ICT neutral as template (cm); the
//                   truth is the scanner's (the expressions share the neutral's head frame).
//   simpop          scan-mesh of MeshMonk's simulated faces, MeshMonk's Template (mm); truth by
//                   least squares over the vertices.
//   head            whole heads of other people (synth/head_case.h: ict-head identities, an
//                   anisotropic scale, a third with expressions, yaw and pitch up to 20 deg, roll
//                   up to 10, units mm/cm/m), the ICT neutral as template; truth by least squares
//                   over the template's vertices. Also scored by the pose penalty: the fit's mean
//                   vertex error from the configuration's pose minus the same fit's from the truth;
//                   its reference row, from the alignment on the true face alone, is the floor of
//                   a pose taken from the face's surface.
//   face_capture    face-only captures in an unknown frame: the head set's scans cut to a ball
//                   around the face (as BU-3DFE and Spacetime Faces crop them: forehead to chin,
//                   no scalp, ears or neck) and turned by a uniformly random rotation (a camera's
//                   frame, no prior on which way is up); scored as the head set.
// Success: rotation error < 2 deg, scale error < 2 %, error of the template's centroid < 2 % of
// the face width (x extent of the template), all against the truth above.

#include <gflags/gflags.h>
#include <glog/logging.h>

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "apps/command.h"
#include "apps/flags_common.h"
#include "apps/flags_fit.h"
#include "apps/scan_fit.h"
#include "facefit/io/landmarks.h"
#include "facefit/io/read_mesh.h"
#include "facefit/mesh/topology.h"
#include "facefit/pipeline/align.h"
#include "facefit/pipeline/fit.h"
#include "facefit/pipeline/pose_refine.h"
#include "facefit/pipeline/verdict.h"
#include "facefit/synth/face_model.h"
#include "facefit/synth/head_case.h"
#include "facefit/synth/synth_case.h"
#include "facefit/util/errors.h"
#include "facefit/util/stopwatch.h"
#include "solvers/closed_form/umeyama.h"

DEFINE_int32(bench_align_per_set, 16, "Cases per case set (>= 1).");
DEFINE_string(bench_align_sets, "synth_mean,synth_identity,ict,simpop,head,face_capture",
              "Comma-separated case sets. Options are: "
              "synth_mean|synth_identity|ict|simpop|head|face_capture (ict, simpop, head and "
              "face_capture need the shared data folder).");
DEFINE_string(bench_align_configs, "all",
              "Comma-separated configurations to score, or 'all'. Options are: default|ceres|"
              "point_to_point|loss_none|loss_cauchy|loss_soft_l1|loss_arctan|loss_tukey|"
              "no_symmetric|no_mirror|no_stretch|centroid_start|refine_by_fit|paper|plain_icp.");
DEFINE_bool(bench_align_identifiability, false,
            "Also print, for every synth_identity and simpop case, how far the surface determines "
            "the least-squares truth: the stretches of the best affine map, SICP on the scan and "
            "on the true face alone, and 10 rounds of probe fit + similarity started at the truth "
            "(about 10 s more per case).");
DEFINE_string(bench_align_data_dir, "",
              "Shared data folder (ict-face/, meshmonk/); empty: $FACEFIT_DATA_DIR, else "
              "../shared/data from the working directory.");

namespace facefit::app {
namespace {

std::vector<std::string> SplitCommas(const std::string& text) {
  std::vector<std::string> items;
  std::stringstream in(text);
  std::string item;
  while (std::getline(in, item, ',')) {
    if (!item.empty()) items.push_back(item);
  }
  return items;
}

double Width(const Mesh& mesh) {
  return mesh.positions.col(0).maxCoeff() - mesh.positions.col(0).minCoeff();
}

// Least-squares similarity from the template's vertices to the true face's (same topology).
Sim3 VertexProcrustes(const Mesh& template_mesh, const Points& true_positions) {
  Sim3 truth;
  CHECK(EstimateSimilarityPointToPoint(template_mesh.positions, true_positions,
                                       Eigen::VectorXd::Ones(template_mesh.num_vertices()), {},
                                       true, &truth));
  return truth;
}

struct Config {
  std::string name;
  std::string description;
  SicpOptions options;
  // Rounds of pipeline/pose_refine.h after SICP (probe fits with the default fit options).
  int refine_rounds = 0;
};

// Align, then (refine_rounds > 0) re-estimate the pose from probe fits; times include both.
AlignResult AlignWith(const Config& config, const Mesh& template_mesh, const Mesh& scan) {
  AlignResult result = Align(template_mesh, scan, config.options);
  if (config.refine_rounds > 0) {
    PoseRefineOptions refine;
    refine.rounds = config.refine_rounds;
    const PoseRefineResult refined = RefinePoseByFit(
        template_mesh, SurfaceIndex(scan), result.scan_from_template, ShellFitOptions(), refine);
    result.scan_from_template = refined.scan_from_template;
    result.stretched = StretchedSimilarity::FromSim3(refined.scan_from_template);
    result.seconds += refined.seconds;
  }
  return result;
}

// The paper's SICP as written, except 2000 sampled vertices instead of all, which keeps 100
// iterations affordable here and does not change where eq. 3 leads.
SicpOptions PaperOptions() {
  SicpOptions options = PaperSicpOptions();
  options.sample = 2000;
  return options;
}

std::vector<Config> AllConfigs() {
  std::vector<Config> configs;
  const SicpOptions defaults;
  configs.push_back({"default", "global start, point-to-plane, huber, rejection, symmetric", defaults});
  SicpOptions options = defaults;
  options.solver = SicpSolver::kCeres;
  configs.push_back({"ceres", "default with Ceres solves", options});
  options = defaults;
  options.residual = SicpResidual::kPointToPoint;
  configs.push_back({"point_to_point", "default with point-to-point residuals", options});
  for (const char* loss : {"none", "cauchy", "soft_l1", "arctan", "tukey"}) {
    options = defaults;
    options.loss = loss;
    configs.push_back({std::string("loss_") + loss, std::string("default with --loss=") + loss, options});
  }
  options = defaults;
  options.symmetric = false;
  configs.push_back({"no_symmetric", "default without scan-to-template pairs", options});
  options = defaults;
  options.mirror = false;
  configs.push_back({"no_mirror", "default without the mirror-plane step", options});
  options = defaults;
  options.stretch = false;
  configs.push_back({"no_stretch", "default without the stretch step", options});

  options = defaults;
  options.init = SicpInit::kCentroid;
  configs.push_back({"centroid_start", "default refinement from eq. 3's start", options});
  configs.push_back({"refine_by_fit", "default, then 2 rounds of probe fit + similarity (pose_refine.h)",
                     defaults, 2});
  configs.push_back({"paper", "eq. 3 start, plain point-to-point SICP, no rejection", PaperOptions()});
  options = PaperOptions();
  options.estimate_scale = false;
  configs.push_back({"plain_icp", "paper without scale (rigid ICP, s = 1)", options});
  return configs;
}

struct BenchCase {
  std::string set;
  std::string name;
  const Mesh* template_mesh = nullptr;
  Mesh scan;
  Mesh true_face;  // The true face alone, template topology, scan frame.
  Sim3 truth;      // scan_from_template.
  double mm_per_unit = 1.0;  // Of the scan.
  std::string description;   // What the case is (head cases).
};

struct Outcome {
  double rotation_deg = 0.0, scale = 0.0, translation = 0.0, seconds = 0.0;
  double cpu_seconds = 0.0;  // Process CPU time of the Align call (all threads).
  double index_seconds = 0.0, search_seconds = 0.0;  // Parts of `seconds`.
  bool success = false;
  // Head cases: mean vertex error (mm) of the default fit from this pose, and that minus the
  // same fit's from the truth (the pose penalty); NaN elsewhere. The penalty also over the
  // template's core and over the rest of it, its outline (FitErrors).
  double fit_error_mm = NAN, pose_penalty_mm = NAN;
  double core_penalty_mm = NAN, outline_penalty_mm = NAN;
  FitVerdict verdict;  // Of the fit from this pose (head cases).
};

// Mean vertex error (mm) of a fit against the true face: over every template vertex, over the
// template's core (VerdictTemplate::core: off its openings, farthest from its outline) and over
// the rest, the outline (on the ICT template: neck, ears, temples, the forehead's top), where the
// surface has the least to hold a vertex in place along it.
struct FitErrors {
  double all = NAN, core = NAN, outline = NAN;
};

// The errors of the fit (the fit flags' options) from `rest_pose`, split by `judged` (the case's
// template as the verdict sees it), and, when `verdict` is given, the fit's verdict with
// `aligned` the alignment `rest_pose` came from.
FitErrors FitErrorsMm(const BenchCase& c, const VerdictTemplate& judged,
                      const StretchedSimilarity& rest_pose, const ShellFitOptions& options,
                      const AlignResult* aligned = nullptr, FitVerdict* verdict = nullptr) {
  const FitResult fit = FitSession(*c.template_mesh, rest_pose, options, nullptr).Fit(c.scan);
  if (verdict != nullptr) {
    CHECK(aligned != nullptr);
    *verdict = JudgeFit(*c.template_mesh, judged, aligned->stretched, fit, aligned->warning,
                        VerdictOptions());
  }
  const Eigen::VectorXd error =
      (fit.fitted.positions - c.true_face.positions).rowwise().norm() * c.mm_per_unit;
  double core_sum = 0.0, outline_sum = 0.0;
  int core = 0;
  for (Eigen::Index i = 0; i < error.size(); ++i) {
    (judged.core[i] ? core_sum : outline_sum) += error[i];
    core += judged.core[i];
  }
  const Eigen::Index outline = error.size() - core;
  return {error.mean(), core > 0 ? core_sum / core : NAN,
          outline > 0 ? outline_sum / outline : NAN};
}

// `outcome`'s fit errors and penalties against the fit from the truth.
void SetPenalty(const FitErrors& fit, const FitErrors& truth, Outcome* outcome) {
  outcome->fit_error_mm = fit.all;
  outcome->pose_penalty_mm = fit.all - truth.all;
  outcome->core_penalty_mm = fit.core - truth.core;
  outcome->outline_penalty_mm = fit.outline - truth.outline;
}

Outcome Score(const BenchCase& c, const AlignResult& result) {
  const Mesh& tmpl = *c.template_mesh;
  const Eigen::Vector3d centroid = tmpl.positions.colwise().mean().transpose();
  Outcome outcome;
  outcome.rotation_deg = RotationAngleDeg(c.truth.rotation, result.scan_from_template.rotation);
  outcome.scale = std::abs(result.scan_from_template.scale / c.truth.scale - 1.0);
  outcome.translation = (result.scan_from_template * centroid - c.truth * centroid).norm() /
                        (c.truth.scale * Width(tmpl));
  outcome.seconds = result.seconds;
  outcome.index_seconds = result.index_seconds;
  outcome.search_seconds = result.search_seconds;
  outcome.success = outcome.rotation_deg < 2.0 && outcome.scale < 0.02 && outcome.translation < 0.02;
  return outcome;
}

double Median(std::vector<double> values) {
  if (values.empty()) return 0.0;
  std::sort(values.begin(), values.end());
  const size_t n = values.size();
  return n % 2 == 1 ? values[n / 2] : 0.5 * (values[n / 2 - 1] + values[n / 2]);
}

double Percentile(std::vector<double> values, double p) {
  if (values.empty()) return 0.0;
  std::sort(values.begin(), values.end());
  return values[std::min(values.size() - 1, static_cast<size_t>(p * (values.size() - 1) + 0.5))];
}

// The cases of all requested sets, generated one at a time (a case is ~100k vertices; holding
// all of them at once would cost gigabytes).
class CaseSource {
 public:
  CaseSource(const std::vector<std::string>& sets, int per_set, const std::string& data_dir,
             std::uint64_t seed)
      : per_set_(per_set), seed_(seed) {
    for (const std::string& set : sets) {
      if (set == "synth_mean" || set == "synth_identity") {
        if (!model_) {
          model_ = std::make_unique<FaceModel>();
          synth_template_ = model_->template_mesh();
        }
      } else if (set == "ict") {
        if (data_dir.empty()) {
          std::cout << "note: no shared data folder, set ict skipped\n";
          continue;
        }
        ict_template_ = ReadMesh(data_dir + "/ict-face/neutral.obj");
        std::vector<std::string> names;
        for (const auto& entry : std::filesystem::directory_iterator(data_dir + "/ict-face/expressions")) {
          if (entry.path().extension() == ".obj") names.push_back(entry.path().string());
        }
        std::sort(names.begin(), names.end());
        ict_faces_ = names;
      } else if (set == "head" || set == "face_capture") {
        if (data_dir.empty()) {
          std::cout << "note: no shared data folder, set " << set << " skipped\n";
          continue;
        }
        if (ict_template_.num_vertices() == 0) {
          ict_template_ = ReadMesh(data_dir + "/ict-face/neutral.obj");
        }
        if (head_model_ == nullptr) {
          head_model_ = std::make_unique<HeadModel>(ReadHeadModel(data_dir + "/ict-head"));
          face_core_ = MakeVerdictTemplate(ict_template_, VerdictOptions()).core;
        }
      } else if (set == "simpop") {
        if (data_dir.empty()) {
          std::cout << "note: no shared data folder, set simpop skipped\n";
          continue;
        }
        simpop_template_ = ReadMesh(data_dir + "/meshmonk/Template.obj");
        for (int i = 1; i <= 10; ++i) {
          std::ostringstream name;
          name << data_dir << "/meshmonk/simulated_faces/SIMPOP_" << std::setw(2)
               << std::setfill('0') << i << ".obj";
          simpop_faces_.push_back(name.str());
        }
      } else {
        ThrowExpected("--bench_align_sets",
                      "names among synth_mean|synth_identity|ict|simpop|head|face_capture",
                      "'" + set + "'");
      }
      sets_.push_back(set);
    }
  }

  // face_capture: keeps the scan's triangles inside a ball around the true face's core (the
  // verdict's core: nose, eyes, mouth) of 1.35 times the core's own radius, which reaches from
  // the forehead to the chin; then turns scan and truth by a uniformly random rotation.
  static void CutToTheFaceInACameraFrame(const std::vector<bool>& face_core, ScanCase* scan_case,
                                         Random* random) {
    const Points& truth = scan_case->ground_truth.positions;
    Eigen::RowVector3d centre = Eigen::RowVector3d::Zero();
    int core = 0;
    for (int i = 0; i < truth.rows(); ++i) {
      if (!face_core[i]) continue;
      centre += truth.row(i);
      ++core;
    }
    centre /= core;
    double core_radius = 0.0;
    for (int i = 0; i < truth.rows(); ++i) {
      if (face_core[i]) core_radius = std::max(core_radius, (truth.row(i) - centre).norm());
    }
    constexpr double kBallOverCore = 1.35;
    Mesh& scan = scan_case->scan;
    std::vector<bool> inside(scan.num_vertices());
    for (int i = 0; i < scan.num_vertices(); ++i) {
      inside[i] = (scan.positions.row(i) - centre).norm() < kBallOverCore * core_radius;
    }
    Mesh cut;
    cut.positions = scan.positions;
    std::vector<int> kept;
    for (int f = 0; f < scan.num_triangles(); ++f) {
      const auto t = scan.triangles.row(f);
      if (inside[t(0)] && inside[t(1)] && inside[t(2)]) kept.push_back(f);
    }
    cut.triangles.resize(static_cast<int>(kept.size()), 3);
    for (size_t k = 0; k < kept.size(); ++k) cut.triangles.row(k) = scan.triangles.row(kept[k]);
    Mesh cleaned = RemoveDegenerateAndUnreferenced(cut).mesh;
    scan.positions = std::move(cleaned.positions);
    scan.triangles = std::move(cleaned.triangles);
    // Four standard normals, normalised: a quaternion uniform on the 3-sphere, so a rotation
    // uniform over SO(3).
    Eigen::Vector4d q;
    for (int k = 0; k < 4; ++k) q(k) = random->Normal();
    const Eigen::Matrix3d turn = Eigen::Quaterniond(q.normalized()).toRotationMatrix();
    scan.positions = scan.positions * turn.transpose();
    scan_case->ground_truth.positions = scan_case->ground_truth.positions * turn.transpose();
  }

  int size() const { return per_set_ * static_cast<int>(sets_.size()); }
  const std::vector<std::string>& sets() const { return sets_; }

  BenchCase Make(int index) const {
    const std::string& set = sets_[index / per_set_];
    const int i = index % per_set_;
    const std::uint64_t seed = seed_ + 1000 * (index / per_set_) + i;
    Random random(seed, 7);
    CaseOptions options;  // Scalp, hair, ears, neck, shoulders, holes, noise, 30 degree turns.
    const char* units[] = {"mm", "cm", "m"};
    options.unit = units[random.UniformInt(3)];
    // Template-to-scan scale ratio log-uniform over [1e-3, 1e3].
    const double ratio = std::pow(10.0, random.Uniform(-3.0, 3.0));
    BenchCase c;
    c.set = set;
    ScanCase scan_case;
    if (set == "head" || set == "face_capture") {
      HeadCase head = MakeHeadCase(*head_model_, ict_template_, seed);
      scan_case = std::move(head.scan_case);
      if (set == "face_capture") CutToTheFaceInACameraFrame(face_core_, &scan_case, &random);
      c.template_mesh = &ict_template_;
      c.name = set + "/" + std::to_string(i);
      c.description = head.description;
      options.unit = scan_case.unit;  // What the head case drew, for mm_per_unit below.
      options.scale_ratio = 1.0;
    } else if (set == "synth_mean" || set == "synth_identity") {
      SynthFaceOptions face;
      face.mean_identity = set == "synth_mean";
      if (face.mean_identity) {
        const std::vector<std::string>& names = ExpressionNames();
        face.expression[names[random.UniformInt(static_cast<int>(names.size()))]] = random.Uniform();
      }
      options.scale_ratio = std::clamp(ratio / options.ScanUnitsPerMm(), 1e-3, 1e3);
      scan_case = MakeSynthScanCase(*model_, face, options, seed);
      c.template_mesh = &synth_template_;
      c.name = set + "/" + std::to_string(i);
    } else {
      const bool ict = set == "ict";
      const std::vector<std::string>& faces = ict ? ict_faces_ : simpop_faces_;
      const std::string& path = faces[(i * faces.size()) / per_set_ % faces.size()];
      const Mesh face = ReadMesh(path);
      const FaceScene scene =
          MeshFaceScene(face, MeshFrameOptions(), FaceColorMode::kSkin, SynthSkin(seed));
      options.scale_ratio =
          std::clamp(ratio / (options.ScanUnitsPerMm() * scene.canonical_from_face.scale), 1e-3, 1e3);
      scan_case = MakeScanCase(scene, options, seed);
      c.template_mesh = ict ? &ict_template_ : &simpop_template_;
      c.name = set + "/" + std::filesystem::path(path).stem().string();
    }
    c.truth = set == "synth_mean" || set == "ict"
                  ? scan_case.scan_from_template
                  : VertexProcrustes(*c.template_mesh, scan_case.ground_truth.positions);
    // Keep only what alignment and fit read.
    c.scan.positions = std::move(scan_case.scan.positions);
    c.scan.triangles = std::move(scan_case.scan.triangles);
    c.mm_per_unit = 1.0 / options.ScanUnitsPerMm();
    c.true_face.positions = std::move(scan_case.ground_truth.positions);
    c.true_face.triangles = std::move(scan_case.ground_truth.triangles);
    return c;
  }

 private:
  int per_set_;
  std::uint64_t seed_;
  std::vector<std::string> sets_;
  std::unique_ptr<FaceModel> model_;
  std::unique_ptr<HeadModel> head_model_;
  std::vector<bool> face_core_;  // The ICT template's core (face_capture's ball).
  Mesh synth_template_, ict_template_, simpop_template_;
  std::vector<std::string> ict_faces_, simpop_faces_;
};

std::string DataDir() {
  std::string dir = FLAGS_bench_align_data_dir;
  if (dir.empty()) {
    const char* env = std::getenv("FACEFIT_DATA_DIR");
    dir = env != nullptr && *env != '\0' ? env : "../shared/data";
  }
  return std::filesystem::is_directory(dir) ? dir : "";
}

std::string Fixed(double value, int digits) {
  std::ostringstream out;
  out << std::fixed << std::setprecision(digits) << value;
  return out.str();
}

double SignedScalePercent(const Sim3& pose, const Sim3& truth) {
  return 100.0 * (pose.scale / truth.scale - 1.0);
}

// One row of the identifiability table (--bench_align_identifiability) for a case whose truth is
// a least-squares similarity. Three witnesses of what the surface alone determines:
// - the stretches of the best affine map template -> true face, relative to the truth's scale:
//   an anisotropic face has no single scale, only a range of defensible ones;
// - SICP on the scan and on the true face alone (no artefacts, no distractors);
// - probe fit + similarity (pose_refine.h) started at the truth: if the surface and the shell's
//   smoothness pinned the truth, the rounds would stay there; where they settle is the pose a
//   fit-based aligner converges to, however good its start.
struct IdentifiabilityRow {
  std::string text;  // A markdown table row.
  bool sicp_outside_affine = false;
  bool settled_fails = false;  // The last round from the truth fails the success criterion.
};

constexpr int kIdentifiabilityRounds = 10;

IdentifiabilityRow Identifiability(const BenchCase& c, const AlignResult& true_face_alone) {
  const Mesh& tmpl = *c.template_mesh;
  const Eigen::RowVector3d template_mean = tmpl.positions.colwise().mean();
  const Eigen::RowVector3d face_mean = c.true_face.positions.colwise().mean();
  const Eigen::MatrixXd x = tmpl.positions.rowwise() - template_mean;
  const Eigen::MatrixXd y = c.true_face.positions.rowwise() - face_mean;
  // y_i = A x_i in the least-squares sense; its singular values, smallest first.
  const Eigen::Matrix3d affine = (x.transpose() * x).ldlt().solve(x.transpose() * y).transpose();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> gram(affine.transpose() * affine);
  const Eigen::Vector3d stretches = gram.eigenvalues().cwiseSqrt() / c.truth.scale;
  const double low = 100.0 * (stretches(0) - 1.0), high = 100.0 * (stretches(2) - 1.0);
  const double sicp_scale =
      SignedScalePercent(Align(tmpl, c.scan, SicpOptions()).scan_from_template, c.truth);
  PoseRefineOptions refine;
  refine.rounds = kIdentifiabilityRounds;
  refine.probe_stages = ShellFitOptions().schedule.stages;
  refine.tolerance = 0.0;
  const PoseRefineResult refined =
      RefinePoseByFit(tmpl, SurfaceIndex(c.scan), c.truth, ShellFitOptions(), refine);
  IdentifiabilityRow row;
  row.sicp_outside_affine = sicp_scale < low || sicp_scale > high;
  std::ostringstream text;
  text << "| " << c.name << " | " << Fixed(low, 1) << " .. " << Fixed(high, 1) << " | "
       << Fixed(sicp_scale, 2) << (row.sicp_outside_affine ? " (outside)" : "") << " | "
       << Fixed(SignedScalePercent(true_face_alone.scan_from_template, c.truth), 2);
  for (int round : {1, 3, kIdentifiabilityRounds}) {
    if (round > static_cast<int>(refined.history.size())) {
      text << " | -";
      continue;
    }
    AlignResult settled;
    settled.scan_from_template = refined.history[round - 1];
    const Outcome outcome = Score(c, settled);
    text << " | " << Fixed(outcome.rotation_deg, 2) << " / "
         << Fixed(SignedScalePercent(settled.scan_from_template, c.truth), 2) << " / "
         << Fixed(100.0 * outcome.translation, 2) << (outcome.success ? "" : " (fails)");
    row.settled_fails = !outcome.success;
  }
  text << " |\n";
  row.text = text.str();
  return row;
}

// MeshMonk's real demoFace with Template.obj. DemoFaceLandmarks.csv does not lie on
// demoFace.obj (its points are ~47 mm from the surface: another frame), so the landmark error is
// measured up to a rigid motion: the aligned template's landmarks (the files hold 5 rows each,
// though the data README announces 10) against the demo's after
// the best rotation and translation between the two sets. That keeps the scale error and the
// shape of the correspondence, and drops whatever rigid motion separates the two frames. The
// alignment is also repeated on the demo face moved by 4 random similarities: a robust aligner
// gives the same answer every time (reported as the worst deviation from the as-given run).
void DemoFace(const std::string& data_dir, const std::vector<Config>& configs) {
  const std::string dir = data_dir + "/meshmonk/";
  const Mesh tmpl = ReadMesh(dir + "Template.obj");
  const Mesh demo = ReadMesh(dir + "demoFace.obj");
  const Points template_landmarks = ReadLandmarkCsv(dir + "TemplateLandmarks.csv");
  const Points demo_landmarks = ReadLandmarkCsv(dir + "DemoFaceLandmarks.csv");
  const Eigen::VectorXd ones = Eigen::VectorXd::Ones(template_landmarks.rows());
  auto rigid_residual = [&](const Points& landmarks) {
    Sim3 rigid;
    CHECK(EstimateSimilarityPointToPoint(landmarks, demo_landmarks, ones, {}, false, &rigid));
    return (rigid.Apply(landmarks) - demo_landmarks).rowwise().norm().mean();
  };
  Sim3 oracle;
  CHECK(EstimateSimilarityPointToPoint(template_landmarks, demo_landmarks, ones, {}, true, &oracle));
  const double oracle_error =
      (oracle.Apply(template_landmarks) - demo_landmarks).rowwise().norm().mean();

  std::vector<Sim3> moves;
  Random random(FLAGS_seed, 9);
  for (int k = 0; k < 4; ++k) {
    Sim3 move;
    move.scale = std::pow(10.0, random.Uniform(-3.0, 3.0));
    move.rotation = Eigen::AngleAxisd(random.Uniform(0.0, 30.0) * M_PI / 180.0, random.UnitVector())
                        .toRotationMatrix();
    move.translation = random.UnitVector() * 500.0 * move.scale;
    moves.push_back(move);
  }
  const Eigen::Vector3d centroid = tmpl.positions.colwise().mean().transpose();
  const double width = Width(tmpl);
  std::cout << "\nMeshMonk demoFace.obj (real scan, " << demo.num_vertices()
            << " vertices, mm) with Template.obj: mean error of the " << template_landmarks.rows()
            << " landmarks up to a rigid motion (mm; the best similarity of the landmark sets themselves leaves "
            << Fixed(oracle_error, 2)
            << " mm), and the worst change of the result when the scan is moved by 4 random "
               "similarities (30 deg, scale 1e-3..1e3):\n\n"
            << "| config | landmarks (mm) | scale | inliers | moved: rotation (deg) | moved: scale "
               "(%) | moved: centroid (% width) | time (s) |\n|---|---|---|---|---|---|---|---|\n";
  for (const Config& config : configs) {
    const AlignResult given = AlignWith(config, tmpl, demo);
    double rotation = 0.0, scale = 0.0, translation = 0.0;
    std::vector<double> seconds = {given.seconds};
    for (const Sim3& move : moves) {
      Mesh scan = demo;
      scan.positions = move.Apply(demo.positions);
      const AlignResult result = AlignWith(config, tmpl, scan);
      const Sim3 demo_from_template = move.Inverse() * result.scan_from_template;
      rotation = std::max(rotation, RotationAngleDeg(demo_from_template.rotation,
                                                     given.scan_from_template.rotation));
      scale = std::max(scale, std::abs(demo_from_template.scale / given.scan_from_template.scale - 1));
      translation = std::max(translation, (demo_from_template * centroid -
                                           given.scan_from_template * centroid).norm() /
                                              (given.scan_from_template.scale * width));
      seconds.push_back(result.seconds);
    }
    std::cout << "| " << config.name << " | "
              << Fixed(rigid_residual(given.scan_from_template.Apply(template_landmarks)), 2)
              << " | " << Fixed(given.scan_from_template.scale, 4) << " | "
              << Fixed(given.inlier_fraction, 3) << " | " << Fixed(rotation, 3) << " | "
              << Fixed(100.0 * scale, 3) << " | " << Fixed(100.0 * translation, 3) << " | "
              << Fixed(Median(seconds), 3) << " |\n";
  }
}

// The sets made from whole heads of other people, scored by the pose penalty.
bool IsPenaltySet(const std::string& set) { return set == "head" || set == "face_capture"; }

// A penalty set's table: what each configuration's pose costs the fit.
void PrintPosePenalty(const std::string& set, const std::vector<Config>& configs,
                      const std::vector<std::vector<Outcome>>& outcomes,
                      const std::vector<Outcome>& reference,
                      const std::vector<std::string>& case_sets,
                      const std::vector<double>& scan_vertices,
                      const std::vector<double>& truth_fit_errors) {
  std::vector<double> truth_errors, vertices;
  for (size_t i = 0; i < case_sets.size(); ++i) {
    if (case_sets[i] != set) continue;
    truth_errors.push_back(truth_fit_errors[i]);
    vertices.push_back(scan_vertices[i]);
  }
  if (truth_errors.empty()) return;
  std::cout << (set == "head" ? "\nWhole heads (" : "\nFace-only captures in a random frame (")
            << truth_errors.size() << " cases, scans of " << Fixed(Median(vertices) / 1000.0, 0)
            << "k vertices, median): the fit (the fit flags' options) from each configuration's "
               "pose. Pose penalty = its mean vertex error minus the same fit's from the true "
               "similarity ("
            << Fixed(Median(truth_errors), 3) << " mm median, "
            << Fixed(*std::max_element(truth_errors.begin(), truth_errors.end()), 3)
            << " mm worst). Core / outline: the penalty over the template's core (off its "
               "openings, farthest from its outline) and over the rest of it.\n\n| config | pose "
               "penalty median (mm) | worst (mm) | cases over 1 mm | core / outline median (mm) | "
               "core / outline worst (mm) | fit error median (mm) | worst (mm) | rotation median "
               "(deg) | worst (deg) | cases under 2 deg | align median (s) | verdict suspect: "
               "penalty over 1 mm | verdict suspect: the others |\n"
               "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  auto print_row = [&](const std::string& name, const std::vector<Outcome>& rows) {
    std::vector<double> penalty, core, outline, error, rotation, seconds;
    int over_1mm = 0, under_2deg = 0, flagged_bad = 0, flagged_good = 0;
    for (size_t i = 0; i < case_sets.size(); ++i) {
      if (case_sets[i] != set) continue;
      const Outcome& o = rows[i];
      penalty.push_back(o.pose_penalty_mm);
      core.push_back(o.core_penalty_mm);
      outline.push_back(o.outline_penalty_mm);
      error.push_back(o.fit_error_mm);
      rotation.push_back(o.rotation_deg);
      seconds.push_back(o.seconds);
      over_1mm += o.pose_penalty_mm > 1.0;
      under_2deg += o.rotation_deg < 2.0;
      (o.pose_penalty_mm > 1.0 ? flagged_bad : flagged_good) += !o.verdict.ok;
    }
    std::cout << "| " << name << " | " << Fixed(Median(penalty), 3) << " | "
              << Fixed(*std::max_element(penalty.begin(), penalty.end()), 3) << " | " << over_1mm
              << " | " << Fixed(Median(core), 3) << " / " << Fixed(Median(outline), 3) << " | "
              << Fixed(*std::max_element(core.begin(), core.end()), 3) << " / "
              << Fixed(*std::max_element(outline.begin(), outline.end()), 3) << " | "
              << Fixed(Median(error), 3) << " | "
              << Fixed(*std::max_element(error.begin(), error.end()), 3) << " | "
              << Fixed(Median(rotation), 2) << " | "
              << Fixed(*std::max_element(rotation.begin(), rotation.end()), 2) << " | "
              << under_2deg << "/" << penalty.size() << " | " << Fixed(Median(seconds), 3) << " | "
              << flagged_bad << "/" << over_1mm << " | " << flagged_good << "/"
              << penalty.size() - over_1mm << " |\n";
  };
  for (size_t k = 0; k < configs.size(); ++k) print_row(configs[k].name, outcomes[k]);
  // What a pose from the face's surface can reach at best: the scan's artefacts and the head
  // around the face cost the configurations the difference.
  print_row("(reference: default on the true face alone)", reference);
}

int RunBenchAlign(const std::vector<std::string>& positional) {
  if (!positional.empty()) {
    ThrowExpected("facefit bench-align", "no positional arguments", "'" + positional[0] + "'");
  }
  if (FLAGS_bench_align_per_set < 1) {
    ThrowExpected("--bench_align_per_set", ">= 1", std::to_string(FLAGS_bench_align_per_set));
  }
  std::vector<Config> configs;
  const std::vector<Config> all = AllConfigs();
  if (FLAGS_bench_align_configs == "all") {
    configs = all;
  } else {
    for (const std::string& name : SplitCommas(FLAGS_bench_align_configs)) {
      const auto it = std::find_if(all.begin(), all.end(), [&](const Config& c) { return c.name == name; });
      if (it == all.end()) {
        ThrowExpected("--bench_align_configs", "names from the list in --help", "'" + name + "'");
      }
      configs.push_back(*it);
    }
  }
  const std::string data_dir = DataDir();
  const CaseSource source(SplitCommas(FLAGS_bench_align_sets), FLAGS_bench_align_per_set, data_dir,
                          FLAGS_seed);
  if (source.size() == 0) ThrowExpected("--bench_align_sets", "at least one usable set", "none");

  // outcomes[config][case]; the reference row aligns the true face alone (no scan artefacts,
  // no distractors): what a surface fit can reach against each set's truth.
  std::vector<std::vector<Outcome>> outcomes(configs.size());
  std::vector<Outcome> reference;
  std::vector<IdentifiabilityRow> identifiability;
  std::vector<std::string> case_sets;
  std::vector<double> scan_vertices;
  std::vector<double> truth_fit_errors;  // Per case; NaN but for head cases.
  const ShellFitOptions fit_options = ShellFitOptionsFromFlags();
  // The pose a fit starts from, as `facefit fit` takes it (--stretched_rest).
  const bool stretched_rest = StretchedRestFromFlags();
  const Stopwatch stopwatch;
  double generation_seconds = 0.0;
  VerdictTemplate judged;
  const Mesh* judged_template = nullptr;  // The template `judged` was made of.
  for (int index = 0; index < source.size(); ++index) {
    const Stopwatch generation_stopwatch;
    const BenchCase c = source.Make(index);
    generation_seconds += generation_stopwatch.Seconds();
    case_sets.push_back(c.set);
    scan_vertices.push_back(c.scan.num_vertices());
    const bool penalty = IsPenaltySet(c.set);
    // The template's core and mirror pairs (~45 ms on the ICT template, untimed), made again only
    // when a case brings another template (the source owns each set's template).
    if (penalty && c.template_mesh != judged_template) {
      judged = MakeVerdictTemplate(*c.template_mesh, VerdictOptions());
      judged_template = c.template_mesh;
    }
    const FitErrors truth_fit =
        penalty ? FitErrorsMm(c, judged, StretchedSimilarity::FromSim3(c.truth), fit_options)
                : FitErrors();
    const double truth_fit_error = truth_fit.all;

    for (size_t k = 0; k < configs.size(); ++k) {
      const std::clock_t cpu_begin = std::clock();
      const AlignResult aligned = AlignWith(configs[k], *c.template_mesh, c.scan);
      Outcome outcome = Score(c, aligned);
      outcome.cpu_seconds = static_cast<double>(std::clock() - cpu_begin) / CLOCKS_PER_SEC;
      if (penalty) {
        SetPenalty(FitErrorsMm(c, judged, FitRestPose(aligned, stretched_rest), fit_options,
                               &aligned, &outcome.verdict),
                   truth_fit, &outcome);
      }
      outcomes[k].push_back(outcome);
      const Eigen::AngleAxisd error(c.truth.rotation.transpose() * aligned.scan_from_template.rotation);
      VLOG(1) << c.name << " " << configs[k].name << ": rotation " << outcome.rotation_deg
              << " deg about template axis " << error.axis().transpose() << ", scale " << SignedScalePercent(aligned.scan_from_template, c.truth) << " %, translation " << outcome.translation
              << ", " << outcome.seconds << " s" << (outcome.success ? "" : "  FAIL")
              << (penalty ? ", fit error " + Fixed(outcome.fit_error_mm, 3) + " mm (from the truth " +
                                Fixed(truth_fit_error, 3) + "), " + c.description
                          : std::string());
      if (penalty) {
        const FitVerdict& v = outcome.verdict;
        VLOG(1) << c.name << " " << configs[k].name << " verdict " << (v.ok ? "ok" : "suspect")
                << " penalty " << outcome.pose_penalty_mm << " (core " << outcome.core_penalty_mm
                << ", outline " << outcome.outline_penalty_mm << ") accepted "
                << v.accepted_fraction << " rms " << v.rms << " core " << v.core_coverage
                << " asym " << v.asymmetry << " drift " << v.pose_drift << " deform "
                << v.deformation << " drot " << v.drift_rotation_deg << " dscale " << v.drift_scale
                << (v.reasons.empty() ? std::string() : " | " + v.reasons.front());
      }
    }
    truth_fit_errors.push_back(truth_fit_error);
    const std::clock_t cpu_begin = std::clock();
    const AlignResult true_face_alone = Align(*c.template_mesh, c.true_face, SicpOptions());
    reference.push_back(Score(c, true_face_alone));
    reference.back().cpu_seconds = static_cast<double>(std::clock() - cpu_begin) / CLOCKS_PER_SEC;
    if (penalty) {
      Outcome& o = reference.back();
      SetPenalty(FitErrorsMm(c, judged, FitRestPose(true_face_alone, stretched_rest), fit_options,
                             &true_face_alone, &o.verdict),
                 truth_fit, &o);
    }
    if (FLAGS_bench_align_identifiability && (c.set == "synth_identity" || c.set == "simpop")) {
      identifiability.push_back(Identifiability(c, true_face_alone));
    }
  }

  std::cout << "facefit bench-align: " << source.size() << " cases (" << FLAGS_bench_align_per_set
            << " per set), scans " << Fixed(Median(scan_vertices) / 1000.0, 0)
            << "k vertices (median), units mm/cm/m, template/scan scale 1e-3..1e3, heads turned "
               "up to 30 deg, scalp+hair+ears+neck+shoulders (head set: the head's own, turned by "
               "yaw/pitch "
               "up to 20 and roll up to 10 deg), holes, noise. Success: rotation < "
               "2 deg, scale < 2 %, centroid < 2 % of face width. Cases generated in "
            << Fixed(generation_seconds, 1) << " s; total " << Fixed(stopwatch.Seconds(), 1)
            << " s.\n\n";
  std::cout << "| config | ";
  for (const std::string& set : source.sets()) std::cout << set << " | ";
  std::cout << "all | median rot (deg) | median scale (%) | median centroid (% width) | median "
               "time (s) | p90 time (s) | median CPU (s) |\n|---|";
  for (size_t s = 0; s <= source.sets().size(); ++s) std::cout << "---|";
  std::cout << "---|---|---|---|---|---|\n";
  auto print_row = [&](const std::string& name, const std::vector<Outcome>& rows) {
    std::cout << "| " << name << " | ";
    int all_success = 0;
    for (const std::string& set : source.sets()) {
      int success = 0, count = 0;
      for (size_t i = 0; i < rows.size(); ++i) {
        if (case_sets[i] != set) continue;
        ++count;
        success += rows[i].success;
      }
      all_success += success;
      std::cout << success << "/" << count << " | ";
    }
    std::vector<double> rotation, scale, translation, seconds, cpu;
    for (const Outcome& o : rows) {
      rotation.push_back(o.rotation_deg);
      scale.push_back(100.0 * o.scale);
      translation.push_back(100.0 * o.translation);
      seconds.push_back(o.seconds);
      cpu.push_back(o.cpu_seconds);
    }
    std::cout << all_success << "/" << rows.size() << " (" << Fixed(100.0 * all_success / rows.size(), 0)
              << " %) | " << Fixed(Median(rotation), 2) << " | " << Fixed(Median(scale), 2) << " | "
              << Fixed(Median(translation), 2) << " | " << Fixed(Median(seconds), 3) << " | "
              << Fixed(Percentile(seconds, 0.9), 3) << " | " << Fixed(Median(cpu), 3) << " |\n";
  };
  for (size_t k = 0; k < configs.size(); ++k) print_row(configs[k].name, outcomes[k]);
  print_row("(reference: default on the true face alone)", reference);
  std::cout << "\nConfigurations:\n";
  for (const Config& config : configs) std::cout << "  " << config.name << ": " << config.description << "\n";
  std::cout << "Truth: synth_mean and ict exact (the scanner's similarity); synth_identity and "
               "simpop least squares over the vertices (another face has no exact similarity; "
               "the reference row shows how close a surface fit of the true face gets to it).\n";
  if (!identifiability.empty()) {
    std::cout << "\nIdentifiability of the least-squares truth. Signed scale errors in %, rotation "
                 "errors in deg, centroid errors in % of the face width, all against the truth. "
                 "Affine: the stretches of the best affine map from the template's vertices to "
                 "the true face's, relative to the truth's scale (outside: SICP's scale lies "
                 "outside that range). From the truth: rounds of probe fit + similarity "
                 "(pose_refine.h) started at the truth itself.\n\n"
              << "| case | affine stretches (%) | SICP on the scan: scale | SICP on the true face "
                 "alone: scale | from the truth, round 1: rot / scale / centroid | round 3 | round "
              << kIdentifiabilityRounds << " |\n|---|---|---|---|---|---|---|\n";
    int outside = 0, settled_fails = 0;
    for (const IdentifiabilityRow& row : identifiability) {
      std::cout << row.text;
      outside += row.sicp_outside_affine;
      settled_fails += row.settled_fails;
    }
    std::cout << "\nSICP's scale outside the affine stretches: " << outside << "/"
              << identifiability.size() << "; started at the truth, round "
              << kIdentifiabilityRounds << " fails the success criterion: " << settled_fails << "/"
              << identifiability.size() << ".\n";
  }

  for (const char* set : {"head", "face_capture"}) {
    PrintPosePenalty(set, configs, outcomes, reference, case_sets, scan_vertices, truth_fit_errors);
  }

  // Speed on the ICT set: the 9.4k-vertex ICT template on ~100k-vertex scans.
  for (size_t k = 0; k < configs.size(); ++k) {
    if (configs[k].name != "default") continue;
    std::vector<double> seconds, cpu, vertices, index, search;
    for (size_t i = 0; i < outcomes[k].size(); ++i) {
      if (case_sets[i] != "ict") continue;
      seconds.push_back(outcomes[k][i].seconds);
      index.push_back(outcomes[k][i].index_seconds);
      search.push_back(outcomes[k][i].search_seconds);
      cpu.push_back(outcomes[k][i].cpu_seconds);
      vertices.push_back(scan_vertices[i]);
    }
    if (!seconds.empty()) {
      std::cout << "\nDefault on the ict set (9409-vertex template, scans of "
                << Fixed(Median(vertices) / 1000.0, 0) << "k vertices, median): median "
                << Fixed(Median(seconds), 3) << " s, p90 " << Fixed(Percentile(seconds, 0.9), 3)
                << " s wall clock (median CPU " << Fixed(Median(cpu), 3)
                << " s), of which the closest-point index build " << Fixed(Median(index), 3)
                << " s and the global search " << Fixed(Median(search), 3) << " s.\n";
    }
  }
  if (!data_dir.empty()) {
    DemoFace(data_dir, configs);
  } else {
    std::cout << "\nnote: no shared data folder, demoFace skipped\n";
  }
  return 0;
}

}  // namespace

FACEFIT_REGISTER_COMMAND("bench-align", "Success rate, error and time of the automatic alignment per configuration",
                         "[--bench_align_per_set=N] [--bench_align_sets=...] [--bench_align_configs=...]",
                         {"cmd_bench_align.cc", "flags_fit.cc", "seed"}, RunBenchAlign);

}  // namespace facefit::app
