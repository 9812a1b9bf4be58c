#include "facefit/pipeline/shell_irls.h"

#include <glog/logging.h>

#include "solvers/ceres/loss_registry.h"

namespace facefit {

IrlsOutcome SolveShellIrls(ShellSystem* system, double ks, double kb, double kc,
                           const Points& targets, const Eigen::VectorXd& weights,
                           const ceres::LossFunction* loss, int max_solves, double tolerance,
                           Points* displacements, const FactorReuse* reuse) {
  CHECK(system != nullptr && displacements != nullptr);
  CHECK_GE(max_solves, 1);
  const int n = static_cast<int>(weights.size());
  CHECK_EQ(targets.rows(), n);
  CHECK_EQ(displacements->rows(), n);
  const Eigen::MatrixXd target_matrix = targets;
  Eigen::VectorXd solve_weights = weights;
  IrlsOutcome outcome;
  for (int k = 0; k < (loss == nullptr ? 1 : max_solves); ++k) {
    if (loss != nullptr) {
      for (int i = 0; i < n; ++i) {
        if (weights[i] > 0.0) {
          solve_weights[i] =
              weights[i] * LossWeight(loss, (displacements->row(i) - targets.row(i)).squaredNorm());
        }
      }
    }
    if (loss == nullptr && reuse != nullptr) {
      system->Precondition(ks, kb, kc, solve_weights, *reuse);
    } else {
      system->Factorize(ks, kb, kc, solve_weights);
    }
    const Eigen::MatrixXd guess = *displacements;
    const Points next = system->Solve(target_matrix, &guess);
    outcome.last_change = (next - *displacements).rowwise().norm().maxCoeff();
    *displacements = next;
    ++outcome.solves;
    if (outcome.last_change <= tolerance) break;
  }
  outcome.converged = loss == nullptr || outcome.last_change <= tolerance;
  return outcome;
}

double RobustFitEnergy(const Points& displacements, const Points& targets,
                       const Eigen::VectorXd& weights, double kc, const ceres::LossFunction* loss) {
  double energy = 0.0;
  for (int i = 0; i < weights.size(); ++i) {
    if (!(weights[i] > 0.0)) continue;
    const double s = (displacements.row(i) - targets.row(i)).squaredNorm();
    double rho[3] = {s, 1.0, 0.0};
    if (loss != nullptr) loss->Evaluate(s, rho);
    energy += kc * weights[i] * rho[0];
  }
  return energy;
}

}  // namespace facefit
