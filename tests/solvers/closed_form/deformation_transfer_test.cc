#include "solvers/closed_form/deformation_transfer.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include "tests/solvers/transfer_cases.h"
#include "tests/support/expect_input_error.h"

namespace facefit {
namespace {

using testing::Diagonal;
using testing::OpenJaw;
using testing::OtherFace;
using testing::SomeFrame;
using testing::TransferSurface;

// Exact cases reach E = 0; what is left is the factorisation's round-off on a well-conditioned
// 200-vertex system (~1e-14 of the size seen). 1e-10 of the diagonal leaves four digits of margin
// while any modelling error (a wrong gauge, a transposed gradient) shows at 1e-3 or more.
constexpr double kExact = 1e-10;

double MaxError(const Points& a, const Points& b) { return (a - b).rowwise().norm().maxCoeff(); }

TEST(DeformationTransfer, OntoTheSourceItselfEveryExpressionComesBackExactly) {
  const Mesh neutral = TransferSurface(/*second_component=*/true);
  const Points expression = OpenJaw(neutral.positions);
  const DeformationTransfer transfer(neutral, neutral);
  EXPECT_EQ(transfer.terms().num_components, 2);
  EXPECT_LT(MaxError(transfer.Transfer(expression), expression), kExact * Diagonal(expression));
}

// The same on a similarity of the source, at the scales of a cm template against an m or um
// target: the transfer is the similarity of the expression.
TEST(DeformationTransfer, OntoASimilarityOfTheSourceAtAnyScaleItIsThatSimilarity) {
  const Mesh neutral = TransferSurface(true);
  const Points expression = OpenJaw(neutral.positions);
  for (const double scale : {1e-3, 1.0, 1e3}) {
    const Sim3 frame = SomeFrame(scale);
    Mesh target = neutral;
    target.positions = frame.Apply(neutral.positions);
    const DeformationTransfer transfer(neutral, target);
    const Points expected = frame.Apply(expression);
    EXPECT_LT(MaxError(transfer.Transfer(expression), expected), kExact * Diagonal(expected))
        << "scale " << scale;
  }
}

TEST(DeformationTransfer, TheNeutralAsExpressionLeavesAnyTargetAsItIs) {
  const Mesh neutral = TransferSurface(true);
  const Mesh target = OtherFace(neutral, SomeFrame(10.0));
  const DeformationTransfer transfer(neutral, target);
  EXPECT_LT(MaxError(transfer.Transfer(neutral.positions), target.positions),
            kExact * Diagonal(target.positions));
}

// A rigid motion of the whole source is every triangle's gradient Q: the target turns by Q (in
// its own frame) about its centroid, and the centroid moves as the source's did, scaled.
TEST(DeformationTransfer, ARigidMotionOfTheSourceMovesTheTargetRigidly) {
  const Mesh neutral = TransferSurface(false);
  const Sim3 frame = SomeFrame(0.01);
  const Mesh target = OtherFace(neutral, frame);
  const Eigen::Matrix3d q = Eigen::AngleAxisd(0.3, Eigen::Vector3d(1, 1, 0).normalized()).toRotationMatrix();
  const Eigen::RowVector3d shift(5.0, -3.0, 8.0);
  const Points moved = (neutral.positions * q.transpose()).rowwise() + shift;
  const DeformationTransfer transfer(neutral, target);
  const Sim3& fitted = transfer.terms().target_from_source;
  const Eigen::Matrix3d turn = fitted.rotation * q * fitted.rotation.transpose();
  // Centroids over the component (the vertices inside the opening belong to none).
  Eigen::RowVector3d centroid = Eigen::RowVector3d::Zero(), source_motion = Eigen::RowVector3d::Zero();
  int count = 0;
  for (int i = 0; i < target.num_vertices(); ++i) {
    if (transfer.terms().component(i) < 0) continue;
    centroid += target.positions.row(i);
    source_motion += moved.row(i) - neutral.positions.row(i);
    ++count;
  }
  centroid /= count;
  source_motion /= count;
  Points expected = target.positions;
  for (int i = 0; i < expected.rows(); ++i) {
    // Untouched vertices (inside the opening) take the source's displacement instead.
    if (transfer.terms().component(i) < 0) {
      expected.row(i) += fitted.scale * (moved.row(i) - neutral.positions.row(i)) *
                         fitted.rotation.transpose();
      continue;
    }
    expected.row(i) = centroid + fitted.scale * source_motion * fitted.rotation.transpose() +
                      (target.positions.row(i) - centroid) * turn.transpose();
  }
  EXPECT_LT(MaxError(transfer.Transfer(moved), expected), kExact * Diagonal(expected));
}

// Each component keeps its own gauge: the slid patch arrives slid by the scaled, turned 4.5 mm,
// and the face's centroid moves as the source face's did, so nothing drifts.
TEST(DeformationTransfer, EveryComponentMovesAsItsSourceDid) {
  const Mesh neutral = TransferSurface(true);
  const Points expression = OpenJaw(neutral.positions);
  const Sim3 frame = SomeFrame(1e-3);
  const Mesh target = OtherFace(neutral, frame);
  const DeformationTransfer transfer(neutral, target);
  const TransferTerms& terms = transfer.terms();
  ASSERT_EQ(terms.num_components, 2);
  const Points result = transfer.Transfer(expression);
  const Eigen::Matrix3d linear = terms.target_from_source.scale * terms.target_from_source.rotation;
  for (int c = 0; c < 2; ++c) {
    Eigen::RowVector3d moved = Eigen::RowVector3d::Zero(), source = Eigen::RowVector3d::Zero();
    int count = 0;
    for (int i = 0; i < terms.num_vertices; ++i) {
      if (terms.component(i) != c) continue;
      moved += result.row(i) - target.positions.row(i);
      source += expression.row(i) - neutral.positions.row(i);
      ++count;
    }
    EXPECT_LT((moved / count - (source / count) * linear.transpose()).norm(),
              kExact * Diagonal(target.positions))
        << "component " << c;
  }
  // The patch only slid in the source, so it slides rigidly onto the target too.
  for (int i = 0; i < terms.num_vertices; ++i) {
    if (neutral.positions(i, 0) < 160.0) continue;
    const Eigen::RowVector3d slide = Eigen::RowVector3d(0.0, 4.0, 2.0) * linear.transpose();
    EXPECT_LT((result.row(i) - target.positions.row(i) - slide).norm(),
              kExact * Diagonal(target.positions));
  }
}

// A sliver (three collinear corners) has no frame: it is left out, its private vertices take
// the source's displacement, and the rest is the transfer without it.
TEST(DeformationTransfer, SliversAreLeftOutAndTheRestIsUnchanged) {
  const Mesh neutral = TransferSurface(false);
  const Points expression = OpenJaw(neutral.positions);
  const Mesh target = OtherFace(neutral, SomeFrame(1.0));
  const Points without = DeformationTransfer(neutral, target).Transfer(expression);

  auto with_sliver = [](const Mesh& mesh, const Points& expression_positions, Points* expression_out) {
    Mesh out = mesh;
    const int n = mesh.num_vertices();
    out.positions.conservativeResize(n + 2, 3);
    out.positions.row(n) = mesh.positions.row(0) + Eigen::RowVector3d(-10, 0, 0);
    out.positions.row(n + 1) = mesh.positions.row(0) + Eigen::RowVector3d(-20, 0, 0);
    out.triangles.conservativeResize(mesh.num_triangles() + 1, 3);
    out.triangles.row(mesh.num_triangles()) = Eigen::RowVector3i(0, n, n + 1);
    if (expression_out != nullptr) {
      *expression_out = expression_positions;
      expression_out->conservativeResize(n + 2, 3);
      expression_out->row(n) = expression_positions.row(0) + Eigen::RowVector3d(-10, 1, 0);
      expression_out->row(n + 1) = expression_positions.row(0) + Eigen::RowVector3d(-20, 2, 0);
    }
    return out;
  };
  Points sliver_expression;
  const Mesh sliver_neutral = with_sliver(neutral, expression, &sliver_expression);
  const Mesh sliver_target = with_sliver(target, target.positions, nullptr);
  const DeformationTransfer transfer(sliver_neutral, sliver_target);
  EXPECT_EQ(transfer.terms().kept.size(), static_cast<size_t>(neutral.num_triangles()));
  const Points result = transfer.Transfer(sliver_expression);
  ASSERT_TRUE(result.allFinite());
  const int n = neutral.num_vertices();
  EXPECT_LT(MaxError(result.topRows(n), without), kExact * Diagonal(without));
  const Sim3& sim = transfer.terms().target_from_source;
  const Eigen::RowVector3d displacement =
      sim.scale * (sliver_expression.row(n) - sliver_neutral.positions.row(n)) * sim.rotation.transpose();
  EXPECT_LT((result.row(n) - sliver_target.positions.row(n) - displacement).norm(),
            kExact * Diagonal(without));
}

TEST(DeformationTransfer, AreaWeightsAndUniformWeightsAgreeWhereTheTransferIsExact) {
  const Mesh neutral = TransferSurface(true);
  const Points expression = OpenJaw(neutral.positions);
  DeformationTransferOptions uniform;
  uniform.area_weighted = false;
  EXPECT_LT(MaxError(DeformationTransfer(neutral, neutral, uniform).Transfer(expression), expression),
            kExact * Diagonal(expression));
  // On another face the two energies differ, and so do their minimisers.
  const Mesh target = OtherFace(neutral, SomeFrame(1.0));
  EXPECT_GT(MaxError(DeformationTransfer(neutral, target, uniform).Transfer(expression),
                     DeformationTransfer(neutral, target).Transfer(expression)),
            1e-6 * Diagonal(target.positions));
}

TEST(DeformationTransferOptions, CheckNamesTheField) {
  DeformationTransferOptions options;
  options.min_triangle_quality = 0.6;
  EXPECT_INPUT_ERROR(options.Check(), "min_triangle_quality");
}

TEST(MakeTransferTerms, ATargetWithoutAreaIsRefused) {
  Mesh flat = TransferSurface(false);
  flat.positions.col(1).setZero();
  flat.positions.col(2).setZero();  // Every vertex on the x axis.
  EXPECT_INPUT_ERROR(MakeTransferTerms(TransferSurface(false), flat, DeformationTransferOptions()),
                     "target");
}

}  // namespace
}  // namespace facefit
