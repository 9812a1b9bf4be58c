#include "solvers/closed_form/umeyama.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <random>

namespace facefit {
namespace {

// Exact pairs leave only rounding: a few hundred ulps of the coordinates' magnitude.
constexpr double kExactTolerance = 1e-9;

Eigen::Matrix3d RandomRotation(std::mt19937* rng) {
  std::normal_distribution<double> normal;
  Eigen::Quaterniond q(normal(*rng), normal(*rng), normal(*rng), normal(*rng));
  return q.normalized().toRotationMatrix();
}

Sim3 RandomSimilarity(std::mt19937* rng) {
  std::uniform_real_distribution<double> log10_scale(-3.0, 3.0);
  std::normal_distribution<double> normal;
  Sim3 sim;
  sim.scale = std::pow(10.0, log10_scale(*rng));
  sim.rotation = RandomRotation(rng);
  sim.translation = Eigen::Vector3d(normal(*rng), normal(*rng), normal(*rng)) * 10.0 * sim.scale;
  return sim;
}

Points RandomPoints(int n, std::mt19937* rng) {
  std::normal_distribution<double> normal;
  Points points(n, 3);
  for (int i = 0; i < n; ++i) points.row(i) << normal(*rng), normal(*rng), 0.5 * normal(*rng);
  points.rowwise() += Eigen::RowVector3d(3.0, -2.0, 5.0);  // Off the origin on purpose.
  return points;
}

Points RandomUnitVectors(int n, std::mt19937* rng) {
  std::normal_distribution<double> normal;
  Points vectors(n, 3);
  for (int i = 0; i < n; ++i) {
    vectors.row(i) << normal(*rng), normal(*rng), normal(*rng);
    vectors.row(i).normalize();
  }
  return vectors;
}

// Angle (radians) between two rotations to first order, without acos' loss of precision near 0.
double RotationDistance(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  return (a - b).norm() / std::sqrt(2.0);
}

void ExpectSameSimilarity(const Sim3& expected, const Sim3& actual, double tolerance) {
  EXPECT_NEAR(actual.scale / expected.scale, 1.0, tolerance);
  EXPECT_LT(RotationDistance(expected.rotation, actual.rotation), tolerance);
  EXPECT_LT((actual.translation - expected.translation).norm(),
            tolerance * (1.0 + expected.translation.norm()));
}

TEST(EstimateSimilarityPointToPoint, RecoversKnownSimilarityFromExactPairs) {
  std::mt19937 rng(7);
  for (int trial = 0; trial < 50; ++trial) {
    const Sim3 truth = RandomSimilarity(&rng);
    const Points source = RandomPoints(40, &rng);
    const Points target = truth.Apply(source);
    Sim3 estimate;
    ASSERT_TRUE(EstimateSimilarityPointToPoint(source, target, Eigen::VectorXd::Ones(40), {},
                                               /*estimate_scale=*/true, &estimate));
    ExpectSameSimilarity(truth, estimate, kExactTolerance);
    EXPECT_NEAR(estimate.rotation.determinant(), 1.0, 1e-12);
  }
}

TEST(EstimateSimilarityPointToPoint, ZeroWeightsIgnoreOutliers) {
  std::mt19937 rng(8);
  const Sim3 truth = RandomSimilarity(&rng);
  const Points source = RandomPoints(60, &rng);
  Points target = truth.Apply(source);
  Eigen::VectorXd weights = Eigen::VectorXd::Ones(60);
  for (int i = 0; i < 60; i += 3) {
    target.row(i) += Eigen::RowVector3d(100.0, -50.0, 30.0) * truth.scale;
    weights(i) = 0.0;
  }
  Sim3 estimate;
  ASSERT_TRUE(EstimateSimilarityPointToPoint(source, target, weights, {}, true, &estimate));
  ExpectSameSimilarity(truth, estimate, kExactTolerance);
}

TEST(EstimateSimilarityPointToPoint, InvariantToScalingBothPointSets) {
  std::mt19937 rng(9);
  const Sim3 truth = RandomSimilarity(&rng);
  const Points source = RandomPoints(30, &rng);
  Points target = truth.Apply(source);
  std::normal_distribution<double> noise(0.0, 0.05 * truth.scale);
  for (int i = 0; i < target.rows(); ++i) {
    target.row(i) += Eigen::RowVector3d(noise(rng), noise(rng), noise(rng));
  }
  const Eigen::VectorXd weights = Eigen::VectorXd::LinSpaced(30, 0.5, 2.0);
  Sim3 reference;
  ASSERT_TRUE(EstimateSimilarityPointToPoint(source, target, weights, {}, true, &reference));
  for (const double factor : {1e-3, 1e3}) {
    Sim3 scaled;
    ASSERT_TRUE(EstimateSimilarityPointToPoint(source * factor, target * factor, weights, {},
                                               true, &scaled));
    EXPECT_NEAR(scaled.scale / reference.scale, 1.0, kExactTolerance);
    EXPECT_LT(RotationDistance(reference.rotation, scaled.rotation), kExactTolerance);
    EXPECT_LT((scaled.translation / factor - reference.translation).norm(),
              kExactTolerance * (1.0 + reference.translation.norm()));
  }
}

TEST(EstimateSimilarityPointToPoint, ReflectionGuardReturnsProperRotation) {
  std::mt19937 rng(10);
  const Points source = RandomPoints(50, &rng);
  // The best orthogonal map is the mirror diag(1, 1, -1); a rotation must be returned anyway.
  Points target = source;
  target.col(2) *= -1.0;
  Sim3 estimate;
  ASSERT_TRUE(EstimateSimilarityPointToPoint(source, target, Eigen::VectorXd::Ones(50), {}, true,
                                             &estimate));
  EXPECT_NEAR(estimate.rotation.determinant(), 1.0, 1e-12);
  EXPECT_NEAR((estimate.rotation.transpose() * estimate.rotation - Eigen::Matrix3d::Identity())
                  .norm(),
              0.0, 1e-12);
  EXPECT_GT(estimate.scale, 0.0);
  // The guard's answer is optimal among rotations: no random proper rotation does better.
  const double best = PointToPointCost(source, target, Eigen::VectorXd::Ones(50), estimate);
  for (int trial = 0; trial < 200; ++trial) {
    Sim3 other = estimate;
    other.rotation = RandomRotation(&rng);
    EXPECT_GE(PointToPointCost(source, target, Eigen::VectorXd::Ones(50), other), best);
  }
}

TEST(EstimateSimilarityPointToPoint, RejectsDegenerateInput) {
  Points source(4, 3), target(4, 3);
  source << 0, 0, 0, 1, 1, 1, 2, 2, 2, 3, 3, 3;  // Collinear.
  target = source;
  Sim3 estimate;
  estimate.scale = 7.0;
  EXPECT_FALSE(EstimateSimilarityPointToPoint(source, target, Eigen::VectorXd::Ones(4), {}, true,
                                              &estimate));
  EXPECT_FALSE(EstimateSimilarityPointToPoint(source, target, Eigen::VectorXd::Zero(4), {}, true,
                                              &estimate));
  EXPECT_EQ(estimate.scale, 7.0);  // Untouched on failure.
}

TEST(EstimateSimilarityPointToPoint, ScaleBoundsGiveTheBoundedOptimum) {
  std::mt19937 rng(11);
  Sim3 truth = RandomSimilarity(&rng);
  truth.scale = 2.0;
  const Points source = RandomPoints(30, &rng);
  const Points target = truth.Apply(source);
  const Eigen::VectorXd weights = Eigen::VectorXd::Ones(30);
  ScaleBounds bounds;
  bounds.min_scale = 0.5;
  bounds.max_scale = 1.5;
  Sim3 bounded;
  ASSERT_TRUE(EstimateSimilarityPointToPoint(source, target, weights, bounds, true, &bounded));
  EXPECT_DOUBLE_EQ(bounded.scale, 1.5);
  // Optimal among all scales in the bounds with their best translation (rotation fixed).
  const double best = PointToPointCost(source, target, weights, bounded);
  for (double scale = 0.5; scale < 1.5; scale += 0.05) {
    Sim3 other = bounded;
    other.scale = scale;
    const Eigen::Vector3d mu_a = source.colwise().mean();
    const Eigen::Vector3d mu_b = target.colwise().mean();
    other.translation = mu_b - scale * other.rotation * mu_a;
    EXPECT_GT(PointToPointCost(source, target, weights, other), best);
  }
}

TEST(EstimateSimilarityPointToPoint, FixedScaleIsRigid) {
  std::mt19937 rng(12);
  Sim3 truth = RandomSimilarity(&rng);
  truth.scale = 1.0;
  const Points source = RandomPoints(30, &rng);
  const Points target = truth.Apply(source);
  Sim3 estimate;
  ASSERT_TRUE(EstimateSimilarityPointToPoint(source, target, Eigen::VectorXd::Ones(30), {},
                                             /*estimate_scale=*/false, &estimate));
  EXPECT_EQ(estimate.scale, 1.0);
  ExpectSameSimilarity(truth, estimate, kExactTolerance);
}

TEST(EstimateSimilarityPointToPlane, RecoversKnownSimilarityFromExactPairs) {
  std::mt19937 rng(13);
  for (int trial = 0; trial < 20; ++trial) {
    const Sim3 truth = RandomSimilarity(&rng);
    const Points source = RandomPoints(80, &rng);
    const Points target = truth.Apply(source);
    const Points normals = RandomUnitVectors(80, &rng);
    // Start 15 degrees, 30 % in scale and a tenth of the cloud's size away.
    Sim3 estimate = truth;
    estimate.rotation =
        Eigen::AngleAxisd(15.0 * M_PI / 180.0, Eigen::Vector3d(1, 2, 3).normalized()) *
        truth.rotation;
    estimate.scale *= 1.3;
    estimate.translation += Eigen::Vector3d(0.1, 0.0, -0.1) * truth.scale;
    PointToPlaneSolveOptions options;
    options.max_steps = 100;
    ASSERT_TRUE(EstimateSimilarityPointToPlane(source, target, normals, Eigen::VectorXd::Ones(80),
                                               options, &estimate));
    ExpectSameSimilarity(truth, estimate, kExactTolerance);
  }
}

TEST(EstimateSimilarityPointToPlane, InvariantToScalingBothPointSets) {
  std::mt19937 rng(14);
  const Sim3 truth = RandomSimilarity(&rng);
  const Points source = RandomPoints(50, &rng);
  Points target = truth.Apply(source);
  std::normal_distribution<double> noise(0.0, 0.05 * truth.scale);
  for (int i = 0; i < target.rows(); ++i) {
    target.row(i) += Eigen::RowVector3d(noise(rng), noise(rng), noise(rng));
  }
  const Points normals = RandomUnitVectors(50, &rng);
  const Eigen::VectorXd weights = Eigen::VectorXd::Ones(50);
  PointToPlaneSolveOptions options;
  options.max_steps = 200;
  Sim3 reference = truth;
  ASSERT_TRUE(EstimateSimilarityPointToPlane(source, target, normals, weights, options, &reference));
  for (const double factor : {1e-3, 1e3}) {
    Sim3 scaled = truth;
    scaled.translation *= factor;
    ASSERT_TRUE(EstimateSimilarityPointToPlane(source * factor, target * factor, normals, weights,
                                               options, &scaled));
    EXPECT_NEAR(scaled.scale / reference.scale, 1.0, 1e-8);
    EXPECT_LT(RotationDistance(reference.rotation, scaled.rotation), 1e-8);
    EXPECT_LT((scaled.translation / factor - reference.translation).norm(),
              1e-8 * (1.0 + reference.translation.norm()));
  }
}

TEST(EstimateSimilarityPointToPlane, NeverRaisesTheCost) {
  std::mt19937 rng(15);
  const Sim3 truth = RandomSimilarity(&rng);
  const Points source = RandomPoints(50, &rng);
  Points target = truth.Apply(source);
  std::normal_distribution<double> noise(0.0, 0.3 * truth.scale);
  for (int i = 0; i < target.rows(); ++i) {
    target.row(i) += Eigen::RowVector3d(noise(rng), noise(rng), noise(rng));
  }
  const Points normals = RandomUnitVectors(50, &rng);
  const Eigen::VectorXd weights = Eigen::VectorXd::Ones(50);
  Sim3 pose = truth;
  pose.scale *= 0.5;
  const double before = PointToPlaneCost(source, target, normals, weights, pose);
  PointToPlaneSolveOptions options;
  options.max_steps = 1;
  ASSERT_TRUE(EstimateSimilarityPointToPlane(source, target, normals, weights, options, &pose));
  EXPECT_LE(PointToPlaneCost(source, target, normals, weights, pose), before);
}

// keep_plane: a start that maps the source's plane onto the target plane, and a truth that keeps
// it (a rotation about its normal, a shift within it, a scale about one of its points), is
// recovered exactly, and the plane stays put at every step however the pairs pull.
TEST(EstimateSimilarityPointToPlane, KeepPlaneRecoversAPlaneKeepingTruthAndKeepsThePlane) {
  std::mt19937 rng(16);
  const Eigen::Vector3d normal = Eigen::Vector3d(1.0, 0.2, -0.3).normalized();
  const Eigen::Vector3d point(0.5, -1.0, 2.0);
  for (int trial = 0; trial < 10; ++trial) {
    const Points source = RandomPoints(80, &rng);
    const Points normals = RandomUnitVectors(80, &rng);
    // truth = start moved by a plane-keeping motion about `point`.
    Sim3 start;
    start.translation = Eigen::Vector3d(0.3, 0.1, -0.2);
    Sim3 keep;
    keep.scale = 1.2;
    keep.rotation = Eigen::AngleAxisd(0.3, normal).toRotationMatrix();
    keep.translation = point - keep.scale * keep.rotation * point + 0.4 * normal.unitOrthogonal();
    const Sim3 truth = keep * start;
    PointToPlaneSolveOptions options;
    options.max_steps = 100;
    options.keep_plane = true;
    options.plane_normal = normal;
    options.plane_point = point;
    Sim3 estimate = start;
    ASSERT_TRUE(EstimateSimilarityPointToPlane(source, truth.Apply(source), normals,
                                               Eigen::VectorXd::Ones(80), options, &estimate));
    ExpectSameSimilarity(truth, estimate, kExactTolerance);

    // Pairs that pull off the plane (a tilted truth): the result still keeps it.
    Sim3 tilted = truth;
    tilted.rotation = Eigen::AngleAxisd(0.2, normal.unitOrthogonal()).toRotationMatrix() * truth.rotation;
    estimate = start;
    ASSERT_TRUE(EstimateSimilarityPointToPlane(source, tilted.Apply(source), normals,
                                               Eigen::VectorXd::Ones(80), options, &estimate));
    const Sim3 motion = estimate * start.Inverse();
    EXPECT_NEAR((motion.rotation * normal).dot(normal), 1.0, kExactTolerance);
    EXPECT_NEAR(normal.dot(motion * point - point), 0.0, kExactTolerance);
  }
}

// A stretched similarity with stretches 0.9-1.15 times a random similarity's scale, along
// random right-handed axes.
StretchedSimilarity RandomStretchedSimilarity(std::mt19937* rng) {
  const Sim3 similarity = RandomSimilarity(rng);
  std::uniform_real_distribution<double> factor(0.9, 1.15);
  StretchedSimilarity stretched = StretchedSimilarity::FromSim3(similarity, RandomRotation(rng));
  for (int k = 0; k < 3; ++k) stretched.stretch(k) *= factor(*rng);
  return stretched;
}

void ExpectSameStretched(const StretchedSimilarity& expected, const StretchedSimilarity& actual,
                         double tolerance) {
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(actual.stretch(k) / expected.stretch(k), 1.0, tolerance);
  EXPECT_LT(RotationDistance(expected.rotation, actual.rotation), tolerance);
  EXPECT_LT((actual.translation - expected.translation).norm(),
            tolerance * (expected.MeanScale() + expected.translation.norm()));
}

TEST(EstimateStretchedSimilarityPointToPlane, RecoversKnownStretchedSimilarityFromExactPairs) {
  std::mt19937 rng(17);
  for (int trial = 0; trial < 20; ++trial) {
    const StretchedSimilarity truth = RandomStretchedSimilarity(&rng);
    const Points source = RandomPoints(120, &rng);
    const Points normals = RandomUnitVectors(120, &rng);
    // Start at the truth's nearest similarity turned by 10 degrees: equal stretches, 5-15 % off.
    Sim3 similarity;
    ASSERT_TRUE(NearestSimilarity(truth, source, &similarity));
    similarity.rotation =
        Eigen::AngleAxisd(10.0 * M_PI / 180.0, Eigen::Vector3d(1, -2, 1).normalized()) *
        similarity.rotation;
    StretchedSimilarity estimate = StretchedSimilarity::FromSim3(similarity, truth.axes);
    StretchSolveOptions options;
    options.max_steps = 100;
    ASSERT_TRUE(EstimateStretchedSimilarityPointToPlane(
        source, truth.Apply(source), normals, Eigen::VectorXd::Ones(120), options, &estimate));
    ExpectSameStretched(truth, estimate, kExactTolerance);
    EXPECT_LT(StretchedPointToPlaneCost(source, truth.Apply(source), normals,
                                        Eigen::VectorXd::Ones(120), estimate),
              1e-20 * truth.MeanScale() * truth.MeanScale());
  }
}

TEST(EstimateStretchedSimilarityPointToPlane, InvariantToScalingBothPointSets) {
  std::mt19937 rng(18);
  const StretchedSimilarity truth = RandomStretchedSimilarity(&rng);
  const Points source = RandomPoints(60, &rng);
  Points target = truth.Apply(source);
  std::normal_distribution<double> noise(0.0, 0.05 * truth.MeanScale());
  for (int i = 0; i < target.rows(); ++i) {
    target.row(i) += Eigen::RowVector3d(noise(rng), noise(rng), noise(rng));
  }
  const Points normals = RandomUnitVectors(60, &rng);
  const Eigen::VectorXd weights = Eigen::VectorXd::Ones(60);
  StretchSolveOptions options;
  options.max_steps = 200;
  StretchedSimilarity reference = truth;
  ASSERT_TRUE(EstimateStretchedSimilarityPointToPlane(source, target, normals, weights, options,
                                                      &reference));
  for (const double factor : {1e-3, 1e3}) {
    StretchedSimilarity scaled = truth;
    scaled.translation *= factor;
    ASSERT_TRUE(EstimateStretchedSimilarityPointToPlane(source * factor, target * factor, normals,
                                                        weights, options, &scaled));
    StretchedSimilarity back = scaled;
    back.translation /= factor;
    ExpectSameStretched(reference, back, 1e-8);
  }
}

// With a bound on the stretches' ratio they stay within it however hard the pairs pull (ratio 1:
// a similarity).
TEST(EstimateStretchedSimilarityPointToPlane, KeepsTheStretchesWithinTheRatioBound) {
  std::mt19937 rng(19);
  StretchedSimilarity truth = RandomStretchedSimilarity(&rng);
  truth.stretch = truth.MeanScale() * Eigen::Vector3d(1.3, 1.0, 0.75);
  const Points source = RandomPoints(80, &rng);
  const Points normals = RandomUnitVectors(80, &rng);
  for (const double bound : {1.0, 1.2}) {
    Sim3 similarity;
    ASSERT_TRUE(NearestSimilarity(truth, source, &similarity));
    StretchedSimilarity estimate = StretchedSimilarity::FromSim3(similarity, truth.axes);
    StretchSolveOptions options;
    options.max_steps = 100;
    options.max_stretch_ratio = bound;
    ASSERT_TRUE(EstimateStretchedSimilarityPointToPlane(
        source, truth.Apply(source), normals, Eigen::VectorXd::Ones(80), options, &estimate));
    EXPECT_LE(estimate.stretch.maxCoeff() / estimate.stretch.minCoeff(), bound * (1.0 + 1e-12));
    EXPECT_GT(estimate.stretch.maxCoeff() / estimate.stretch.minCoeff(), bound * (1.0 - 1e-3));
  }
}

// The nearest similarity of equal stretches is the similarity itself, and of unequal ones the
// least-squares similarity of the moved points (here checked by its optimality: no other scale
// along its rotation does better).
TEST(NearestSimilarity, IsTheLeastSquaresSimilarityOfTheStretchedPoints) {
  std::mt19937 rng(20);
  const Points points = RandomPoints(100, &rng);
  const Sim3 similarity = RandomSimilarity(&rng);
  Sim3 nearest;
  ASSERT_TRUE(NearestSimilarity(StretchedSimilarity::FromSim3(similarity, RandomRotation(&rng)),
                                points, &nearest));
  ExpectSameSimilarity(similarity, nearest, kExactTolerance);

  const StretchedSimilarity stretched = RandomStretchedSimilarity(&rng);
  ASSERT_TRUE(NearestSimilarity(stretched, points, &nearest));
  const Points moved = stretched.Apply(points);
  const auto cost = [&](const Sim3& pose) { return (pose.Apply(points) - moved).squaredNorm(); };
  EXPECT_GT(nearest.scale, stretched.stretch.minCoeff());
  EXPECT_LT(nearest.scale, stretched.stretch.maxCoeff());
  for (const double factor : {0.99, 1.01}) {
    Sim3 other = nearest;
    other.scale *= factor;
    other.translation = moved.colwise().mean().transpose() -
                        other.scale * other.rotation * points.colwise().mean().transpose();
    EXPECT_GT(cost(other), cost(nearest));
  }
}

}  // namespace
}  // namespace facefit
