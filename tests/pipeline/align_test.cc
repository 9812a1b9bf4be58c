#include "facefit/pipeline/align.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>

#include "facefit/pipeline/align_search.h"
#include "facefit/synth/face_model.h"
#include "facefit/synth/synth_case.h"
#include "facefit/util/errors.h"
#include "solvers/closed_form/umeyama.h"
#include "support/expect_input_error.h"
#include "support/face_template.h"
#include "support/test_data.h"

namespace facefit {
namespace {

// The brief's success criterion of an automatic alignment.
constexpr double kMaxRotationErrorDeg = 2.0;
constexpr double kMaxScaleError = 0.02;
constexpr double kMaxTranslationError = 0.02;  // Of the face width, at the template's centroid.

double Width(const Mesh& mesh) {
  return mesh.positions.col(0).maxCoeff() - mesh.positions.col(0).minCoeff();
}

struct PoseError {
  double rotation_deg, scale, translation;
};

PoseError Error(const Sim3& truth, const Sim3& estimate, const Mesh& template_mesh) {
  const Eigen::Vector3d centroid = template_mesh.positions.colwise().mean().transpose();
  return {RotationAngleDeg(truth.rotation, estimate.rotation),
          std::abs(estimate.scale / truth.scale - 1.0),
          (estimate * centroid - truth * centroid).norm() / (truth.scale * Width(template_mesh))};
}

void ExpectSuccess(const PoseError& error) {
  EXPECT_LT(error.rotation_deg, kMaxRotationErrorDeg);
  EXPECT_LT(error.scale, kMaxScaleError);
  EXPECT_LT(error.translation, kMaxTranslationError);
}

Sim3 Similarity(double scale, double angle_deg, const Eigen::Vector3d& axis,
                const Eigen::Vector3d& translation) {
  Sim3 sim;
  sim.scale = scale;
  sim.rotation = Eigen::AngleAxisd(angle_deg * M_PI / 180.0, axis.normalized()).toRotationMatrix();
  sim.translation = translation;
  return sim;
}

// The synthetic face model at 3000 vertices, for the scans of the tests below (built once).
const FaceModel& FaceModel3000() { return testing::FaceModelOf<3000>(); }

// Scan cases from a quarter of the FRGC image (fast), everything else the defaults.
CaseOptions QuarterFrgcScanner() {
  CaseOptions options;
  options.scanner.rows = 240;
  options.scanner.cols = 320;
  options.scanner.pixel_size_mm = 1.3;
  return options;
}

TEST(Align, RecoversAKnownSimilarityOfTheTemplateItself) {
  const Mesh& tmpl = testing::SmallFaceTemplate();
  // Scales over six decades, rotations up to 30 degrees about assorted axes.
  const Sim3 truths[] = {
      Similarity(1e-3, 25.0, {1, 2, 3}, {0.3, -0.1, 2.0}),
      Similarity(0.1, 12.0, {0, 1, 0}, {-5.0, 3.0, -40.0}),
      Similarity(37.0, 30.0, {-1, 0.5, 0.2}, {1e3, 2e3, -5e2}),
      Similarity(1e3, 5.0, {0.2, -1, 1}, {1e4, 0.0, 3e4}),
  };
  for (const Sim3& truth : truths) {
    Mesh scan = tmpl;
    scan.positions = truth.Apply(tmpl.positions);
    const AlignResult result = Align(tmpl, scan, SicpOptions());
    SCOPED_TRACE("scale " + std::to_string(truth.scale));
    // The scan is the template itself, so the pose is exact up to the stopping tolerance.
    const PoseError error = Error(truth, result.scan_from_template, tmpl);
    EXPECT_LT(error.rotation_deg, 0.05);
    EXPECT_LT(error.scale, 1e-3);
    EXPECT_LT(error.translation, 1e-3);
    EXPECT_TRUE(result.converged) << result.warning;
    EXPECT_GT(result.inlier_fraction, 0.95);
  }
}

TEST(Align, InvariantToTheScanUnit) {
  const Mesh& tmpl = testing::SmallFaceTemplate();
  const FaceModel& model = FaceModel3000();
  SynthFaceOptions face;
  face.mean_identity = true;
  const CaseOptions case_options = QuarterFrgcScanner();
  const ScanCase scan_case = MakeSynthScanCase(model, face, case_options, 5);
  const AlignResult reference = Align(tmpl, scan_case.scan, SicpOptions());
  for (const double factor : {1e-3, 1e3}) {
    Mesh scan = scan_case.scan;
    scan.positions *= factor;
    const AlignResult scaled = Align(tmpl, scan, SicpOptions());
    // Everything in Align is relative to the template's size in scan units, so only rounding
    // (and the order of equal-score hypotheses, which it keeps) can tell the two apart.
    EXPECT_NEAR(scaled.scan_from_template.scale / (factor * reference.scan_from_template.scale),
                1.0, 1e-6);
    EXPECT_LT(RotationAngleDeg(scaled.scan_from_template.rotation,
                               reference.scan_from_template.rotation),
              1e-4);
    EXPECT_EQ(scaled.iterations, reference.iterations);
  }
}

TEST(Align, SurvivesScalpNeckShouldersHolesNoiseAndRotation) {
  const Mesh& tmpl = testing::SmallFaceTemplate();
  const FaceModel& model = FaceModel3000();
  SynthFaceOptions face;
  face.mean_identity = true;  // The template's own shape: the true similarity is exact.
  face.expression = {{"smile_left", 0.6}};
  const char* units[] = {"mm", "cm", "m"};
  for (int seed = 1; seed <= 3; ++seed) {
    CaseOptions case_options;  // 30 degree rotations, scalp, hair, ears, neck, shoulders.
    case_options.unit = units[seed - 1];
    case_options.scale_ratio = seed == 2 ? 1e-3 : 7.0;
    const ScanCase scan_case = MakeSynthScanCase(model, face, case_options, seed);
    const AlignResult result = Align(tmpl, scan_case.scan, SicpOptions());
    SCOPED_TRACE("seed " + std::to_string(seed));
    ExpectSuccess(Error(scan_case.scan_from_template, result.scan_from_template, tmpl));
    EXPECT_TRUE(result.converged) << result.warning;
  }
}

// A face-only capture (no scalp, ears, neck or shoulders) in a camera's frame: looking down -z
// with y down (the face turned about 180 degrees from the template's frame), and the same with
// the camera rolled or the head turned. Beyond init_max_rotation_deg of the template's frame;
// the search's rotations about the scan's facing find it.
TEST(Align, FindsAFaceOnlyScanInACamerasFrame) {
  const Mesh& tmpl = testing::SmallFaceTemplate();
  const FaceModel& model = FaceModel3000();
  SynthFaceOptions face;
  face.mean_identity = true;
  CaseOptions case_options = QuarterFrgcScanner();
  case_options.distractors.scalp = false;
  case_options.distractors.hair = false;
  case_options.distractors.ears = false;
  case_options.distractors.neck = false;
  case_options.distractors.shoulders = false;
  const ScanCase scan_case = MakeSynthScanCase(model, face, case_options, 4);
  const Sim3 cameras[] = {
      Similarity(1.0, 180.0, {1, 0, 0}, {0, 0, 1200}),      // y down, looking down -z.
      Similarity(1.0, 180.0, {1, -1, 0}, {50, 0, 900}),     // ... and rolled by 90 degrees.
      Similarity(1.0, 135.0, {0.3, 1, 0.2}, {0, 30, 700}),  // Off to one side, tilted.
  };
  for (const Sim3& camera : cameras) {
    Mesh scan = scan_case.scan;
    scan.positions = camera.Apply(scan.positions);
    const Sim3 truth = camera * scan_case.scan_from_template;
    const AlignResult result = Align(tmpl, scan, SicpOptions());
    SCOPED_TRACE("camera turned by " +
                 std::to_string(RotationAngleDeg(Eigen::Matrix3d::Identity(), camera.rotation)));
    ExpectSuccess(Error(truth, result.scan_from_template, tmpl));
    EXPECT_TRUE(result.converged) << result.warning;
  }
}

TEST(FacingBases, TurnTheTemplatesFacingOntoTheScansAtSixRolls) {
  const Eigen::Vector3d template_facing(0.0, 0.1, 0.6);
  const Eigen::Vector3d scan_facing(0.2, 0.1, -0.8);
  const std::vector<Eigen::Matrix3d> bases = FacingBases(template_facing, scan_facing, 30.0);
  ASSERT_EQ(bases.size(), 6u);
  const Eigen::Vector3d to = scan_facing.normalized();
  for (size_t k = 0; k < bases.size(); ++k) {
    EXPECT_NEAR((bases[k] * template_facing.normalized() - to).norm(), 0.0, 1e-12);
    const Eigen::AngleAxisd roll(bases[(k + 1) % bases.size()] * bases[k].transpose());
    EXPECT_NEAR(roll.angle() * 180.0 / M_PI, 60.0, 1e-9);
    EXPECT_NEAR(std::abs(roll.axis().dot(to)), 1.0, 1e-9);
  }
  // Within the search's own rotations of the template's frame: nothing to add.
  EXPECT_TRUE(FacingBases(template_facing, Eigen::Vector3d(0.0, 0.3, 0.6), 30.0).empty());
  // A closed or two-sided scan faces nowhere, so it says nothing about the face's direction.
  EXPECT_TRUE(FacingBases(template_facing, Eigen::Vector3d(0.0, 0.0, -0.05), 30.0).empty());
  EXPECT_TRUE(FacingBases(Eigen::Vector3d(0.0, 0.0, 0.1), scan_facing, 30.0).empty());
}

// The mirror-plane step, from a start off by a yaw and a roll of the template's own face (so the
// truth is exact) and with a single SICP iteration before it: the result keeps the template's
// plane on the face's, and the pose, to a tenth of a degree. Switched off, it does not run.
TEST(Align, MirrorStepPutsTheTemplatesPlaneOnTheFaces) {
  const Mesh& tmpl = testing::SmallFaceTemplate();
  const Sim3 truth = Similarity(2.0, 20.0, {0.3, 1, 0.1}, {5.0, -3.0, 40.0});
  Mesh scan = tmpl;
  scan.positions = truth.Apply(tmpl.positions);
  const Sim3 turned = Similarity(1.0, 6.0, {0, 1, 0.5}, {0, 0, 0}) * truth;
  SicpOptions options;
  options.max_iterations = 1;  // The plain SICP barely moves: the mirror step does the work.
  options.mirror_min_turn_deg = 0.0;
  const AlignResult result = Align(tmpl, scan, options, &turned);
  EXPECT_GT(result.template_mirror.accepted_fraction, 0.9);
  EXPECT_GT(result.scan_mirror_accepted, 0.9);
  const Eigen::Vector3d estimated = result.scan_from_template.rotation * Eigen::Vector3d::UnitX();
  const Eigen::Vector3d expected = truth.rotation * Eigen::Vector3d::UnitX();
  EXPECT_LT(std::acos(std::min(1.0, estimated.dot(expected))) * 180.0 / M_PI, 0.1);
  EXPECT_LT(RotationAngleDeg(result.scan_from_template.rotation, truth.rotation), 0.1);
  options.mirror = false;
  const AlignResult without = Align(tmpl, scan, options, &turned);
  EXPECT_EQ(without.template_mirror.accepted_fraction, 0.0);
  EXPECT_EQ(without.scan_mirror_accepted, 0.0);
}

// A face 8 % larger than the template along one of its axes and 6 % shallower along another:
// the stretch step recovers the stretches and so the stretched face's nearest similarity (the
// least-squares similarity of the template's vertices onto the scan's, the truth of bench-align's
// head set), which a similarity fitted to the surface misses.
TEST(Align, StretchStepRecoversTheNearestSimilarityOfAStretchedFace) {
  const Mesh& tmpl = testing::SmallFaceTemplate();
  const Sim3 similarity = Similarity(3.0, 15.0, {0.2, 1, 0.3}, {20.0, -5.0, 300.0});
  Mesh scan = tmpl;
  scan.positions = similarity.Apply(tmpl.positions);
  const Eigen::Matrix3d axes = Align(tmpl, scan, SicpOptions()).stretched.axes;
  EXPECT_NEAR(axes.determinant(), 1.0, 1e-12);
  StretchedSimilarity truth = StretchedSimilarity::FromSim3(similarity, axes);
  truth.stretch = similarity.scale * Eigen::Vector3d(1.08, 0.94, 1.03);
  scan.positions = truth.Apply(tmpl.positions);
  Sim3 nearest;
  ASSERT_TRUE(NearestSimilarity(truth, tmpl.positions, &nearest));

  const AlignResult result = Align(tmpl, scan, SicpOptions());
  EXPECT_TRUE(result.converged) << result.warning;
  for (int k = 0; k < 3; ++k) {
    EXPECT_NEAR(result.stretched.stretch(k) / truth.stretch(k), 1.0, 2e-3) << k;
  }
  const PoseError error = Error(nearest, result.scan_from_template, tmpl);
  EXPECT_LT(error.rotation_deg, 0.1);
  EXPECT_LT(error.scale, 1e-3);
  EXPECT_LT(error.translation, 1e-3);

  SicpOptions options;
  options.stretch = false;
  const AlignResult without = Align(tmpl, scan, options);
  EXPECT_EQ(without.stretched.stretch, Eigen::Vector3d::Constant(without.scan_from_template.scale));
  EXPECT_GT(Error(nearest, without.scan_from_template, tmpl).scale, 5.0 * error.scale);
}

// LandmarkStart is the least-squares similarity of the landmark pairs: exact for exact ones.
TEST(LandmarkStart, RecoversAKnownSimilarity) {
  const Mesh& tmpl = testing::SmallFaceTemplate();
  const Sim3 truth = Similarity(0.01, 35.0, {1, -2, 0.5}, {0.1, 0.2, -3.0});
  const std::vector<int> vertices = {0, 100, 500, 1200, 2500};
  Points landmarks(vertices.size(), 3);
  for (size_t k = 0; k < vertices.size(); ++k) {
    landmarks.row(k) = (truth * tmpl.positions.row(vertices[k]).transpose()).transpose();
  }
  const PoseError error = Error(truth, LandmarkStart(tmpl, vertices, landmarks), tmpl);
  EXPECT_LT(error.rotation_deg, 1e-5);  // acos near 1 resolves ~1e-6 degrees.
  EXPECT_LT(error.scale, 1e-9);
  EXPECT_LT(error.translation, 1e-9);
  EXPECT_INPUT_ERROR(LandmarkStart(tmpl, {0, 1}, landmarks), "5 scan landmarks");
  EXPECT_INPUT_ERROR(LandmarkStart(tmpl, {0, 1, tmpl.num_vertices(), 3, 4}, landmarks),
                     std::to_string(tmpl.num_vertices()));
}

TEST(Align, CentroidStartIsEquationThree) {
  Mesh a = testing::MakeGrid(4, 3, 2.0, 1.0);
  Mesh b = testing::MakeSphere(6, 8, 5.0);
  b.positions.rowwise() += Eigen::RowVector3d(1, 2, 3);
  const Sim3 start = CentroidStart(a, b, true);
  const Eigen::RowVector3d p_bar = a.positions.colwise().mean();
  const Eigen::RowVector3d q_bar = b.positions.colwise().mean();
  const double s0 = (b.positions.rowwise() - q_bar).rowwise().norm().mean() /
                    (a.positions.rowwise() - p_bar).rowwise().norm().mean();
  EXPECT_NEAR(start.scale, s0, 1e-12);
  EXPECT_TRUE(start.rotation.isIdentity());
  EXPECT_LT((start * p_bar.transpose() - q_bar.transpose()).norm(), 1e-12);
  EXPECT_EQ(CentroidStart(a, b, false).scale, 1.0);
}

TEST(Align, PlainSicpRmsNeverIncreases) {
  // Classic ICP: re-pairing cannot raise the error and the exact solve cannot either.
  const Mesh& tmpl = testing::SmallFaceTemplate();
  Mesh scan = tmpl;
  scan.positions = Similarity(2.0, 10.0, {1, 1, 0}, {3, 1, 2}).Apply(tmpl.positions);
  SicpOptions options = PaperSicpOptions();
  options.max_iterations = 20;
  options.tolerance = 0.0;
  const AlignResult result = Align(tmpl, scan, options);
  ASSERT_GE(result.rms_history.size(), 2u);
  for (size_t k = 1; k < result.rms_history.size(); ++k) {
    EXPECT_LE(result.rms_history[k], result.rms_history[k - 1] * (1.0 + 1e-12)) << k;
  }
}

TEST(Align, ClosedFormAndCeresFollowTheSameIterations) {
  // With point-to-point pairs and no loss, every iteration solves the same least-squares
  // problem; the twins' solutions agree to ~1e-10, far below what changes a closest point.
  const Mesh& tmpl = testing::SmallFaceTemplate();
  Mesh scan = tmpl;
  scan.positions = Similarity(0.01, 8.0, {0, 1, 1}, {0.1, 0.2, 0.3}).Apply(tmpl.positions);
  SicpOptions options = PaperSicpOptions();
  options.max_iterations = 15;
  options.tolerance = 0.0;
  const AlignResult closed_form = Align(tmpl, scan, options);
  options.solver = SicpSolver::kCeres;
  const AlignResult ceres = Align(tmpl, scan, options);
  ASSERT_EQ(closed_form.rms_history.size(), ceres.rms_history.size());
  for (size_t k = 0; k < ceres.rms_history.size(); ++k) {
    EXPECT_NEAR(ceres.rms_history[k] / closed_form.rms_history[k], 1.0, 1e-6) << k;
  }
  EXPECT_NEAR(ceres.scan_from_template.scale / closed_form.scan_from_template.scale, 1.0, 1e-6);
}

TEST(Align, ReportsAScaleCollapseInsteadOfHidingIt) {
  // A face template on a large plane: plain SICP shrinks the template onto the plane, the
  // degenerate case of method.md section 1.
  const Mesh& tmpl = testing::SmallFaceTemplate();
  Mesh plane = testing::MakeGrid(40, 40, 2000.0, 2000.0);
  plane.positions.rowwise() -= Eigen::RowVector3d(1000.0, 1000.0, 0.0);
  SicpOptions options = PaperSicpOptions();
  AlignResult result = Align(tmpl, plane, options);
  EXPECT_FALSE(result.converged);
  EXPECT_NE(result.warning.find("collapsing"), std::string::npos) << result.warning;
  // With ICPBS bounds it stops at the bound, and says so.
  options.min_scale_ratio = 0.5;
  options.max_scale_ratio = 2.0;
  result = Align(tmpl, plane, options);
  EXPECT_FALSE(result.converged);
  EXPECT_NE(result.warning.find("lower bound"), std::string::npos) << result.warning;
}

TEST(Align, DegenerateScansAreInputErrors) {
  const Mesh& tmpl = testing::SmallFaceTemplate();
  Mesh no_triangles;
  no_triangles.positions = tmpl.positions;
  EXPECT_THROW(Align(tmpl, no_triangles, SicpOptions()), InputError);
  Mesh one_point = testing::MakeGrid(3, 3, 1.0, 1.0);
  one_point.positions.setZero();
  EXPECT_THROW(Align(tmpl, one_point, SicpOptions()), InputError);
  Mesh flat = testing::MakeGrid(3, 3, 1.0, 1.0);
  flat.positions.col(1).setZero();  // Every triangle collapses onto a line: no normals.
  EXPECT_THROW(Align(tmpl, flat, SicpOptions()), InputError);
}

TEST(SicpOptions, CheckNamesTheBadField) {
  SicpOptions options;
  EXPECT_NO_THROW(options.Check());
  options.loss = "l1";
  EXPECT_INPUT_ERROR(options.Check(), "loss");
  options = SicpOptions();
  options.loss_scale = 0.0;
  EXPECT_INPUT_ERROR(options.Check(), "loss_scale");
  options = SicpOptions();
  options.min_scale_ratio = 1.5;
  EXPECT_INPUT_ERROR(options.Check(), "min_scale_ratio");
  options = SicpOptions();
  options.trim_fraction = 1.0;
  EXPECT_INPUT_ERROR(options.Check(), "trim_fraction");
  options = SicpOptions();
  options.reject_normal_angle_deg = 0.0;
  EXPECT_INPUT_ERROR(options.Check(), "reject_normal_angle_deg");
  options = SicpOptions();
  options.sample = -1;
  EXPECT_INPUT_ERROR(options.Check(), "sample");
  options = SicpOptions();
  options.max_iterations = 0;
  EXPECT_INPUT_ERROR(options.Check(), "max_iterations");
  options = SicpOptions();
  options.stretch_max_ratio = 0.9;
  EXPECT_INPUT_ERROR(options.Check(), "stretch_max_ratio");
  EXPECT_THROW(ParseSicpSolver("lm", "--solver"), InputError);
  EXPECT_EQ(ParseSicpResidual("point_to_plane", "r"), SicpResidual::kPointToPlane);
}

}  // namespace
}  // namespace facefit
