#include "facefit/pipeline/anderson.h"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <random>

namespace facefit {
namespace {

// x <- A x + b with A symmetric, eigenvalues in [0, 0.99]: plain iteration converges like
// 0.99^k; Anderson acceleration, a Krylov-like method on a linear map, far faster.
TEST(AndersonAccelerator, AcceleratesALinearContraction) {
  constexpr int kSize = 60;
  std::mt19937 rng(3);
  std::normal_distribution<double> normal;
  Eigen::MatrixXd q = Eigen::MatrixXd::NullaryExpr(kSize, kSize, [&] { return normal(rng); });
  q = Eigen::HouseholderQR<Eigen::MatrixXd>(q).householderQ();
  const Eigen::VectorXd eigenvalues = Eigen::VectorXd::LinSpaced(kSize, 0.0, 0.99);
  const Eigen::MatrixXd a = q * eigenvalues.asDiagonal() * q.transpose();
  const Eigen::VectorXd b = Eigen::VectorXd::NullaryExpr(kSize, [&] { return normal(rng); });
  const Eigen::VectorXd fixed_point =
      (Eigen::MatrixXd::Identity(kSize, kSize) - a).partialPivLu().solve(b);

  Eigen::VectorXd plain = Eigen::VectorXd::Zero(kSize), accelerated = plain;
  AndersonAccelerator anderson(10);
  for (int k = 0; k < 40; ++k) {
    plain = a * plain + b;
    accelerated = anderson.Next(accelerated, a * accelerated + b);
  }
  const double plain_error = (plain - fixed_point).norm() / fixed_point.norm();
  const double accelerated_error = (accelerated - fixed_point).norm() / fixed_point.norm();
  EXPECT_GT(plain_error, 0.1);  // 0.99^40 = 0.67 on the slowest mode.
  // A windowed (depth 10) secant method over 60 evenly spread eigenvalues: we measured 2.3e-4;
  // 1e-3 asks for two and a half orders of magnitude over the plain iteration.
  EXPECT_LT(accelerated_error, 1e-3);
}

TEST(AndersonAccelerator, ResetForgetsTheHistory) {
  AndersonAccelerator anderson(3);
  const Eigen::VectorXd x = Eigen::VectorXd::Ones(4), image = 2.0 * x;
  EXPECT_EQ(anderson.Next(x, image), image);  // No history: the plain image.
  EXPECT_EQ(anderson.history(), 0);
  anderson.Next(image, 1.5 * image);
  EXPECT_EQ(anderson.history(), 1);
  anderson.Reset();
  EXPECT_EQ(anderson.history(), 0);
  EXPECT_EQ(anderson.Next(x, image), image);
}

}  // namespace
}  // namespace facefit
