#include "solvers/ceres/shell_problem.h"

#include <ceres/types.h>
#include <glog/logging.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <vector>

#include "facefit/util/errors.h"
#include "facefit/util/parallel.h"
#include "solvers/ceres/bend_cost.h"
#include "solvers/ceres/fit_cost.h"
#include "solvers/ceres/shell_pde_cost.h"
#include "solvers/ceres/stretch_cost.h"

namespace facefit {
namespace {

std::string Upper(std::string text) {
  for (char& c : text) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  return text;
}
std::string Lower(std::string text) {
  for (char& c : text) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return text;
}

bool IsPositiveFinite(double value) { return value > 0.0 && std::isfinite(value); }

}  // namespace

ceres::LinearSolverType ParseCeresLinearSolver(const std::string& name, const std::string& where) {
  ceres::LinearSolverType type;
  if (ceres::StringToLinearSolverType(Upper(name), &type)) return type;
  ThrowExpected(where,
                "one of sparse_normal_cholesky|cgnr|iterative_schur|sparse_schur|dense_qr|"
                "dense_normal_cholesky|dense_schur",
                "'" + name + "'");
}

ceres::TrustRegionStrategyType ParseCeresTrustRegion(const std::string& name,
                                                     const std::string& where) {
  ceres::TrustRegionStrategyType type;
  if (ceres::StringToTrustRegionStrategyType(Upper(name), &type)) return type;
  ThrowExpected(where, "one of levenberg_marquardt|dogleg", "'" + name + "'");
}

ceres::PreconditionerType ParseCeresPreconditioner(const std::string& name,
                                                   const std::string& where) {
  ceres::PreconditionerType type;
  if (ceres::StringToPreconditionerType(Upper(name), &type)) return type;
  ThrowExpected(where, "one of identity|jacobi|schur_jacobi|cluster_jacobi|cluster_tridiagonal",
                "'" + name + "'");
}

std::string CeresName(ceres::LinearSolverType type) {
  return Lower(ceres::LinearSolverTypeToString(type));
}
std::string CeresName(ceres::TrustRegionStrategyType type) {
  return Lower(ceres::TrustRegionStrategyTypeToString(type));
}
std::string CeresName(ceres::PreconditionerType type) {
  return Lower(ceres::PreconditionerTypeToString(type));
}

void CeresShellOptions::Check() const {
  if (num_threads < 1) {
    ThrowExpected("CeresShellOptions::num_threads", "an integer >= 1", std::to_string(num_threads));
  }
  if (max_iterations < 1) {
    ThrowExpected("CeresShellOptions::max_iterations", "an integer >= 1",
                  std::to_string(max_iterations));
  }
  const std::pair<const char*, double> positive[] = {
      {"function_tolerance", function_tolerance},
      {"gradient_tolerance", gradient_tolerance},
      {"parameter_tolerance", parameter_tolerance},
      {"initial_trust_region_radius", initial_trust_region_radius}};
  for (const auto& [name, value] : positive) {
    if (!IsPositiveFinite(value)) {
      ThrowExpected(std::string("CeresShellOptions::") + name, "a positive finite number",
                    std::to_string(value));
    }
  }
}

ShellProblem::ShellProblem(Points* displacements) : displacements_(displacements) {
  CHECK(displacements_ != nullptr);
  ceres::Problem::Options problem_options;
  // ScaledLoss wrappers are created here, one per residual; the user's loss is not owned.
  problem_options.loss_function_ownership = ceres::TAKE_OWNERSHIP;
  problem_ = std::make_unique<ceres::Problem>(problem_options);
  for (int i = 0; i < displacements_->rows(); ++i) {
    problem_->AddParameterBlock(displacements_->row(i).data(), 3);
  }
}

ShellProblem::~ShellProblem() = default;

void ShellProblem::AddPaperShell(
    const Eigen::SparseMatrix<double, Eigen::RowMajor>& shell_operator) {
  CHECK_EQ(shell_operator.rows(), displacements_->rows());
  CHECK_EQ(shell_operator.cols(), displacements_->rows());
  std::vector<double> coefficients;
  std::vector<double*> blocks;
  for (int i = 0; i < shell_operator.outerSize(); ++i) {
    coefficients.clear();
    blocks.clear();
    for (Eigen::SparseMatrix<double, Eigen::RowMajor>::InnerIterator it(shell_operator, i); it;
         ++it) {
      coefficients.push_back(it.value());
      blocks.push_back(displacements_->row(it.col()).data());
    }
    if (blocks.empty()) continue;
    problem_->AddResidualBlock(ShellPdeCost::Create(coefficients), nullptr, blocks);
  }
}

void ShellProblem::AddStretch(const Points& rest_positions, const Triangles& triangles, double ks) {
  CHECK_EQ(rest_positions.rows(), displacements_->rows());
  for (int f = 0; f < triangles.rows(); ++f) {
    const Eigen::Vector3d p0 = rest_positions.row(triangles(f, 0));
    const Eigen::Vector3d p1 = rest_positions.row(triangles(f, 1));
    const Eigen::Vector3d p2 = rest_positions.row(triangles(f, 2));
    if (!((p1 - p0).cross(p2 - p0).norm() > 0.0)) continue;
    problem_->AddResidualBlock(
        StretchCost::Create(ks, p0, p1, p2), nullptr, displacements_->row(triangles(f, 0)).data(),
        displacements_->row(triangles(f, 1)).data(), displacements_->row(triangles(f, 2)).data());
  }
}

void ShellProblem::AddBend(const Eigen::SparseMatrix<double>& cotangent,
                           const Eigen::VectorXd& mass, double kb) {
  CHECK_EQ(cotangent.rows(), displacements_->rows());
  CHECK_EQ(mass.size(), displacements_->rows());
  // C is symmetric, so column i of the column-major matrix is row i.
  std::vector<double> row;
  std::vector<double*> blocks;
  for (int i = 0; i < cotangent.outerSize(); ++i) {
    row.clear();
    blocks.clear();
    for (Eigen::SparseMatrix<double>::InnerIterator it(cotangent, i); it; ++it) {
      row.push_back(it.value());
      blocks.push_back(displacements_->row(it.row()).data());
    }
    if (blocks.empty()) continue;
    problem_->AddResidualBlock(BendCost::Create(kb, mass[i], row), nullptr, blocks);
  }
}

void ShellProblem::AddFit(const Points& targets, const Eigen::VectorXd& weights, double kc,
                          const ceres::LossFunction* loss) {
  CHECK_EQ(targets.rows(), displacements_->rows());
  CHECK_EQ(weights.size(), displacements_->rows());
  CHECK(IsPositiveFinite(kc));
  for (int i = 0; i < weights.size(); ++i) {
    if (!(weights[i] > 0.0)) continue;
    const Eigen::Vector3d target = targets.row(i);
    if (loss == nullptr) {
      problem_->AddResidualBlock(FitCost::Create(target, std::sqrt(kc * weights[i])), nullptr,
                                 displacements_->row(i).data());
    } else {
      has_robust_loss_ = true;
      problem_->AddResidualBlock(
          FitCost::Create(target, 1.0),
          new ceres::ScaledLoss(loss, kc * weights[i], ceres::DO_NOT_TAKE_OWNERSHIP),
          displacements_->row(i).data());
    }
  }
}

ceres::Solver::Summary ShellProblem::Solve(const CeresShellOptions& options) {
  options.Check();
  const bool dense = options.linear_solver == ceres::DENSE_QR ||
                     options.linear_solver == ceres::DENSE_NORMAL_CHOLESKY ||
                     options.linear_solver == ceres::DENSE_SCHUR;
  if (dense && displacements_->rows() > CeresShellOptions::kMaxDenseVertices) {
    ThrowExpected(
        "Ceres linear solver " + CeresName(options.linear_solver),
        "a template of at most " + std::to_string(CeresShellOptions::kMaxDenseVertices) +
            " vertices (the dense Jacobian grows as #V^2)",
        std::to_string(displacements_->rows()) + " vertices (use sparse_normal_cholesky or cgnr)");
  }
  ceres::Solver::Options solver_options;
  solver_options.linear_solver_type = options.linear_solver;
  solver_options.preconditioner_type = options.preconditioner;
  solver_options.trust_region_strategy_type = options.trust_region;
  solver_options.num_threads = options.num_threads;
  solver_options.dynamic_sparsity =
      options.dynamic_sparsity && options.linear_solver == ceres::SPARSE_NORMAL_CHOLESKY;
  const bool exact_step = options.trust_region == ceres::LEVENBERG_MARQUARDT &&
                          options.linear_solver != ceres::CGNR &&
                          options.linear_solver != ceres::ITERATIVE_SCHUR;
  solver_options.max_num_iterations =
      !has_robust_loss_ && options.single_step_when_linear && exact_step ? 1
                                                                         : options.max_iterations;
  solver_options.function_tolerance = options.function_tolerance;
  solver_options.gradient_tolerance = options.gradient_tolerance;
  solver_options.parameter_tolerance = options.parameter_tolerance;
  solver_options.initial_trust_region_radius = options.initial_trust_region_radius;
  solver_options.max_trust_region_radius =
      std::max(solver_options.max_trust_region_radius, options.initial_trust_region_radius);
  solver_options.minimizer_progress_to_stdout = options.progress_to_stdout;
  solver_options.logging_type =
      options.progress_to_stdout ? ceres::PER_MINIMIZER_ITERATION : ceres::SILENT;
  std::string error;
  if (!solver_options.IsValid(&error)) {
    ThrowExpected("Ceres solver options", "a valid combination", error);
  }
  ceres::Solver::Summary summary;
  OneThreadOpenMpTeams();  // Sparse Cholesky is CHOLMOD's.
  ceres::Solve(solver_options, problem_.get(), &summary);
  return summary;
}

double ShellProblem::Energy() {
  double cost = 0.0;
  problem_->Evaluate(ceres::Problem::EvaluateOptions(), &cost, nullptr, nullptr, nullptr);
  return 2.0 * cost;
}

}  // namespace facefit
