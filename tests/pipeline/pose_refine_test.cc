#include "facefit/pipeline/pose_refine.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>

#include "facefit/util/errors.h"
#include "tests/support/test_data.h"

namespace facefit {
namespace {

// A curved patch with an off-centre bump (a stand-in face with one feature, so no similarity but
// the true one maps it onto itself), side 20.
Mesh BumpedPatch() {
  Mesh patch = testing::MakeGrid(24, 24, 20.0, 20.0);
  for (int i = 0; i < patch.num_vertices(); ++i) {
    const double x = patch.positions(i, 0) - 10.0, y = patch.positions(i, 1) - 10.0;
    patch.positions(i, 2) = std::sqrt(900.0 - x * x - y * y) - 30.0 +
                            3.0 * std::exp(-((x - 2) * (x - 2) + (y - 3) * (y - 3)) / 12.0);
  }
  return patch;
}

Sim3 TruePose() {
  Sim3 pose;
  pose.scale = 2.5;
  pose.rotation = Eigen::AngleAxisd(0.4, Eigen::Vector3d(1, 2, 0.5).normalized()).toRotationMatrix();
  pose.translation = Eigen::Vector3d(10, -4, 7);
  return pose;
}

ShellFitOptions ProbeOptions() {
  ShellFitOptions options;
  options.schedule.iterations_per_stage = 3;
  // Three in every stage, where the bounds below were measured (tapered, the softest stage
  // gets two, and three rounds close a sixth of the scale gap instead of a quarter).
  options.schedule.iteration_taper = 0.0;
  options.max_distance = 0.3;  // The 6 % scale error below moves the rim by ~0.07 h.
  return options;
}

TEST(RefinePoseByFit, MovesAWrongScaleTowardTheTruth) {
  const Mesh patch = BumpedPatch();
  const Sim3 truth = TruePose();
  Mesh scan = patch;
  scan.positions = truth.Apply(patch.positions);
  const SurfaceIndex index(scan);
  Sim3 start = truth;
  start.scale *= 1.06;
  PoseRefineOptions options;
  options.rounds = 3;
  const PoseRefineResult result = RefinePoseByFit(patch, index, start, ProbeOptions(), options);
  ASSERT_FALSE(result.history.empty());
  const double before = std::abs(start.scale / truth.scale - 1.0);
  const double after = std::abs(result.scan_from_template.scale / truth.scale - 1.0);
  // Each round closes a part of the gap (the shell resists the tangential sliding that would
  // close it at once): the error must shrink every round and by a quarter over three.
  double previous = before;
  for (const Sim3& pose : result.history) {
    const double error = std::abs(pose.scale / truth.scale - 1.0);
    EXPECT_LT(error, previous) << "scale " << pose.scale;
    previous = error;
  }
  EXPECT_LT(after, 0.75 * before) << "scale " << result.scan_from_template.scale;
  // The start has no rotation error; the probes' three iterations a stage leave about a degree
  // of the bump's slide in the fitted pose (measured 1.05 with the default kept factors, 0.93
  // with exact solves, 0.06 with five iterations a stage).
  EXPECT_LT(RotationAngleDeg(result.scan_from_template.rotation, truth.rotation), 1.5);
}

TEST(RefinePoseByFit, KeepsTheTruePose) {
  const Mesh patch = BumpedPatch();
  const Sim3 truth = TruePose();
  Mesh scan = patch;
  scan.positions = truth.Apply(patch.positions);
  PoseRefineOptions options;
  options.rounds = 2;
  const PoseRefineResult result =
      RefinePoseByFit(patch, SurfaceIndex(scan), truth, ProbeOptions(), options);
  // The probe fit of a template onto its own copy returns it up to rounding: one round, no
  // motion beyond the tolerance.
  EXPECT_EQ(result.history.size(), 1u);
  EXPECT_NEAR(result.scan_from_template.scale / truth.scale, 1.0, 1e-8);
  EXPECT_LT(result.vertex_motion.front(), 1e-6);
}

TEST(RefinePoseByFit, ZeroRoundsKeepsThePoseAndBadOptionsAreInputErrors) {
  const Mesh patch = BumpedPatch();
  PoseRefineOptions options;
  const PoseRefineResult result =
      RefinePoseByFit(patch, SurfaceIndex(patch), TruePose(), ProbeOptions(), options);
  EXPECT_TRUE(result.history.empty());
  EXPECT_EQ(result.scan_from_template.scale, TruePose().scale);
  options.rounds = 21;
  EXPECT_THROW(options.Check(), InputError);
  options.rounds = 1;
  options.probe_stages = 0;
  EXPECT_THROW(options.Check(), InputError);
}

// The shared-index path is the two-step path: refine, then fit from the refined pose.
TEST(RefineAndFit, EqualsRefinementThenFit) {
  const Mesh patch = BumpedPatch();
  const Sim3 truth = TruePose();
  Mesh scan = patch;
  scan.positions = truth.Apply(patch.positions);
  Sim3 start = truth;
  start.scale *= 1.06;
  PoseRefineOptions options;
  options.rounds = 2;
  const RefinedFitResult run = RefineAndFit(patch, scan, start, ProbeOptions(), options);
  const PoseRefineResult refined =
      RefinePoseByFit(patch, SurfaceIndex(scan), start, ProbeOptions(), options);
  ASSERT_EQ(run.refinement.history.size(), refined.history.size());
  EXPECT_EQ(run.refinement.scan_from_template.scale, refined.scan_from_template.scale);
  // The final fit reuses the probes' shell system.
  ASSERT_NE(refined.system, nullptr);
  FitSession session(patch, refined.scan_from_template, ProbeOptions(), refined.system);
  const FitResult fit = session.Fit(scan);
  EXPECT_EQ(run.fit.fitted.positions, fit.fitted.positions);
  EXPECT_GE(run.fit.setup_seconds, 0.0);
  EXPECT_GE(run.fit.seconds, run.fit.setup_seconds);

  // No rounds: the fit from the given pose.
  options.rounds = 0;
  const RefinedFitResult unrefined = RefineAndFit(patch, scan, start, ProbeOptions(), options);
  EXPECT_TRUE(unrefined.refinement.history.empty());
  EXPECT_EQ(unrefined.fit.fitted.positions, Fit(patch, scan, start, ProbeOptions()).fitted.positions);
}

TEST(RefineAndFit, AScanWithoutTrianglesIsAnInputError) {
  const Mesh patch = BumpedPatch();
  Mesh cloud;
  cloud.positions = patch.positions;
  EXPECT_THROW(RefineAndFit(patch, cloud, TruePose(), ProbeOptions(), PoseRefineOptions()),
               InputError);
}

}  // namespace
}  // namespace facefit
