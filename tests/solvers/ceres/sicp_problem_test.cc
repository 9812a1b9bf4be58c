#include "solvers/ceres/sicp_problem.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <random>

#include "solvers/ceres/loss_registry.h"
#include "solvers/closed_form/umeyama.h"

namespace facefit {
namespace {

// The twins solve the same problem to machine precision: the cost agrees to ~1e-14 relative in
// practice; 1e-10 leaves room for Ceres' stopping rule. The pose sits at a quadratic minimum, so
// it is only determined to ~sqrt(cost precision): 1e-8 (the brief's figure) is that bound.
constexpr double kCostTolerance = 1e-10;
constexpr double kPoseTolerance = 1e-8;
// IRLS converges linearly, at a rate set by the outlier fraction; after 300 reweightings its pose
// is within ~1e-9 of the fixed point. 1e-7 keeps margin while still catching a wrong weight
// (which moves the pose by ~1e-2).
constexpr double kIrlsPoseTolerance = 1e-7;

struct PairSet {
  Points source, target, normals;
  Eigen::VectorXd weights;
  Sim3 truth;
};

Eigen::Matrix3d RandomRotation(std::mt19937* rng) {
  std::normal_distribution<double> normal;
  return Eigen::Quaterniond(normal(*rng), normal(*rng), normal(*rng), normal(*rng))
      .normalized()
      .toRotationMatrix();
}

// Noisy pairs of a random similarity with scale 10^[-3, 3]; a fifth of them gross outliers when
// `outliers`.
PairSet MakePairs(int n, std::mt19937* rng, bool outliers) {
  std::normal_distribution<double> normal;
  std::uniform_real_distribution<double> log10_scale(-3.0, 3.0), uniform(0.2, 2.0);
  PairSet pairs;
  pairs.truth.scale = std::pow(10.0, log10_scale(*rng));
  pairs.truth.rotation = RandomRotation(rng);
  pairs.truth.translation =
      Eigen::Vector3d(normal(*rng), normal(*rng), normal(*rng)) * 5.0 * pairs.truth.scale;
  pairs.source.resize(n, 3);
  pairs.normals.resize(n, 3);
  pairs.weights.resize(n);
  for (int i = 0; i < n; ++i) {
    pairs.source.row(i) << normal(*rng) + 4.0, normal(*rng), 0.5 * normal(*rng) - 3.0;
    pairs.normals.row(i) = Eigen::RowVector3d(normal(*rng), normal(*rng), normal(*rng)).normalized();
    pairs.weights(i) = uniform(*rng);
  }
  pairs.target = pairs.truth.Apply(pairs.source);
  for (int i = 0; i < n; ++i) {
    const double sigma = (outliers && i % 5 == 0) ? 3.0 : 0.05;
    pairs.target.row(i) +=
        Eigen::RowVector3d(normal(*rng), normal(*rng), normal(*rng)) * sigma * pairs.truth.scale;
  }
  return pairs;
}

// A start 10 degrees, 20 % in scale and a fifth of the cloud's size away from `pose`.
Sim3 Perturbed(const Sim3& pose) {
  Sim3 start = pose;
  start.rotation =
      Eigen::AngleAxisd(10.0 * M_PI / 180.0, Eigen::Vector3d(3, -1, 2).normalized()) *
      pose.rotation;
  start.scale *= 1.2;
  start.translation += Eigen::Vector3d(0.2, -0.1, 0.1) * pose.scale;
  return start;
}

SimilarityProblemOptions TightOptions(double unit) {
  SimilarityProblemOptions options;
  options.residual_unit = unit;
  options.max_num_iterations = 200;
  options.function_tolerance = 1e-16;
  options.gradient_tolerance = 1e-16;
  options.parameter_tolerance = 1e-16;
  return options;
}

void ExpectSamePose(const Sim3& expected, const Sim3& actual, double tolerance) {
  EXPECT_NEAR(actual.scale / expected.scale, 1.0, tolerance);
  EXPECT_LT((actual.rotation - expected.rotation).norm() / std::sqrt(2.0), tolerance);
  // Translation relative to the size of what it moves (scale times the cloud's offset ~ 5).
  EXPECT_LT((actual.translation - expected.translation).norm(),
            tolerance * expected.scale * (5.0 + expected.translation.norm() / expected.scale));
}

TEST(SolveSimilarityProblem, PointToPointTwinOfClosedForm) {
  std::mt19937 rng(31);
  for (int trial = 0; trial < 10; ++trial) {
    const PairSet pairs = MakePairs(200, &rng, /*outliers=*/false);
    Sim3 closed_form;
    ASSERT_TRUE(EstimateSimilarityPointToPoint(pairs.source, pairs.target, pairs.weights, {}, true,
                                               &closed_form));
    const SimilarityProblemResult ceres = SolveSimilarityProblem(
        pairs.source, pairs.target, Points(), pairs.weights, Perturbed(pairs.truth),
        TightOptions(pairs.truth.scale));
    ASSERT_TRUE(ceres.usable) << ceres.report;
    const double closed_form_cost =
        PointToPointCost(pairs.source, pairs.target, pairs.weights, closed_form);
    EXPECT_NEAR(ceres.final_cost / closed_form_cost, 1.0, kCostTolerance) << ceres.report;
    // The cost Ceres reports is the cost of the pose it returns.
    EXPECT_NEAR(PointToPointCost(pairs.source, pairs.target, pairs.weights,
                                 ceres.target_from_source) / ceres.final_cost,
                1.0, kCostTolerance);
    ExpectSamePose(closed_form, ceres.target_from_source, kPoseTolerance);
  }
}

TEST(SolveSimilarityProblem, PointToPlaneTwinOfGaussNewton) {
  std::mt19937 rng(32);
  for (int trial = 0; trial < 10; ++trial) {
    const PairSet pairs = MakePairs(200, &rng, /*outliers=*/false);
    Sim3 closed_form = Perturbed(pairs.truth);
    PointToPlaneSolveOptions gauss_newton;
    gauss_newton.max_steps = 200;
    gauss_newton.step_tolerance = 1e-14;
    ASSERT_TRUE(EstimateSimilarityPointToPlane(pairs.source, pairs.target, pairs.normals,
                                               pairs.weights, gauss_newton, &closed_form));
    SimilarityProblemOptions options = TightOptions(pairs.truth.scale);
    options.point_to_plane = true;
    const SimilarityProblemResult ceres =
        SolveSimilarityProblem(pairs.source, pairs.target, pairs.normals, pairs.weights,
                               Perturbed(pairs.truth), options);
    ASSERT_TRUE(ceres.usable) << ceres.report;
    const double closed_form_cost =
        PointToPlaneCost(pairs.source, pairs.target, pairs.normals, pairs.weights, closed_form);
    EXPECT_NEAR(ceres.final_cost / closed_form_cost, 1.0, kCostTolerance) << ceres.report;
    ExpectSamePose(closed_form, ceres.target_from_source, kPoseTolerance);
  }
}

// The stretched twin: pairs of a stretched similarity (stretches 0.85-1.2 of the scale along
// random axes) with noise; Ceres and the closed form's Gauss-Newton, unbounded, reach the same
// minimum (tolerances as above).
TEST(SolveStretchedSimilarityProblem, TwinOfGaussNewton) {
  std::mt19937 rng(37);
  std::uniform_real_distribution<double> factor(0.85, 1.2);
  for (int trial = 0; trial < 10; ++trial) {
    PairSet pairs = MakePairs(200, &rng, /*outliers=*/false);
    StretchedSimilarity truth = StretchedSimilarity::FromSim3(pairs.truth, RandomRotation(&rng));
    for (int k = 0; k < 3; ++k) truth.stretch(k) *= factor(rng);
    // MakePairs' noise on the stretched pose's targets (its offsets from the similarity's).
    pairs.target += truth.Apply(pairs.source) - pairs.truth.Apply(pairs.source);
    const StretchedSimilarity start =
        StretchedSimilarity::FromSim3(Perturbed(pairs.truth), truth.axes);
    StretchedSimilarity closed_form = start;
    StretchSolveOptions gauss_newton;
    gauss_newton.max_steps = 200;
    gauss_newton.step_tolerance = 1e-14;
    gauss_newton.max_stretch_ratio = 1e9;
    ASSERT_TRUE(EstimateStretchedSimilarityPointToPlane(pairs.source, pairs.target, pairs.normals,
                                                        pairs.weights, gauss_newton, &closed_form));
    const StretchedSimilarityProblemResult ceres =
        SolveStretchedSimilarityProblem(pairs.source, pairs.target, pairs.normals, pairs.weights,
                                        start, TightOptions(pairs.truth.scale));
    ASSERT_TRUE(ceres.usable);
    const double closed_form_cost = StretchedPointToPlaneCost(
        pairs.source, pairs.target, pairs.normals, pairs.weights, closed_form);
    EXPECT_NEAR(ceres.final_cost / closed_form_cost, 1.0, kCostTolerance);
    EXPECT_NEAR(StretchedPointToPlaneCost(pairs.source, pairs.target, pairs.normals, pairs.weights,
                                          ceres.target_from_source) /
                    ceres.final_cost,
                1.0, kCostTolerance);
    for (int k = 0; k < 3; ++k) {
      EXPECT_NEAR(ceres.target_from_source.stretch(k) / closed_form.stretch(k), 1.0,
                  kPoseTolerance);
    }
    EXPECT_LT((ceres.target_from_source.rotation - closed_form.rotation).norm() / std::sqrt(2.0),
              kPoseTolerance);
    EXPECT_LT((ceres.target_from_source.translation - closed_form.translation).norm(),
              kPoseTolerance * pairs.truth.scale *
                  (5.0 + closed_form.translation.norm() / pairs.truth.scale));
  }
}

TEST(SolveSimilarityProblem, BoundedScaleTwinOfClosedForm) {
  std::mt19937 rng(33);
  const PairSet pairs = MakePairs(200, &rng, /*outliers=*/false);
  ScaleBounds bounds;
  bounds.min_scale = 1.1 * pairs.truth.scale;  // Excludes the optimum: the bound is active.
  bounds.max_scale = 2.0 * pairs.truth.scale;
  Sim3 closed_form;
  ASSERT_TRUE(EstimateSimilarityPointToPoint(pairs.source, pairs.target, pairs.weights, bounds,
                                             true, &closed_form));
  SimilarityProblemOptions options = TightOptions(pairs.truth.scale);
  options.min_scale = bounds.min_scale;
  options.max_scale = bounds.max_scale;
  const SimilarityProblemResult ceres = SolveSimilarityProblem(
      pairs.source, pairs.target, Points(), pairs.weights, Perturbed(pairs.truth), options);
  ASSERT_TRUE(ceres.usable) << ceres.report;
  EXPECT_NEAR(ceres.target_from_source.scale / bounds.min_scale, 1.0, kPoseTolerance) << ceres.report;
  EXPECT_NEAR(ceres.final_cost /
                  PointToPointCost(pairs.source, pairs.target, pairs.weights, closed_form),
              1.0, kCostTolerance) << ceres.report;
  ExpectSamePose(closed_form, ceres.target_from_source, kPoseTolerance);
}

TEST(SolveSimilarityProblem, RobustLossesTwinOfReweightedClosedForm) {
  std::mt19937 rng(34);
  for (const std::string loss_name : {"huber", "cauchy", "soft_l1", "arctan"}) {
    const PairSet pairs = MakePairs(300, &rng, /*outliers=*/true);
    const double unit = pairs.truth.scale;
    constexpr double kLossScale = 0.2;  // In units of `unit`: 4 inlier sigmas.
    const auto loss = CreateLoss(loss_name, kLossScale);
    // IRLS: w_i = w0_i rho'(w0_i |r_i|^2 / u^2), then the weighted closed form, repeated.
    Sim3 irls = pairs.truth;
    for (int iteration = 0; iteration < 300; ++iteration) {
      const Points residual = irls.Apply(pairs.source) - pairs.target;
      Eigen::VectorXd weights = pairs.weights;
      for (int i = 0; i < weights.size(); ++i) {
        weights(i) *= LossWeight(loss.get(),
                                 pairs.weights(i) * residual.row(i).squaredNorm() / (unit * unit));
      }
      ASSERT_TRUE(EstimateSimilarityPointToPoint(pairs.source, pairs.target, weights, {}, true,
                                                 &irls));
    }
    SimilarityProblemOptions options = TightOptions(unit);
    options.loss = loss_name;
    options.loss_scale = kLossScale;
    const SimilarityProblemResult ceres = SolveSimilarityProblem(
        pairs.source, pairs.target, Points(), pairs.weights, pairs.truth, options);
    ASSERT_TRUE(ceres.usable) << ceres.report;
    SCOPED_TRACE(loss_name);
    ExpectSamePose(irls, ceres.target_from_source, kIrlsPoseTolerance);
    // The robust fit ignores the outliers: it is close to the truth, the plain fit is not.
    Sim3 plain;
    ASSERT_TRUE(EstimateSimilarityPointToPoint(pairs.source, pairs.target, pairs.weights, {}, true,
                                               &plain));
    EXPECT_LT(RotationAngleDeg(ceres.target_from_source.rotation, pairs.truth.rotation),
              RotationAngleDeg(plain.rotation, pairs.truth.rotation));
  }
}

TEST(SolveSimilarityProblem, InvariantToScalingBothPointSets) {
  std::mt19937 rng(35);
  const PairSet pairs = MakePairs(150, &rng, /*outliers=*/true);
  SimilarityProblemOptions options = TightOptions(pairs.truth.scale);
  options.loss = "cauchy";
  options.loss_scale = 0.2;
  const SimilarityProblemResult reference = SolveSimilarityProblem(
      pairs.source, pairs.target, Points(), pairs.weights, Perturbed(pairs.truth), options);
  ASSERT_TRUE(reference.usable);
  for (const double factor : {1e-3, 1e3}) {
    SimilarityProblemOptions scaled_options = options;
    scaled_options.residual_unit *= factor;
    Sim3 start = Perturbed(pairs.truth);
    start.translation *= factor;
    const SimilarityProblemResult scaled =
        SolveSimilarityProblem(pairs.source * factor, pairs.target * factor, Points(),
                               pairs.weights, start, scaled_options);
    ASSERT_TRUE(scaled.usable);
    Sim3 back = scaled.target_from_source;
    back.translation /= factor;
    ExpectSamePose(reference.target_from_source, back, kPoseTolerance);
    EXPECT_NEAR(scaled.final_cost / (reference.final_cost * factor * factor), 1.0, kCostTolerance);
  }
}

TEST(SolveSimilarityProblem, FixedScaleKeepsTheInitialScale) {
  std::mt19937 rng(36);
  const PairSet pairs = MakePairs(100, &rng, /*outliers=*/false);
  SimilarityProblemOptions options = TightOptions(pairs.truth.scale);
  options.estimate_scale = false;
  const Sim3 start = Perturbed(pairs.truth);
  const SimilarityProblemResult result = SolveSimilarityProblem(
      pairs.source, pairs.target, Points(), pairs.weights, start, options);
  ASSERT_TRUE(result.usable);
  EXPECT_DOUBLE_EQ(result.target_from_source.scale, start.scale);
  EXPECT_LT(result.final_cost, result.initial_cost);
}

}  // namespace
}  // namespace facefit
