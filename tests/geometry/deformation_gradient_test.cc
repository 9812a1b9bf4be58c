#include "facefit/geometry/deformation_gradient.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <random>

namespace facefit {
namespace {

// Frames are products of a few differences: 1e-12 relative is ~1e4 roundings of margin.
constexpr double kTolerance = 1e-12;

TEST(FourthVertex, StandsOnTheFirstCornerAtTheSquareRootOfTwiceTheArea) {
  const Eigen::Vector3d a(1, 2, 3), b(4, 2, 3), c(1, 4, 3);  // Area 3, normal +z.
  const Eigen::Vector3d q = FourthVertex(a, b, c);
  EXPECT_NEAR((q - a).norm(), std::sqrt(6.0), kTolerance);
  EXPECT_NEAR((q - a).normalized().z(), 1.0, kTolerance);
}

// Every column of the frame is a length (edges, and the fourth vertex's sqrt(2 area)), so the
// gradient from a triangle to a similarity of it is s R exactly, whatever the scale: the
// translation drops out and no column scales differently.
TEST(TriangleFrame, GradientToASimilarCopyIsScaleTimesRotation) {
  std::mt19937 rng(5);
  std::normal_distribution<double> normal;
  for (const double scale : {1e-3, 1.0, 1e3}) {
    Eigen::Vector3d p[3];
    for (auto& v : p) v = Eigen::Vector3d(normal(rng), normal(rng), normal(rng));
    const Eigen::Matrix3d rotation =
        Eigen::AngleAxisd(1.1, Eigen::Vector3d(normal(rng), normal(rng), normal(rng)).normalized())
            .toRotationMatrix();
    const Eigen::Vector3d shift(normal(rng), normal(rng), normal(rng));
    Eigen::Vector3d q[3];
    for (int k = 0; k < 3; ++k) q[k] = scale * rotation * p[k] + shift;
    const Eigen::Matrix3d gradient =
        TriangleFrame(q[0], q[1], q[2]) * TriangleFrame(p[0], p[1], p[2]).inverse();
    EXPECT_LT((gradient / scale - rotation).norm(), 1e-10) << "scale " << scale;
  }
}

// Scaling source and deformed triangle together leaves their gradient unchanged.
TEST(TriangleFrame, GradientIsInvariantToScalingBothTriangles) {
  const Eigen::Vector3d p[3] = {{0, 0, 0}, {2, 0.1, 0}, {0.3, 1, 0.2}};
  const Eigen::Vector3d q[3] = {{0, 0, 0.1}, {2.2, 0.1, 0}, {0.3, 1.4, 0.5}};
  const Eigen::Matrix3d gradient =
      TriangleFrame(q[0], q[1], q[2]) * TriangleFrame(p[0], p[1], p[2]).inverse();
  for (const double scale : {1e-3, 1e3}) {
    const Eigen::Matrix3d scaled = TriangleFrame(scale * q[0], scale * q[1], scale * q[2]) *
                                   TriangleFrame(scale * p[0], scale * p[1], scale * p[2]).inverse();
    EXPECT_LT((scaled - gradient).norm(), 1e-10 * gradient.norm()) << "scale " << scale;
  }
}

TEST(TriangleShapeQuality, EquilateralDegenerateAndScaleFree) {
  const Eigen::Vector3d a(0, 0, 0), b(1, 0, 0), c(0.5, std::sqrt(3.0) / 2, 0);
  EXPECT_NEAR(TriangleShapeQuality(a, b, c), std::sqrt(3.0) / 2, kTolerance);
  EXPECT_NEAR(TriangleShapeQuality(1e4 * a, 1e4 * b, 1e4 * c), std::sqrt(3.0) / 2, kTolerance);
  EXPECT_EQ(TriangleShapeQuality(a, b, 0.5 * b), 0.0);
  EXPECT_EQ(TriangleShapeQuality(a, a, a), 0.0);
}

}  // namespace
}  // namespace facefit
