// The closed-form deformation transfer against its Ceres twin: the same energy as residuals,
// minimised by Levenberg-Marquardt.
#include <gtest/gtest.h>

#include "solvers/ceres/transfer_problem.h"
#include "solvers/closed_form/deformation_transfer.h"
#include "tests/solvers/transfer_cases.h"

namespace facefit {
namespace {

// Both solve one linear least-squares problem in double (the twin by a Gauss-Newton step from a
// wide-open trust region, the closed form by Cholesky on the reduced system): their minimisers
// differ by solver round-off, ~1e-13 relative seen. 1e-8 leaves margin; a twin that stopped
// early or a different energy misses by 1e-3 or more.
constexpr double kTwinTolerance = 1e-8;

TEST(TransferTwin, CeresReachesTheClosedFormsEnergyAndVertices) {
  const Mesh neutral = testing::TransferSurface(/*second_component=*/true);
  const Points expression = testing::OpenJaw(neutral.positions);
  const Mesh target = testing::OtherFace(neutral, testing::SomeFrame(10.0));
  const DeformationTransfer closed(neutral, target);
  Points closed_fourth;
  const Points closed_vertices = closed.Transfer(expression, &closed_fourth);

  const TransferTerms& terms = closed.terms();
  CeresTransferInput input;
  input.triangles = terms.triangles;
  input.kept = terms.kept;
  input.operators = terms.operators;
  input.weights = terms.weights;
  input.gradients = TargetGradients(terms, neutral.positions, expression);
  input.anchors = terms.anchors;
  input.start = target.positions;
  Points ceres_vertices, ceres_fourth;
  const ceres::Solver::Summary summary = SolveTransferCeres(input, &ceres_vertices, &ceres_fourth);
  ASSERT_TRUE(summary.IsSolutionUsable()) << summary.BriefReport();
  const double ceres_energy = TransferEnergy(terms, input.gradients, ceres_vertices, ceres_fourth);
  PlaceComponents(terms, target.positions, neutral.positions, expression, &ceres_vertices);

  const double closed_energy = TransferEnergy(terms, input.gradients, closed_vertices, closed_fourth);
  EXPECT_GT(closed_energy, 0.0);  // Another face: the gradients cannot all be met.
  // Ceres' cost is half the sum of squares. The gauge translates whole components, which leaves
  // E unchanged, so the energies compare before it and the vertices after it.
  EXPECT_NEAR(2.0 * summary.final_cost, closed_energy, kTwinTolerance * closed_energy);
  EXPECT_NEAR(ceres_energy, closed_energy, kTwinTolerance * closed_energy);
  EXPECT_LT((ceres_vertices - closed_vertices).rowwise().norm().maxCoeff(),
            kTwinTolerance * testing::Diagonal(target.positions));
  // The starting point is the neutral target, far from the minimiser.
  EXPECT_GT(2.0 * summary.initial_cost, 10.0 * closed_energy);
}

}  // namespace
}  // namespace facefit
