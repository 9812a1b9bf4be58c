#pragma once
// The thin-shell fit (method.md section 2) as a Ceres problem: one 3-vector parameter block per
// template vertex (its displacement d_i, caller's units), and residual blocks per term:
//
//   paper form        AddPaperShell: one ShellPdeCost per vertex (row i of A = -ks L + kb L^2)
//   variational form  AddStretch: one StretchCost per triangle (ks d'(-C)d, exactly)
//                     AddBend:    one BendCost per vertex     (kb d' C M^-1 C d)
//   both              AddFit:     one FitCost per vertex of positive weight (kc w_i |d_i - t_i|^2,
//                                 or kc w_i rho(|d_i - t_i|^2) with a robust loss)
//
// Energy() = sum of the terms' energies = 2 x Ceres' cost. With no robust loss the problem is
// linear least squares and its minimiser is ShellSystem's (solvers/closed_form/shell_system.h)
// for the same operators, coefficients and weights: the twin tests check it. The operators come
// in as plain matrices (the caller takes them from ShellSystem::operators()), so this file
// depends on no other solver.

#include <ceres/loss_function.h>
#include <ceres/problem.h>
#include <ceres/solver.h>

#include <Eigen/Core>
#include <Eigen/Sparse>
#include <memory>
#include <string>

#include "facefit/mesh/mesh.h"

namespace facefit {

struct CeresShellOptions {
  // Ceres' linear solver. Default SPARSE_NORMAL_CHOLESKY (SuiteSparse). CGNR and
  // ITERATIVE_SCHUR use `preconditioner`; DENSE_QR and DENSE_NORMAL_CHOLESKY only for templates of
  // at most kMaxDenseVertices vertices.
  ceres::LinearSolverType linear_solver = ceres::SPARSE_NORMAL_CHOLESKY;
  // Preconditioner of the iterative linear solvers. Default JACOBI.
  ceres::PreconditionerType preconditioner = ceres::JACOBI;
  // Trust-region strategy. Default LEVENBERG_MARQUARDT.
  ceres::TrustRegionStrategyType trust_region = ceres::LEVENBERG_MARQUARDT;
  // Threads for Jacobian evaluation and linear algebra, >= 1. Default 2 (this project's
  // reference machine has 2 cores).
  int num_threads = 2;
  // Most trust-region iterations per solve, >= 1. Default 100.
  int max_iterations = 100;
  // Ceres' tolerances (ceres/solver.h): stop when |delta cost| / cost < function_tolerance, or
  // max |projected gradient| < gradient_tolerance, or |delta d| / (|d| + parameter_tolerance) <
  // parameter_tolerance. Each > 0. Defaults 1e-12, 1e-12, 1e-12: the problem is linear or nearly
  // so, iterations are few, and the twin tests need the exact minimiser.
  double function_tolerance = 1e-12;
  double gradient_tolerance = 1e-12;
  double parameter_tolerance = 1e-12;
  // First trust-region radius, > 0. Default 1e16 (Ceres' largest): without a loss the problem is
  // linear, so the first step should be the undamped Gauss-Newton step (Ceres' 1e4 damps the
  // smooth, weakly constrained modes that matter most here and costs many iterations).
  double initial_trust_region_radius = 1e16;
  // Without a robust loss the problem is linear least squares, and with Levenberg-Marquardt and
  // a direct (factorising) linear solver that first step is its exact minimiser (up to the
  // 1/radius damping): stop there instead of paying a second factorisation only to confirm it.
  // Ceres then reports NO_CONVERGENCE with a usable solution. Dogleg (which regularises its
  // Gauss-Newton step) and the iterative solvers (inexact steps) always iterate. Default true.
  bool single_step_when_linear = true;
  // SPARSE_NORMAL_CHOLESKY only: let Ceres drop the exact zeros of every Jacobian block and
  // factorise the scalar pattern. A vertex's 3x3 blocks of the shell and fit residuals are
  // multiples of the identity, so x, y and z then form three independent systems instead of one
  // with 3x3 dense blocks: on the 9.4k-vertex ICT template one solve took 0.78 s instead of
  // 2.6 s, at half the memory, with the same final cost. Default true.
  bool dynamic_sparsity = true;
  // Print Ceres' per-iteration progress to stdout. Default false.
  bool progress_to_stdout = false;

  static constexpr int kMaxDenseVertices = 2000;

  // Throws InputError naming the field when a value is out of range.
  void Check() const;
};

// Flag names: the lower-case Ceres enum names ("sparse_normal_cholesky", "cgnr",
// "iterative_schur", "dense_qr", ...; "levenberg_marquardt", "dogleg"; "jacobi",
// "schur_jacobi", ...). Throw InputError naming `where` and the valid names.
ceres::LinearSolverType ParseCeresLinearSolver(const std::string& name, const std::string& where);
ceres::TrustRegionStrategyType ParseCeresTrustRegion(const std::string& name,
                                                     const std::string& where);
ceres::PreconditionerType ParseCeresPreconditioner(const std::string& name,
                                                   const std::string& where);
std::string CeresName(ceres::LinearSolverType type);
std::string CeresName(ceres::TrustRegionStrategyType type);
std::string CeresName(ceres::PreconditionerType type);

class ShellProblem {
 public:
  // displacements: #V by 3, the parameter blocks (row i = d_i) and their starting values; the
  // caller keeps it alive and unmoved while the problem exists; Solve() writes the result there.
  explicit ShellProblem(Points* displacements);
  ~ShellProblem();
  ShellProblem(const ShellProblem&) = delete;
  ShellProblem& operator=(const ShellProblem&) = delete;

  // shell_operator: #V by #V, A = -ks L + kb L^2 (ShellSystem::PaperOperator). One residual per
  // row over its non-zeros.
  void AddPaperShell(const Eigen::SparseMatrix<double, Eigen::RowMajor>& shell_operator);
  // rest_positions: #V by 3 (any unit), triangles: #F by 3; one residual per triangle of
  // positive area (a degenerate triangle has no gradient; CotangentMatrix clamps it instead).
  void AddStretch(const Points& rest_positions, const Triangles& triangles, double ks);
  // cotangent: #V by #V C; mass: #V lumped mass M_ii > 0 (normalised units, as ShellOperators).
  void AddBend(const Eigen::SparseMatrix<double>& cotangent, const Eigen::VectorXd& mass,
               double kb);
  // targets: #V by 3, t_i = c_i - p_i (rows of zero weight are not read); weights: #V, >= 0;
  // kc > 0. loss: null for least squares, else a loss whose scale is a distance (caller's units);
  // not owned, must outlive the problem.
  void AddFit(const Points& targets, const Eigen::VectorXd& weights, double kc,
              const ceres::LossFunction* loss);

  // Runs Ceres from the current displacements; they hold the solution afterwards.
  ceres::Solver::Summary Solve(const CeresShellOptions& options);
  // Sum of the terms' energies at the current displacements (= 2 x Ceres' cost).
  double Energy();

  ceres::Problem& problem() { return *problem_; }

 private:
  Points* displacements_;
  std::unique_ptr<ceres::Problem> problem_;
  bool has_robust_loss_ = false;
};

}  // namespace facefit
