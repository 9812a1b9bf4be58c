#include "facefit/pipeline/verdict.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <set>

#include "facefit/pipeline/align.h"
#include "facefit/synth/face_model.h"
#include "facefit/util/errors.h"
#include "support/face_template.h"
#include "support/test_data.h"

namespace facefit {
namespace {

ShellFitOptions QuickFit() {
  ShellFitOptions options;
  options.schedule.stages = 3;
  options.schedule.iterations_per_stage = 3;
  return options;
}

// The template fitted to itself in another frame is the ideal fit: every measure at its best.
TEST(JudgeFit, TheTemplateOnItselfIsOk) {
  const Mesh& tmpl = testing::SmallFaceTemplate();
  Sim3 pose;
  pose.scale = 0.01;
  pose.rotation = Eigen::AngleAxisd(0.5, Eigen::Vector3d(1, 1, 0).normalized()).toRotationMatrix();
  pose.translation = Eigen::Vector3d(1, 2, 3);
  Mesh scan = tmpl;
  scan.positions = pose.Apply(tmpl.positions);
  scan.normals.resize(0, 3);
  const FitResult fit = Fit(tmpl, scan, pose, QuickFit());
  const VerdictOptions options;
  const VerdictTemplate judged = MakeVerdictTemplate(tmpl, options);
  EXPECT_FALSE(judged.mirror.empty());  // The synthetic face is mirror symmetric.
  int core = 0;
  for (const bool c : judged.core) core += c;
  EXPECT_GT(core, 0);
  EXPECT_LT(core, tmpl.num_vertices());
  const FitVerdict verdict =
      JudgeFit(tmpl, judged, StretchedSimilarity::FromSim3(pose), fit, "", options);
  EXPECT_TRUE(verdict.ok) << (verdict.reasons.empty() ? "" : verdict.reasons.front());
  // Boundary vertices pair with the scan's boundary, which the fit rejects.
  EXPECT_GT(verdict.accepted_fraction, 0.9);
  EXPECT_GT(verdict.core_coverage, 0.99);
  EXPECT_LT(verdict.rms, 1e-6);
  EXPECT_LT(verdict.asymmetry, 0.05);
  EXPECT_LT(verdict.pose_drift, 1e-6);
  EXPECT_LT(verdict.deformation, 1e-6);
  const nlohmann::json json = VerdictToJson(verdict, options);
  EXPECT_EQ(json["status"], "ok");
  EXPECT_TRUE(json["reasons"].empty());
}

// The alignment's estimate of the template's mirror plane (over its own vertex sample) serves the
// verdict: the same mirror pairs, less the few within rounding of the 2 % partner tolerance.
TEST(MakeVerdictTemplate, TakesTheAlignmentsMirrorPlane) {
  const Mesh& tmpl = testing::SmallFaceTemplate();
  Mesh scan = tmpl;
  scan.positions *= 10.0;
  const AlignResult aligned = Align(tmpl, scan, SicpOptions());
  ASSERT_TRUE(aligned.template_mirror.usable);
  const VerdictOptions options;
  const VerdictTemplate own = MakeVerdictTemplate(tmpl, options);
  const VerdictTemplate shared = MakeVerdictTemplate(tmpl, options, &aligned.template_mirror);
  EXPECT_EQ(shared.core, own.core);
  ASSERT_FALSE(own.mirror.empty());
  const std::set<std::pair<int, int>> own_pairs(own.mirror.begin(), own.mirror.end());
  int common = 0;
  for (const auto& pair : shared.mirror) common += own_pairs.count(pair);
  EXPECT_GT(common, 0.95 * own.mirror.size());
  EXPECT_GT(common, 0.95 * shared.mirror.size());
  // A given plane is the one used (a turned one pairs few vertices), unless it is not usable.
  MirrorPlaneResult turned = aligned.template_mirror;
  turned.plane.normal = Eigen::AngleAxisd(0.5, Eigen::Vector3d::UnitY()) * turned.plane.normal;
  EXPECT_LT(MakeVerdictTemplate(tmpl, options, &turned).mirror.size(), 0.5 * own.mirror.size());
  turned.usable = false;
  EXPECT_EQ(MakeVerdictTemplate(tmpl, options, &turned).mirror, own.mirror);
}

// Scans with no face in them end suspect, with reasons: a sphere and a plane of the face's size.
TEST(JudgeFit, ASceneWithoutAFaceIsSuspect) {
  const Mesh& tmpl = testing::SmallFaceTemplate();
  const VerdictOptions options;
  const VerdictTemplate judged = MakeVerdictTemplate(tmpl, options);
  const double width = tmpl.positions.col(0).maxCoeff() - tmpl.positions.col(0).minCoeff();
  Mesh sphere = testing::MakeSphere(60, 120, 0.6 * width);
  Mesh plane = testing::MakeGrid(80, 80, 2.0 * width, 2.0 * width);
  plane.positions.rowwise() -= Eigen::RowVector3d(width, width, 0.0);
  for (const Mesh* scan : {&sphere, &plane}) {
    const AlignResult align = Align(tmpl, *scan, SicpOptions());
    const FitResult fit = Fit(tmpl, *scan, align.scan_from_template, QuickFit());
    const FitVerdict verdict = JudgeFit(tmpl, judged, align.stretched, fit, align.warning, options);
    EXPECT_FALSE(verdict.ok) << (scan == &sphere ? "sphere" : "plane") << ": deformation "
                             << verdict.deformation << ", drift " << verdict.pose_drift;
    EXPECT_FALSE(verdict.reasons.empty());
  }
}

TEST(VerdictOptions, CheckNamesTheBadField) {
  VerdictOptions options;
  options.core_fraction = 1.0;
  EXPECT_THROW(options.Check(), InputError);
  options = VerdictOptions();
  options.max_rms = -1.0;
  EXPECT_THROW(options.Check(), InputError);
}

}  // namespace
}  // namespace facefit
