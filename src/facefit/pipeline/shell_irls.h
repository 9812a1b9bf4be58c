#pragma once
// A robust loss on the shell fit's data term by iteratively reweighted least squares (IRLS), on
// the closed-form ShellSystem:
//
//   minimise  E(d) = shell(d) + kc sum_i w_i rho(|d_i - t_i|^2)
//
// Each step takes u_i = w_i rho'(|d_i - t_i|^2) at the current d (the loss registry's
// LossWeight) and solves the weighted least-squares problem with weights u (one factorisation,
// or a low-rank update when few weights moved). A fixed point satisfies grad E = 0, the same
// stationarity condition Ceres reaches on the same energy with the loss applied natively
// (solvers/ceres/shell_problem.h), which the twin tests check. With no loss (rho(s) = s) one
// step is the exact minimiser.
//
// It lives in the pipeline layer because the losses are Ceres objects and the closed-form
// solver library does not depend on Ceres.

#include <ceres/loss_function.h>

#include <Eigen/Core>

#include "facefit/mesh/mesh.h"
#include "solvers/closed_form/shell_system.h"

namespace facefit {

struct IrlsOutcome {
  int solves = 0;          // Weighted least-squares solves done.
  double last_change = 0;  // Largest |d_i| change of the last solve (caller's units).
  bool converged = false;  // last_change <= tolerance (always true without a loss).
};

// targets: #V by 3, t_i (rows of zero weight unread); weights: #V, >= 0; loss: null for least
// squares, else a loss whose scale is a distance in the caller's units (not owned).
// *displacements (#V by 3) holds the start on entry and the result on return. Stops after
// max_solves solves (>= 1) or when a solve changes no displacement by more than `tolerance`
// (caller's units, >= 0). `reuse` (may be null) lets a solve without a loss keep an older
// factor (ShellSystem::Precondition): the result is then the start improved by CG steps, not
// the exact minimiser. A loss always solves exactly (its reweighting stops on the change).
IrlsOutcome SolveShellIrls(ShellSystem* system, double ks, double kb, double kc,
                           const Points& targets, const Eigen::VectorXd& weights,
                           const ceres::LossFunction* loss, int max_solves, double tolerance,
                           Points* displacements, const FactorReuse* reuse = nullptr);

// kc sum_i w_i rho(|d_i - t_i|^2) (rho(s) = s when loss is null): the data term E minimises.
double RobustFitEnergy(const Points& displacements, const Points& targets,
                       const Eigen::VectorXd& weights, double kc, const ceres::LossFunction* loss);

}  // namespace facefit
