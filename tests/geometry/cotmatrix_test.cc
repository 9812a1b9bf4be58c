#include "facefit/geometry/cotmatrix.h"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <Eigen/Geometry>
#include <Eigen/SparseCholesky>
#include <cmath>
#include <random>

#include "facefit/mesh/normals.h"
#include "support/test_data.h"

namespace facefit {
namespace {

// Relative to the largest entry of C (cotangents of O(1) angles): a handful of roundings.
constexpr double kTolerance = 1e-12;

// A flat grid in z = 0 whose interior vertices are moved in-plane by up to `jitter` cells, so
// the triangles are irregular (some obtuse) but the mesh stays valid and flat.
Mesh PerturbedGrid(int n, double jitter, unsigned seed) {
  Mesh grid = testing::MakeGrid(n, n, n, n);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> offset(-jitter, jitter);
  for (int j = 1; j < n; ++j) {
    for (int i = 1; i < n; ++i) {
      grid.positions(j * (n + 1) + i, 0) += offset(rng);
      grid.positions(j * (n + 1) + i, 1) += offset(rng);
    }
  }
  return grid;
}

double MaxAbs(const Eigen::SparseMatrix<double>& m) {
  return Eigen::MatrixXd(m).cwiseAbs().maxCoeff();
}

// -x' C x computed independently: sum over triangles of area * |grad x|^2 of the linear
// interpolant, with the gradient from the triangle's own 2D frame.
double DirichletEnergy(const Points& positions, const Triangles& triangles, const Eigen::VectorXd& x) {
  double energy = 0.0;
  for (int f = 0; f < triangles.rows(); ++f) {
    const Eigen::Vector3d p0 = positions.row(triangles(f, 0)), p1 = positions.row(triangles(f, 1)),
                          p2 = positions.row(triangles(f, 2));
    const Eigen::Vector3d u = (p1 - p0).normalized();
    const Eigen::Vector3d v = (p1 - p0).cross(p2 - p0).cross(u).normalized();
    Eigen::Matrix2d edges;
    edges << (p1 - p0).dot(u), (p1 - p0).dot(v), (p2 - p0).dot(u), (p2 - p0).dot(v);
    const Eigen::Vector2d delta(x(triangles(f, 1)) - x(triangles(f, 0)),
                                x(triangles(f, 2)) - x(triangles(f, 0)));
    const Eigen::Vector2d gradient = edges.fullPivLu().solve(delta);
    energy += 0.5 * std::abs(edges.determinant()) * gradient.squaredNorm();
  }
  return energy;
}

TEST(CotangentMatrix, RightIsoscelesTriangleValues) {
  Points positions(3, 3);
  positions << 0, 0, 0, 1, 0, 0, 0, 1, 0;  // Right angle at 0, 45 degrees at 1 and 2.
  Triangles triangles(1, 3);
  triangles << 0, 1, 2;
  const Eigen::MatrixXd c = Eigen::MatrixXd(CotangentMatrix(positions, triangles));
  Eigen::Matrix3d expected;
  expected << -1.0, 0.5, 0.5,  // Legs: cot 45 / 2.
      0.5, -0.5, 0.0,          // Hypotenuse (1, 2): cot 90 / 2 = 0.
      0.5, 0.0, -0.5;
  EXPECT_LT((c - expected).cwiseAbs().maxCoeff(), kTolerance);
}

TEST(CotangentMatrix, NullSpaceSymmetryAndNegativeSemiDefinite) {
  for (const Mesh& mesh : {PerturbedGrid(8, 0.35, 1), testing::MakeSphere(10, 14, 1.0)}) {
    const Eigen::SparseMatrix<double> c = CotangentMatrix(mesh.positions, mesh.triangles);
    const double scale = MaxAbs(c);
    EXPECT_LT((c * Eigen::VectorXd::Ones(c.cols())).cwiseAbs().maxCoeff(), kTolerance * scale);
    EXPECT_LT(MaxAbs(Eigen::SparseMatrix<double>(c - Eigen::SparseMatrix<double>(c.transpose()))),
              kTolerance * scale);

    std::mt19937 rng(7);
    std::normal_distribution<double> normal;
    for (int trial = 0; trial < 20; ++trial) {
      Eigen::VectorXd x(c.cols());
      for (int i = 0; i < x.size(); ++i) x(i) = normal(rng);
      const double quadratic = x.dot(c * x);
      EXPECT_LE(quadratic, 0.0);
      EXPECT_NEAR(-quadratic, DirichletEnergy(mesh.positions, mesh.triangles, x),
                  1e-10 * std::abs(quadratic));
    }

    // Connected mesh: exactly one zero eigenvalue (the constants), the rest negative.
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eigen{Eigen::MatrixXd(c)};
    const Eigen::VectorXd values = eigen.eigenvalues();  // Ascending.
    EXPECT_LE(values(values.size() - 1), kTolerance * scale);
    EXPECT_GE(values(values.size() - 1), -kTolerance * scale);
    EXPECT_LT(values(values.size() - 2), -1e-3 * scale);

    Eigen::SparseMatrix<double> identity(c.rows(), c.cols());
    identity.setIdentity();
    const Eigen::SparseMatrix<double> shifted = -c + 1e-8 * scale * identity;
    Eigen::SimplicialLLT<Eigen::SparseMatrix<double>> cholesky(shifted);
    EXPECT_EQ(cholesky.info(), Eigen::Success);
  }
}

TEST(CotangentMatrix, ObtuseTrianglesGiveNegativeWeightsButStayNegativeSemiDefinite) {
  const Mesh mesh = PerturbedGrid(8, 0.45, 3);
  const Eigen::SparseMatrix<double> c = CotangentMatrix(mesh.positions, mesh.triangles);
  bool has_negative_weight = false;
  for (int k = 0; k < c.outerSize(); ++k) {
    for (Eigen::SparseMatrix<double>::InnerIterator it(c, k); it; ++it) {
      if (it.row() != it.col() && it.value() < 0.0) has_negative_weight = true;
    }
  }
  EXPECT_TRUE(has_negative_weight) << "the test mesh should have edges with obtuse opposite angles";
  const Eigen::VectorXd values = Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(Eigen::MatrixXd(c)).eigenvalues();
  EXPECT_LE(values.maxCoeff(), kTolerance * MaxAbs(c));
}

TEST(CotangentMatrix, ZeroOnLinearFunctionsAtInteriorVerticesOfTiltedIrregularPlane) {
  const int n = 9;
  Mesh mesh = PerturbedGrid(n, 0.35, 11);
  // Put the plane in general position in 3D.
  const Eigen::Matrix3d rotation =
      Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  const Points positions = (mesh.positions * rotation.transpose()).rowwise() +
                           Eigen::RowVector3d(5, -2, 1);
  const Eigen::SparseMatrix<double> c = CotangentMatrix(positions, mesh.triangles);
  const Eigen::Vector3d a(0.3, -1.2, 0.8);
  const Eigen::VectorXd linear = (positions * a).array() + 2.5;
  const Eigen::VectorXd result = c * linear;
  const double scale = MaxAbs(c) * linear.cwiseAbs().maxCoeff();
  for (int j = 1; j < n; ++j) {
    for (int i = 1; i < n; ++i) {
      EXPECT_NEAR(result(j * (n + 1) + i), 0.0, 1e-11 * scale);
    }
  }
  // Boundary vertices see the outward flux: not zero in general.
  EXPECT_GT(result.cwiseAbs().maxCoeff(), 1e-3 * scale);
}

TEST(CotangentMatrix, UnchangedWhenTheMeshIsScaled) {
  const Mesh mesh = testing::MakeSphere(8, 11, 1.3);
  const Eigen::MatrixXd c = Eigen::MatrixXd(CotangentMatrix(mesh.positions, mesh.triangles));
  for (double s : {1e-3, 1e3}) {
    const Points scaled = s * mesh.positions;
    const Eigen::MatrixXd cs = Eigen::MatrixXd(CotangentMatrix(scaled, mesh.triangles));
    EXPECT_LT((cs - c).cwiseAbs().maxCoeff(), 1e-10 * c.cwiseAbs().maxCoeff()) << "s = " << s;
  }
}

TEST(CotangentMatrix, DegenerateTrianglesGiveFiniteNegativeSemiDefiniteValues) {
  Points positions(6, 3);
  positions << 0, 0, 0, 1, 0, 0, 0.5, 0, 0,  // Collinear.
      0.5, 1e-12, 0,                        // Almost collinear with 0 and 1.
      3, 3, 3, 3, 3, 3;                      // Coincident.
  Triangles triangles(4, 3);
  triangles << 0, 1, 2,  // Zero area, angle 180 at 2.
      0, 3, 1,           // Sliver.
      4, 5, 0,           // Two coincident corners.
      4, 4, 5;           // Collapsed to a point.
  const Eigen::SparseMatrix<double> c = CotangentMatrix(positions, triangles);
  const Eigen::MatrixXd dense(c);
  EXPECT_TRUE(dense.allFinite());
  EXPECT_LT((dense * Eigen::VectorXd::Ones(6)).cwiseAbs().maxCoeff(), kTolerance * dense.cwiseAbs().maxCoeff());
  EXPECT_LT((dense - dense.transpose()).cwiseAbs().maxCoeff(), kTolerance * dense.cwiseAbs().maxCoeff());
  EXPECT_LE(Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(dense).eigenvalues().maxCoeff(),
            kTolerance * dense.cwiseAbs().maxCoeff());
}

}  // namespace
}  // namespace facefit
