#include "facefit/synth/synth_case.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#include "facefit/geometry/closest_point.h"
#include "facefit/io/read_mesh.h"
#include "facefit/io/transform_json.h"
#include "facefit/util/errors.h"
#include "support/expect_input_error.h"
#include "support/face_template.h"
#include "support/test_data.h"

namespace facefit {
namespace {

namespace fs = std::filesystem;

// Exact ray casting: a noise-free scan point lies on the true surface to rounding of coordinates
// about 1000 mm from the camera (1e-16 relative per operation, a few hundred operations).
constexpr double kOnSurfaceRelative = 1e-10;

const FaceModel& Model() { return testing::FaceModelOf<2000>(); }

// A 120 x 160 scanner with the default field of view (fast), exact depths.
CaseOptions SmallCase() {
  CaseOptions options;
  options.scanner.rows = 120;
  options.scanner.cols = 160;
  options.scanner.pixel_size_mm = 2.8;
  options.scanner.noise_sigma_mm = 0.0;
  options.scanner.hole_count = 0;
  options.distractors.tessellation_mm = 6.0;
  return options;
}

std::string ReadBytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream bytes;
  bytes << in.rdbuf();
  return bytes.str();
}

// Every face-labelled scan vertex lies on `truth` (scan frame), to rounding.
void ExpectFacePointsOnTruth(const ScanCase& scan_case) {
  const SurfaceIndex index(scan_case.ground_truth);
  const double scale = scan_case.scan.positions.rowwise().norm().maxCoeff();
  int checked = 0;
  double worst = 0.0;
  for (int v = 0; v < scan_case.scan.num_vertices(); ++v) {
    if (scan_case.scan_labels[v] != kLabelFace) continue;
    worst = std::max(worst, index.Closest(scan_case.scan.positions.row(v).transpose()).distance);
    ++checked;
  }
  EXPECT_GT(checked, 500);
  EXPECT_LT(worst, kOnSurfaceRelative * scale) << "scale " << scale;
}

TEST(MakeScanCase, NoiseFreeFacePointsLieOnTheGroundTruth) {
  CaseOptions options = SmallCase();
  options.unit = "cm";
  options.scale_ratio = 3.0;
  SynthFaceOptions face;
  face.expression = {{"jaw_open", 0.6}, {"smile_left", 1.0}};
  const ScanCase scan_case = MakeSynthScanCase(Model(), face, options, 21);
  ExpectFacePointsOnTruth(scan_case);
}

TEST(MakeScanCase, GroundTruthIsTheFaceUnderTheTrueSimilarity) {
  const CaseOptions options = SmallCase();
  SynthFaceOptions face;
  face.expression = {{"brow_raise", 1.0}};
  const ScanCase scan_case = MakeSynthScanCase(Model(), face, options, 4);
  const Points truth = Model().Generate(RandomIdentity(4), face.expression);
  EXPECT_EQ(scan_case.ground_truth.positions, scan_case.scan_from_template.Apply(truth));
  EXPECT_EQ(scan_case.ground_truth.triangles, Model().template_mesh().triangles);
  const Eigen::Matrix3d& r = scan_case.scan_from_template.rotation;
  EXPECT_NEAR(r.determinant(), 1.0, 1e-12);
  EXPECT_LE(RotationAngleDeg(Eigen::Matrix3d::Identity(), r), options.max_rotation_deg + 1e-9);
  ASSERT_EQ(scan_case.landmark_positions.rows(), static_cast<int>(Model().landmarks().size()));
  const int tip = FindLandmark(Model().landmarks(), "nose_tip");
  const int row = static_cast<int>(std::find_if(scan_case.landmarks.begin(), scan_case.landmarks.end(),
                                                [](const NamedLandmark& l) { return l.name == "nose_tip"; }) -
                                   scan_case.landmarks.begin());
  EXPECT_EQ(scan_case.landmark_positions.row(row), scan_case.ground_truth.positions.row(tip));
}

TEST(MakeScanCase, UnitAndScaleRatioOnlyScaleTheScan) {
  CaseOptions options = SmallCase();
  const SynthFaceOptions face;
  const ScanCase mm = MakeSynthScanCase(Model(), face, options, 6);
  options.unit = "m";
  const ScanCase m = MakeSynthScanCase(Model(), face, options, 6);
  options.unit = "mm";
  options.scale_ratio = 1000.0;
  const ScanCase big = MakeSynthScanCase(Model(), face, options, 6);
  EXPECT_DOUBLE_EQ(mm.scan_from_template.scale, 1.0);
  EXPECT_DOUBLE_EQ(m.scan_from_template.scale, 1e-3);
  EXPECT_DOUBLE_EQ(big.scan_from_template.scale, 1e3);
  ASSERT_EQ(mm.scan.num_vertices(), m.scan.num_vertices());
  ASSERT_EQ(mm.scan.num_vertices(), big.scan.num_vertices());
  EXPECT_LT((m.scan.positions * 1e3 - mm.scan.positions).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_LT((big.scan.positions * 1e-3 - mm.scan.positions).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_EQ(m.unit, "m");
}

TEST(MakeScanCase, DistractorsCarryTheirLabels) {
  CaseOptions options = SmallCase();
  options.max_rotation_deg = 0.0;
  options.distractors.background = true;
  const ScanCase full = MakeSynthScanCase(Model(), SynthFaceOptions(), options, 2);
  std::set<int> labels(full.scan_labels.begin(), full.scan_labels.end());
  for (int label : {kLabelFace, kLabelScalp, kLabelHair, kLabelEar, kLabelNeck, kLabelShoulders,
                    kLabelBackground, kLabelEye}) {
    EXPECT_TRUE(labels.count(label)) << SceneLabelName(label);
  }
  options.distractors = DistractorOptions();
  options.distractors.scalp = options.distractors.hair = options.distractors.ears = false;
  options.distractors.neck = options.distractors.shoulders = false;
  SynthFaceOptions no_eyes;
  no_eyes.eyeballs = false;
  const ScanCase bare = MakeSynthScanCase(Model(), no_eyes, options, 2);
  labels = std::set<int>(bare.scan_labels.begin(), bare.scan_labels.end());
  EXPECT_EQ(labels, std::set<int>({kLabelFace}));
}

TEST(MakeScanCase, SpikesAreLabelledOffTheSurfaceAndOnlyMoveTheirPoints) {
  CaseOptions options = SmallCase();
  options.scanner.rows = 240;
  options.scanner.cols = 320;
  options.scanner.pixel_size_mm = 1.4;
  const ScanCase off = MakeSynthScanCase(Model(), SynthFaceOptions(), options, 5);
  options.scanner.spike_fraction = 0.05;
  const ScanCase on = MakeSynthScanCase(Model(), SynthFaceOptions(), options, 5);
  // Without spikes nothing about them is drawn or recorded (case.json keeps its old bytes).
  EXPECT_FALSE(off.parameters["scanner"].contains("spike_fraction"));
  EXPECT_FALSE(off.parameters["counts"].contains("spike_pixels"));
  EXPECT_EQ(std::count(off.scan_labels.begin(), off.scan_labels.end(), kLabelSpike), 0);

  ASSERT_EQ(on.scan.num_vertices(), off.scan.num_vertices());
  ASSERT_EQ(on.scan.pixels, off.scan.pixels);
  int face = 0, face_spikes = 0, spikes = 0;
  for (int v = 0; v < on.scan.num_vertices(); ++v) {
    const Eigen::Vector3d p = on.scan.positions.row(v).transpose();
    const Eigen::Vector3d exact = off.scan.positions.row(v).transpose();  // No noise: exact.
    face += off.scan_labels[v] == kLabelFace;
    if (on.scan_labels[v] != kLabelSpike) {
      EXPECT_EQ(on.scan_labels[v], off.scan_labels[v]);
      ASSERT_EQ(p, exact) << v;
      continue;
    }
    ++spikes;
    face_spikes += off.scan_labels[v] == kLabelFace;
    // Along the pixel's ray (scan frame = camera frame in mm here), at least spike_min_mm off
    // the true first hit.
    EXPECT_NEAR((p - p.dot(exact.normalized()) * exact.normalized()).norm(), 0.0, 1e-9 * p.norm());
    EXPECT_GE(std::abs(p.norm() - exact.norm()), options.scanner.spike_min_mm - 1e-9) << v;
  }
  EXPECT_EQ(on.parameters["counts"]["spike_pixels"].get<int>(), spikes);
  // ~10000 face pixels, ~200 clusters of 2.5 pixels on average: a relative standard deviation
  // of ~8 %; 25 % is about 3 of them.
  ASSERT_GT(face, 5000);
  EXPECT_NEAR(static_cast<double>(face_spikes) / face, 0.05, 0.25 * 0.05) << face << " face pixels";
  // The face points left are still on the true surface, and a spike is not a measured vertex.
  ExpectFacePointsOnTruth(on);
  int visible_off = 0, visible_on = 0;
  for (int i = 0; i < Model().num_vertices(); ++i) {
    EXPECT_LE(on.ground_truth_visible[i], off.ground_truth_visible[i]) << i;
    visible_off += off.ground_truth_visible[i];
    visible_on += on.ground_truth_visible[i];
  }
  EXPECT_LT(visible_on, visible_off);
  EXPECT_EQ(SceneLabelName(kLabelSpike), "spike");
}

TEST(MakeScanCase, FrontalFaceIsMostlyMeasuredAndVisibleVerticesAreOnTheScan) {
  CaseOptions options = SmallCase();
  options.scanner.rows = 240;
  options.scanner.cols = 320;
  options.scanner.pixel_size_mm = 1.4;
  options.max_rotation_deg = 0.0;
  const ScanCase scan_case = MakeSynthScanCase(Model(), SynthFaceOptions(), options, 3);
  int visible = 0;
  const SurfaceIndex scan_index(scan_case.scan);
  std::vector<double> distances;
  for (int i = 0; i < Model().num_vertices(); ++i) {
    if (!scan_case.ground_truth_visible[i]) continue;
    ++visible;
    distances.push_back(scan_index.Closest(scan_case.ground_truth.positions.row(i).transpose()).distance);
  }
  // The under-chin, the nose's underside and the rims of the openings are hidden from the front.
  EXPECT_GT(visible, 0.8 * Model().num_vertices());
  // A measured vertex is within about a pixel (1.4 mm) of the triangulated scan, except a few at
  // grazing angles under the chin, where the scan's points are 5 mm apart and its triangles cut.
  std::sort(distances.begin(), distances.end());
  EXPECT_LT(distances[static_cast<size_t>(0.99 * distances.size())], 1.4);
}

TEST(WriteScanCase, SameSeedSameBytesOtherSeedOtherScan) {
  CaseOptions options = SmallCase();
  options.scanner.noise_sigma_mm = 0.2;
  options.scanner.hole_count = 2;
  const std::string root = testing::MakeTempDir("synth_case_bytes");
  for (const char* name : {"a", "b"}) {
    WriteScanCase(root + "/" + std::string(name), MakeSynthScanCase(Model(), SynthFaceOptions(), options, 7), "ply");
  }
  WriteScanCase(root + "/c", MakeSynthScanCase(Model(), SynthFaceOptions(), options, 8), "ply");
  int files = 0;
  for (const auto& entry : fs::directory_iterator(root + "/a")) {
    const std::string name = entry.path().filename().string();
    EXPECT_EQ(ReadBytes(entry.path().string()), ReadBytes(root + "/b/" + name)) << name;
    ++files;
  }
  EXPECT_GE(files, 8);
  EXPECT_NE(ReadBytes(root + "/a/scan.ply"), ReadBytes(root + "/c/scan.ply"));
}

TEST(WriteScanCase, EveryFormatLoadsBack) {
  CaseOptions options = SmallCase();
  options.scanner.noise_sigma_mm = 0.2;
  const ScanCase scan_case = MakeSynthScanCase(Model(), SynthFaceOptions(), options, 5);
  const std::string root = testing::MakeTempDir("synth_case_formats");
  for (const std::string& format : ScanFormats()) {
    const std::string dir = root + "/" + format;
    WriteScanCase(dir, scan_case, format);
    const Mesh scan = ReadMesh(dir + "/scan." + format);
    ASSERT_EQ(scan.num_vertices(), scan_case.scan.num_vertices()) << format;
    EXPECT_EQ(scan.num_triangles(), scan_case.scan.num_triangles()) << format;
    EXPECT_LT((scan.positions - scan_case.scan.positions).cwiseAbs().maxCoeff(), 1e-3) << format;
    EXPECT_TRUE(scan.has_colors()) << format;
    EXPECT_FALSE(scan.texture_path.empty()) << format;
  }
  const std::string dir = root + "/ply";
  const Mesh truth = ReadMesh(dir + "/ground_truth.ply");
  EXPECT_EQ(truth.positions, scan_case.ground_truth.positions);
  EXPECT_TRUE(truth.has_colors());
  EXPECT_TRUE(truth.has_uvs());
  const Sim3 transform = ReadSim3Json(dir + "/ground_truth.json");
  EXPECT_EQ(transform.scale, scan_case.scan_from_template.scale);
  EXPECT_EQ(transform.rotation, scan_case.scan_from_template.rotation);
  EXPECT_EQ(transform.translation, scan_case.scan_from_template.translation);
  std::ifstream labels(dir + "/scan_labels.txt");
  int lines = 0;
  for (std::string line; std::getline(labels, line);) ++lines;
  EXPECT_EQ(lines, scan_case.scan.num_vertices());
  EXPECT_THROW(WriteScanCase(root + "/bad", scan_case, "stl"), InputError);
}

TEST(MeshFaceScene, GuessesUnitAndFrameOfAGivenMesh) {
  // The template in centimetres, tilted and moved: what a user's face mesh might be.
  Mesh input = Model().template_mesh();
  Sim3 input_from_template;
  input_from_template.scale = 0.1;
  input_from_template.rotation = Eigen::AngleAxisd(0.2, Eigen::Vector3d(1, 0.3, 0).normalized()).toRotationMatrix();
  input_from_template.translation = Eigen::Vector3d(3, -40, 12);
  input.positions = input_from_template.Apply(input.positions);
  const FaceScene scene = MeshFaceScene(input, MeshFrameOptions(), FaceColorMode::kSkin, SkinParameters());
  EXPECT_EQ(scene.description["mesh_unit"], "cm");
  EXPECT_DOUBLE_EQ(scene.canonical_from_face.scale, 10.0);
  // The frame turns with the mesh: the same as the frame of the untransformed template, up to
  // the small roll that "up = +y" re-imposes after a pitch and yaw (0.3 degrees here; an 11
  // degree tilt with a roll component gives over 3).
  const FaceScene reference =
      MeshFaceScene(Model().template_mesh(), MeshFrameOptions(), FaceColorMode::kSkin, SkinParameters());
  EXPECT_EQ(reference.description["mesh_unit"], "mm");
  EXPECT_LT(RotationAngleDeg(reference.canonical_from_face.rotation,
                             scene.canonical_from_face.rotation * input_from_template.rotation),
            1.0);
  EXPECT_NEAR(scene.measures.width, 139.0, 5.0);
  const ScanCase scan_case = MakeScanCase(scene, SmallCase(), 9);
  EXPECT_EQ(scan_case.ground_truth.positions, scan_case.scan_from_template.Apply(input.positions));
  ExpectFacePointsOnTruth(scan_case);
}

TEST(MeshFaceScene, ScansTheIctFaceInCentimetres) {
  FACEFIT_REQUIRE_SHARED_DATA();
  const Mesh ict = ReadMesh(testing::SharedDataDir() + "/ict-face/neutral.obj");
  const FaceScene scene = MeshFaceScene(ict, MeshFrameOptions(), FaceColorMode::kChecker, SkinParameters());
  EXPECT_EQ(scene.description["mesh_unit"], "cm");
  const ScanCase scan_case = MakeScanCase(scene, SmallCase(), 1);
  EXPECT_EQ(scan_case.ground_truth.num_vertices(), ict.num_vertices());
  EXPECT_NEAR(scan_case.scan_from_template.scale, 10.0, 1e-12);
  ExpectFacePointsOnTruth(scan_case);
}

TEST(WriteSynthSequence, FramesShareThePoseAndFollowTheRamp) {
  const std::string dir = testing::MakeTempDir("synth_sequence");
  CaseOptions options = SmallCase();
  options.scanner.noise_sigma_mm = 0.2;
  const ExpressionRamps ramps = ParseExpressionRamps("jaw_open:0:1", "test");
  WriteSynthSequence(dir, Model(), SynthFaceOptions(), ramps, 3, 25.0, 0.0, options, 11, "ply");
  ASSERT_TRUE(fs::exists(dir + "/sequence.json"));
  const Sim3 first = ReadSim3Json(dir + "/frame_00000/ground_truth.json");
  const Sim3 last = ReadSim3Json(dir + "/frame_00002/ground_truth.json");
  EXPECT_EQ(first.rotation, last.rotation);
  EXPECT_EQ(first.translation, last.translation);
  const Mesh truth0 = ReadMesh(dir + "/frame_00000/ground_truth.ply");
  const Mesh truth2 = ReadMesh(dir + "/frame_00002/ground_truth.ply");
  const Points expected0 = first.Apply(Model().Generate(RandomIdentity(11), {{"jaw_open", 0.0}}));
  const Points expected2 = first.Apply(Model().Generate(RandomIdentity(11), {{"jaw_open", 1.0}}));
  EXPECT_LT((truth0.positions - expected0).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_LT((truth2.positions - expected2).cwiseAbs().maxCoeff(), 1e-9);
  // Frame 0 is the neutral face with the case's pose: the same as a single case of the seed.
  const ScanCase single = MakeSynthScanCase(Model(), SynthFaceOptions(), options, 11);
  EXPECT_EQ(single.scan_from_template.translation, first.translation);
}

TEST(WriteSynthSequence, HeadMotionTurnsTheHeadAndReturnsToRest) {
  const std::string dir = testing::MakeTempDir("synth_sequence_motion");
  const ExpressionRamps ramps = ParseExpressionRamps("jaw_open:0", "test");
  WriteSynthSequence(dir, Model(), SynthFaceOptions(), ramps, 5, 25.0, 6.0, SmallCase(), 11, "ply");
  const Sim3 rest = ReadSim3Json(dir + "/frame_00000/ground_truth.json");
  // t = 0.25: yaw 6 sin(pi / 2) = 6 degrees, pitch 3 sin(pi) = 0; t = 1: back at rest.
  const Sim3 turned = ReadSim3Json(dir + "/frame_00001/ground_truth.json");
  const Sim3 end = ReadSim3Json(dir + "/frame_00004/ground_truth.json");
  EXPECT_NEAR(Eigen::AngleAxisd(rest.rotation.transpose() * turned.rotation).angle() * 180.0 / M_PI,
              6.0, 1e-9);
  EXPECT_LT((end.rotation - rest.rotation).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_THROW(WriteSynthSequence(dir + "/bad", Model(), SynthFaceOptions(), ramps, 2, 25.0, 50.0,
                                  SmallCase(), 11, "ply"),
               InputError);
}

TEST(CaseOptions, CheckNamesTheField) {
  CaseOptions options;
  options.unit = "inch";
  EXPECT_THROW(options.Check(), InputError);
  options.unit = "m";
  options.scale_ratio = 1e4;
  EXPECT_INPUT_ERROR(options.Check(), "scale_ratio");
  options.scale_ratio = 1.0;
  options.max_pitch_deg = 91.0;
  EXPECT_INPUT_ERROR(options.Check(), "max_pitch_deg");
}

// A yaw/pitch/roll turn leaves the random-axis cases as they were and turns the head by the
// drawn angles, within their bounds, as case.json records.
TEST(MakeSynthScanCase, YawPitchRollTurnsWithinItsBounds) {
  TemplateOptions template_options;
  template_options.target_vertices = 3000;
  const FaceModel model(template_options);
  CaseOptions options;
  options.scanner.rows = 120;
  options.scanner.cols = 160;
  options.scanner.pixel_size_mm = 2.6;
  const ScanCase plain = MakeSynthScanCase(model, SynthFaceOptions(), options, 4);
  EXPECT_FALSE(plain.parameters["pose"].contains("yaw_pitch_roll_deg"));
  options.max_rotation_deg = 0.0;
  options.max_yaw_deg = 20.0;
  options.max_pitch_deg = 20.0;
  options.max_roll_deg = 10.0;
  const ScanCase turned = MakeSynthScanCase(model, SynthFaceOptions(), options, 4);
  const auto& angles = turned.parameters["pose"]["yaw_pitch_roll_deg"];
  ASSERT_EQ(angles.size(), 3u);
  EXPECT_LE(std::abs(angles[0].get<double>()), 20.0);
  EXPECT_LE(std::abs(angles[2].get<double>()), 10.0);
  const Eigen::Matrix3d expected =
      (Eigen::AngleAxisd(angles[0].get<double>() * M_PI / 180.0, Eigen::Vector3d::UnitY()) *
       Eigen::AngleAxisd(angles[1].get<double>() * M_PI / 180.0, Eigen::Vector3d::UnitX()) *
       Eigen::AngleAxisd(angles[2].get<double>() * M_PI / 180.0, Eigen::Vector3d::UnitZ()))
          .toRotationMatrix();
  // The synthetic face's own frame is the canonical one: the true rotation is the turn itself.
  EXPECT_LT((turned.scan_from_template.rotation - expected).norm(), 1e-12);
}

}  // namespace
}  // namespace facefit
