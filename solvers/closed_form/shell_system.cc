#include "solvers/closed_form/shell_system.h"

#include <glog/logging.h>

#include <Eigen/CholmodSupport>
#include <Eigen/IterativeLinearSolvers>
#include <Eigen/SparseCholesky>
#include <algorithm>
#include <atomic>
#include <cmath>
#include <thread>
#include <utility>
#include <vector>

#include "facefit/geometry/cotmatrix.h"
#include "facefit/mesh/normals.h"
#include "facefit/mesh/topology.h"
#include "facefit/util/errors.h"
#include "facefit/util/parallel.h"
#include "facefit/util/stopwatch.h"

namespace facefit {
namespace {

using SparseMatrix = Eigen::SparseMatrix<double>;

// Values of `matrix` laid out on the non-zeros of `pattern` (whose pattern contains matrix's).
Eigen::VectorXd ValuesOnPattern(const SparseMatrix& pattern, const SparseMatrix& matrix) {
  Eigen::VectorXd values = Eigen::VectorXd::Zero(pattern.nonZeros());
  std::vector<int> position(pattern.rows(), -1);
  for (int col = 0; col < pattern.outerSize(); ++col) {
    for (int k = pattern.outerIndexPtr()[col]; k < pattern.outerIndexPtr()[col + 1]; ++k) {
      position[pattern.innerIndexPtr()[k]] = k;
    }
    for (SparseMatrix::InnerIterator it(matrix, col); it; ++it) {
      CHECK_GE(position[it.row()], 0) << "matrix entry outside the merged pattern";
      values[position[it.row()]] += it.value();
    }
    for (int k = pattern.outerIndexPtr()[col]; k < pattern.outerIndexPtr()[col + 1]; ++k) {
      position[pattern.innerIndexPtr()[k]] = -1;
    }
  }
  return values;
}

// K p for a symmetric K in full storage. Column c of K is its row c, so each product row
// gathers one stored column's terms (twice as fast as the column-wise scatter of K * p), for up
// to three of p's columns in one pass over K: the pass is what costs (on the ICT template K has
// 0.6M non-zeros; 0.9 ms for K' * p by Eigen, column by column, 0.44 ms in one pass), and with
// `two_threads` the rows are split over the cores. Each entry sums in K's stored order, as
// Eigen's product does.
Eigen::MatrixXd MultiplySymmetric(const SparseMatrix& K, const Eigen::MatrixXd& p,
                                  bool two_threads) {
  CHECK(K.isCompressed());
  const int n = static_cast<int>(K.outerSize());
  const int columns = static_cast<int>(p.cols());
  const int* outer = K.outerIndexPtr();
  const int* inner = K.innerIndexPtr();
  const double* values = K.valuePtr();
  Eigen::MatrixXd product(n, columns);
  const auto multiply_rows = [&](int begin, int end) {
    for (int first = 0; first < columns; first += 3) {
      const int width = std::min(3, columns - first);
      // A narrower last group reads one column more than once and keeps the first sum.
      const double* p0 = p.col(first).data();
      const double* p1 = p.col(first + std::min(1, width - 1)).data();
      const double* p2 = p.col(first + width - 1).data();
      for (int c = begin; c < end; ++c) {
        double sum0 = 0.0, sum1 = 0.0, sum2 = 0.0;
        for (int k = outer[c]; k < outer[c + 1]; ++k) {
          const int row = inner[k];
          sum0 += values[k] * p0[row];
          sum1 += values[k] * p1[row];
          sum2 += values[k] * p2[row];
        }
        product(c, first) = sum0;
        if (width > 1) product(c, first + 1) = sum1;
        if (width > 2) product(c, first + 2) = sum2;
      }
    }
  };
  if (two_threads) {
    ParallelChunks(n, /*min_items_per_thread=*/2048, multiply_rows);
  } else {
    multiply_rows(0, n);
  }
  return product;
}

// CHOLMOD through its C API (Eigen's wrapper hides the factor, and the factor is what a low-rank
// update needs). The symbolic analysis (fill-reducing ordering, supernodes) is done once; every
// refactorisation copies it and runs the supernodal numeric factorisation, then converts the
// result to simplicial LDL' so that cholmod_updown can modify it in place when only a few
// weights change.
class CholmodFactor {
 public:
  CholmodFactor() {
    cholmod_start(&common_);
    common_.print = 0;  // We report a failed factorisation ourselves.
    common_.supernodal = CHOLMOD_SUPERNODAL;
    cholmod_start(&helper_common_);
    helper_common_.print = 0;
  }
  ~CholmodFactor() {
    if (factor_ != nullptr) cholmod_free_factor(&factor_, &common_);
    if (symbolic_ != nullptr) cholmod_free_factor(&symbolic_, &common_);
    cholmod_finish(&helper_common_);
    cholmod_finish(&common_);
  }
  CholmodFactor(const CholmodFactor&) = delete;
  CholmodFactor& operator=(const CholmodFactor&) = delete;

  bool analysed() const { return symbolic_ != nullptr; }

  // Takes a copy of `other`'s symbolic analysis, so that this object can factorise the same
  // pattern independently (on another thread: each object has its own cholmod_common).
  void CopyAnalysis(const CholmodFactor& other) {
    CHECK(other.analysed() && !analysed());
    symbolic_ = cholmod_copy_factor(other.symbolic_, &common_);
    CHECK(symbolic_ != nullptr) << "cholmod_copy_factor failed, status " << common_.status;
    row_of_ = other.row_of_;
  }

  // `matrix`: full symmetric storage; CHOLMOD reads its lower triangle.
  void Analyze(const SparseMatrix& matrix) {
    OneThreadOpenMpTeams();
    cholmod_sparse a = Eigen::viewAsCholmod(matrix.selfadjointView<Eigen::Lower>());
    symbolic_ = cholmod_analyze(&a, &common_);
    CHECK(symbolic_ != nullptr) << "cholmod_analyze failed, status " << common_.status;
    const int n = static_cast<int>(symbolic_->n);
    const int* perm = static_cast<const int*>(symbolic_->Perm);
    row_of_.resize(n);
    for (int k = 0; k < n; ++k) row_of_[perm[k]] = k;
    VLOG(1) << "cholmod analysis: " << n << " unknowns, nnz(K) " << a.nzmax << ", nnz(L) "
            << common_.lnz << ", " << common_.fl << " flops per factorisation, ordering "
            << common_.method[common_.selected].ordering;
  }

  // false when the matrix is not positive definite.
  bool Factorize(const SparseMatrix& matrix) {
    if (factor_ != nullptr) cholmod_free_factor(&factor_, &common_);
    factor_ = cholmod_copy_factor(symbolic_, &common_);
    OneThreadOpenMpTeams();
    cholmod_sparse a = Eigen::viewAsCholmod(matrix.selfadjointView<Eigen::Lower>());
    cholmod_factorize(&a, factor_, &common_);
    if (common_.status != CHOLMOD_OK || factor_->minor < factor_->n) return false;
    cholmod_change_factor(CHOLMOD_REAL, /*to_ll=*/false, /*to_super=*/false, /*to_packed=*/true,
                          /*to_monotonic=*/true, factor_, &common_);
    return common_.status == CHOLMOD_OK;
  }

  // Adds delta_i to diagonal entry i for every (i, delta_i) by rank-one updates (delta > 0) and
  // downdates (delta < 0) of the factor. false when the result is not positive definite.
  bool UpdateDiagonal(const std::vector<std::pair<int, double>>& changes) {
    for (const bool update : {true, false}) {
      std::vector<std::pair<int, double>> columns;  // (permuted row, sqrt|delta|), row-sorted.
      for (const auto& [i, delta] : changes) {
        if ((delta > 0.0) == update && delta != 0.0) {
          columns.emplace_back(row_of_[i], std::sqrt(std::abs(delta)));
        }
      }
      if (columns.empty()) continue;
      std::sort(columns.begin(), columns.end());
      const int n = static_cast<int>(factor_->n);
      const int r = static_cast<int>(columns.size());
      cholmod_sparse* c = cholmod_allocate_sparse(n, r, r, /*sorted=*/true, /*packed=*/true,
                                                  /*stype=*/0, CHOLMOD_REAL, &common_);
      int* p = static_cast<int*>(c->p);
      int* rows = static_cast<int*>(c->i);
      double* x = static_cast<double*>(c->x);
      for (int k = 0; k < r; ++k) {
        p[k] = k;
        rows[k] = columns[k].first;
        x[k] = columns[k].second;
      }
      p[r] = r;
      cholmod_updown(update, c, factor_, &common_);
      cholmod_free_sparse(&c, &common_);
      if (common_.status != CHOLMOD_OK || factor_->minor < factor_->n) return false;
    }
    return true;
  }

  // With two or more columns and `two_threads`, a second thread solves the last half of the
  // columns (rounded down): a solve reads the whole factor whatever its column count (on the ICT
  // template 1, 2 and 3 columns take 1.9, 2.6 and 3.1 ms), so three columns split 2 + 1 take
  // 2.5 ms. Each column's arithmetic is the same either way.
  Eigen::MatrixXd Solve(const Eigen::MatrixXd& rhs, bool two_threads) {
    Eigen::MatrixXd solution(rhs.rows(), rhs.cols());
    const int columns = static_cast<int>(rhs.cols());
    const int first = columns >= 2 && two_threads ? (columns + 1) / 2 : columns;
    std::thread helper;
    if (first < columns) {
      helper = std::thread(
          [&] { SolveColumns(rhs, first, columns - first, &helper_common_, &solution); });
    }
    SolveColumns(rhs, 0, first, &common_, &solution);
    if (helper.joinable()) helper.join();
    return solution;
  }

 private:
  // Columns [begin, begin + count) of rhs into the same columns of *solution, with `common`'s
  // workspace (one per thread).
  void SolveColumns(const Eigen::MatrixXd& rhs, int begin, int count, cholmod_common* common,
                    Eigen::MatrixXd* solution) const {
    for (int first = begin; first < begin + count; first += kMaxColumnsPerSolve) {
      const int width = std::min(kMaxColumnsPerSolve, begin + count - first);
      Eigen::MatrixXd b = rhs.middleCols(first, width);
      cholmod_dense b_view = Eigen::viewAsCholmod(b);
      cholmod_dense* x = cholmod_solve(CHOLMOD_A, factor_, &b_view, common);
      CHECK(x != nullptr) << "cholmod_solve failed, status " << common->status;
      solution->middleCols(first, width) =
          Eigen::Map<Eigen::MatrixXd>(static_cast<double*>(x->x), rhs.rows(), width);
      cholmod_free_dense(&x, common);
    }
  }
  // CHOLMOD's simplicial solve gives a column the same bits alone or beside one or two others,
  // not beside three (its four-column kernel differs by ~1e-15 on the ICT template). So that the
  // bits do not depend on how the columns are split over threads, no call takes more than three.
  static constexpr int kMaxColumnsPerSolve = 3;

  cholmod_common common_;
  cholmod_common helper_common_;  // The second thread's solve workspace.
  cholmod_factor* symbolic_ = nullptr;
  cholmod_factor* factor_ = nullptr;
  std::vector<int> row_of_;  // Position of original row i in the factor's permuted order.
};

// A factorisation ahead of its use (ShellSystem::FactorizeAhead), possibly running on another
// thread: its own factor object and its own copy of K with the requested coefficients' values.
struct FactorAhead {
  double ks = 0.0, kb = 0.0, kc = 0.0;
  Eigen::VectorXd weights;
  SparseMatrix matrix;
  std::unique_ptr<CholmodFactor> factor = std::make_unique<CholmodFactor>();
  bool definite = false;
  double seconds = 0.0;
  std::thread thread;
  std::atomic<bool> done{false};  // The factorisation has ended (its thread no longer computes).

  // Whether this factorisation is of these coefficients.
  bool Of(double stretch, double bend, double fit) const {
    return ks == stretch && kb == bend && kc == fit;
  }

  ~FactorAhead() {
    if (thread.joinable()) thread.join();
  }
};

}  // namespace

std::string ShellEnergyName(ShellEnergy energy) {
  switch (energy) {
    case ShellEnergy::kPaper:
      return "paper";
    case ShellEnergy::kVariational:
      return "variational";
  }
  return "unknown";
}

ShellEnergy ParseShellEnergy(const std::string& name, const std::string& where) {
  if (name == "paper") return ShellEnergy::kPaper;
  if (name == "variational") return ShellEnergy::kVariational;
  ThrowExpected(where, "one of paper|variational", "'" + name + "'");
}

std::string ShellLinearSolverName(ShellLinearSolver solver) {
  switch (solver) {
    case ShellLinearSolver::kCholmodSupernodal:
      return "cholmod";
    case ShellLinearSolver::kSimplicialLdlt:
      return "ldlt";
    case ShellLinearSolver::kConjugateGradient:
      return "cg";
  }
  return "unknown";
}

ShellLinearSolver ParseShellLinearSolver(const std::string& name, const std::string& where) {
  if (name == "cholmod") return ShellLinearSolver::kCholmodSupernodal;
  if (name == "ldlt") return ShellLinearSolver::kSimplicialLdlt;
  if (name == "cg") return ShellLinearSolver::kConjugateGradient;
  ThrowExpected(where, "one of cholmod|ldlt|cg", "'" + name + "'");
}

std::string ShellNormalizationName(ShellNormalization normalization) {
  switch (normalization) {
    case ShellNormalization::kLocalEdgeLength:
      return "local";
    case ShellNormalization::kMeanEdgeLength:
      return "mean_edge";
  }
  return "unknown";
}

ShellNormalization ParseShellNormalization(const std::string& name, const std::string& where) {
  if (name == "local") return ShellNormalization::kLocalEdgeLength;
  if (name == "mean_edge") return ShellNormalization::kMeanEdgeLength;
  ThrowExpected(where, "one of local|mean_edge", "'" + name + "'");
}

ShellOperators ComputeShellOperators(const Points& positions, const Triangles& triangles,
                                     const ShellOperatorOptions& options) {
  if (triangles.rows() == 0) ThrowExpected("template", "at least one triangle", "none");
  ShellOperators ops;
  ops.length_unit = MeanEdgeLength(positions, triangles);
  if (!(ops.length_unit > 0.0) || !std::isfinite(ops.length_unit)) {
    ThrowExpected("template", "a positive finite mean edge length",
                  std::to_string(ops.length_unit));
  }
  const Points normalised = positions / ops.length_unit;
  ops.cotangent = CotangentMatrix(normalised, triangles);
  if (options.normalization == ShellNormalization::kLocalEdgeLength) {
    // A regular unit-edge vertex has -C_ii = 4 * (its Voronoi area), equilateral or square.
    ops.mass = -0.25 * ops.cotangent.diagonal();
  } else {
    ops.mass = MassMatrix(normalised, triangles, options.mass_type).diagonal();
  }
  for (int i = 0; i < ops.mass.size(); ++i) {
    if (!(ops.mass[i] > 0.0) || !std::isfinite(ops.mass[i])) {
      ThrowExpected("template vertex " + std::to_string(i),
                    "a vertex with area (used by a non-degenerate triangle)",
                    "mass " + std::to_string(ops.mass[i]) +
                        " (remove unreferenced vertices and degenerate triangles first)");
    }
  }
  ops.laplacian = ops.mass.cwiseInverse().asDiagonal() * ops.cotangent;
  ops.laplacian.makeCompressed();
  return ops;
}

void FactorReuse::Check() const {
  if (!(max_ratio >= 1.0) || !std::isfinite(max_ratio)) {
    ThrowExpected("FactorReuse::max_ratio", "a finite ratio >= 1", std::to_string(max_ratio));
  }
  if (cg_steps < 1) {
    ThrowExpected("FactorReuse::cg_steps", "an integer >= 1", std::to_string(cg_steps));
  }
}

void ShellSystemOptions::Check() const {
  if (!(cg_tolerance > 0.0 && cg_tolerance < 1.0)) {
    ThrowExpected("ShellSystemOptions::cg_tolerance", "a value in (0, 1)",
                  std::to_string(cg_tolerance));
  }
  if (cg_max_iterations < 1) {
    ThrowExpected("ShellSystemOptions::cg_max_iterations", "an integer >= 1",
                  std::to_string(cg_max_iterations));
  }
  if (max_update_rank < 0) {
    ThrowExpected("ShellSystemOptions::max_update_rank", "an integer >= 0",
                  std::to_string(max_update_rank));
  }
  if (max_updates_between_factorizations < 0) {
    ThrowExpected("ShellSystemOptions::max_updates_between_factorizations", "an integer >= 0",
                  std::to_string(max_updates_between_factorizations));
  }
}

struct ShellSystem::Impl {
  // Paper energy only: L^2 (for Energy() and PaperOperator()).
  SparseMatrix laplacian_squared;
  // K's fixed pattern (full symmetric storage) and the values of its fixed terms on it:
  // paper: L'L, L'L^2 + L^2'L, L^2'L^2; variational: -C, C M^-1 C (third unused).
  SparseMatrix matrix;
  Eigen::VectorXd term_values[3];
  std::vector<int> diagonal_position;  // Index into matrix's values of (i, i).
  // Connected parts of the template: each needs a positive weight for K to be definite.
  Eigen::VectorXi component;
  int num_components = 0;

  double ks = 0.0, kb = 0.0, kc = 0.0;
  Eigen::VectorXd weights;
  bool factorized = false;
  bool analysed = false;
  // Precondition() kept the factor of other coefficients: Solve() runs this many CG steps (0:
  // the factor is of the current matrix).
  int preconditioned_steps = 0;
  int num_reuses = 0;

  // The coefficients and weights the current factor is of (CHOLMOD: updates modify it).
  double factor_ks = -1.0, factor_kb = -1.0, factor_kc = -1.0;
  Eigen::VectorXd factor_weights;
  bool FactorOf(double stretch, double bend, double fit) const {
    return factor_ks == stretch && factor_kb == bend && factor_kc == fit;
  }
  int updates_since_factorization = 0;
  int num_factorizations = 0;
  int num_factorizations_ahead = 0;
  int num_updates = 0;
  double factorization_seconds = 0.0;
  double factorization_ahead_seconds = 0.0;
  double update_seconds = 0.0;
  mutable double solve_seconds = 0.0;

  std::unique_ptr<CholmodFactor> cholmod = std::make_unique<CholmodFactor>();
  std::unique_ptr<FactorAhead> ahead;
  // Whether a solve may take a second thread: there are cores for it, and no factorisation ahead
  // is running on the other one (sharing it slows that factorisation, which the next stage then
  // waits for, by as much as the solve gains).
  bool SolvesOnTwoThreads() const {
    return MaxThreads() > 1 && (ahead == nullptr || ahead->done.load());
  }
  Eigen::SimplicialLDLT<SparseMatrix, Eigen::Lower> ldlt;
  Eigen::ConjugateGradient<SparseMatrix, Eigen::Lower | Eigen::Upper> cg;
  mutable int last_cg_iterations = 0;
};

ShellSystem::ShellSystem(ShellOperators operators, const ShellSystemOptions& options)
    : operators_(std::move(operators)), options_(options), impl_(std::make_unique<Impl>()) {
  options_.Check();
  const int n = num_vertices();
  CHECK_EQ(operators_.laplacian.rows(), n);
  CHECK_EQ(operators_.cotangent.rows(), n);

  SparseMatrix terms[3];
  if (options_.energy == ShellEnergy::kPaper) {
    const SparseMatrix& L = operators_.laplacian;
    const SparseMatrix Lt = L.transpose();
    impl_->laplacian_squared = L * L;
    const SparseMatrix L2t = impl_->laplacian_squared.transpose();
    const SparseMatrix cross = Lt * impl_->laplacian_squared;
    terms[0] = Lt * L;
    terms[1] = cross + SparseMatrix(cross.transpose());
    terms[2] = L2t * impl_->laplacian_squared;
  } else {
    const SparseMatrix& C = operators_.cotangent;
    terms[0] = -C;
    terms[1] = C * operators_.mass.cwiseInverse().asDiagonal() * C;
    terms[2] = SparseMatrix(n, n);
  }
  SparseMatrix identity(n, n);
  identity.setIdentity();
  impl_->matrix = terms[0] + terms[1] + terms[2] + identity;
  impl_->matrix.makeCompressed();
  for (int t = 0; t < 3; ++t) impl_->term_values[t] = ValuesOnPattern(impl_->matrix, terms[t]);
  impl_->diagonal_position.assign(n, -1);
  for (int col = 0; col < n; ++col) {
    for (int k = impl_->matrix.outerIndexPtr()[col]; k < impl_->matrix.outerIndexPtr()[col + 1];
         ++k) {
      if (impl_->matrix.innerIndexPtr()[k] == col) impl_->diagonal_position[col] = k;
    }
  }

  // Components over the cotangent pattern (an edge of the mesh couples its two vertices).
  std::vector<int> parent(n);
  for (int i = 0; i < n; ++i) parent[i] = i;
  auto find = [&](int i) {
    while (parent[i] != i) i = parent[i] = parent[parent[i]];
    return i;
  };
  for (int col = 0; col < n; ++col) {
    for (SparseMatrix::InnerIterator it(operators_.cotangent, col); it; ++it) {
      parent[find(static_cast<int>(it.row()))] = find(col);
    }
  }
  impl_->component.resize(n);
  std::vector<int> label(n, -1);
  for (int i = 0; i < n; ++i) {
    const int root = find(i);
    if (label[root] < 0) label[root] = impl_->num_components++;
    impl_->component[i] = label[root];
  }
}

ShellSystem::~ShellSystem() = default;

int ShellSystem::matrix_nonzeros() const { return static_cast<int>(impl_->matrix.nonZeros()); }

int ShellSystem::last_cg_iterations() const { return impl_->last_cg_iterations; }
int ShellSystem::num_factorizations() const { return impl_->num_factorizations; }
int ShellSystem::num_updates() const { return impl_->num_updates; }
int ShellSystem::num_factorizations_ahead() const { return impl_->num_factorizations_ahead; }
double ShellSystem::factorization_ahead_seconds() const {
  return impl_->factorization_ahead_seconds;
}
int ShellSystem::num_reuses() const { return impl_->num_reuses; }
double ShellSystem::factorization_seconds() const { return impl_->factorization_seconds; }
double ShellSystem::update_seconds() const { return impl_->update_seconds; }
double ShellSystem::solve_seconds() const { return impl_->solve_seconds; }

bool ShellSystem::KeepsFactor(double ks, double kb, double kc, const FactorReuse& reuse) const {
  reuse.Check();
  const auto within = [&](double factor_value, double value) {
    if (factor_value == value) return true;
    if (!(factor_value > 0.0 && value > 0.0)) return false;
    return std::max(factor_value / value, value / factor_value) <= reuse.max_ratio;
  };
  const bool ahead_of_these = impl_->ahead != nullptr && impl_->ahead->Of(ks, kb, kc);
  return options_.linear_solver == ShellLinearSolver::kCholmodSupernodal &&
         impl_->factor_ks >= 0.0 && !(reuse.update_own && impl_->FactorOf(ks, kb, kc)) &&
         !ahead_of_these && within(impl_->factor_ks, ks) && within(impl_->factor_kb, kb) &&
         within(impl_->factor_kc, kc);
}

bool ShellSystem::Precondition(double ks, double kb, double kc, const Eigen::VectorXd& weights,
                               const FactorReuse& reuse) {
  const bool keep = KeepsFactor(ks, kb, kc, reuse);
  if (!keep) {
    Factorize(ks, kb, kc, weights);
    return false;
  }
  if (impl_->preconditioned_steps > 0 && ks == impl_->ks && kb == impl_->kb && kc == impl_->kc &&
      weights == impl_->weights) {
    impl_->preconditioned_steps = reuse.cg_steps;
    return true;
  }
  SetMatrix(ks, kb, kc, weights);
  impl_->factorized = true;
  impl_->preconditioned_steps = reuse.cg_steps;
  ++impl_->num_reuses;
  return true;
}

void ShellSystem::SetMatrix(double ks, double kb, double kc, const Eigen::VectorXd& weights) {
  const int n = num_vertices();
  if (!(ks >= 0.0 && kb >= 0.0 && ks + kb > 0.0 && std::isfinite(ks) && std::isfinite(kb))) {
    ThrowExpected("shell coefficients (ks, kb)", "ks >= 0, kb >= 0, not both 0",
                  "(" + std::to_string(ks) + ", " + std::to_string(kb) + ")");
  }
  if (!(kc > 0.0 && std::isfinite(kc))) {
    ThrowExpected("fit coefficient kc", "a positive finite value", std::to_string(kc));
  }
  CHECK_EQ(weights.size(), n);
  std::vector<bool> anchored(impl_->num_components, false);
  for (int i = 0; i < n; ++i) {
    CHECK(weights[i] >= 0.0 && std::isfinite(weights[i])) << "weight " << i << " = " << weights[i];
    if (weights[i] > 0.0) anchored[impl_->component[i]] = true;
  }
  for (int c = 0; c < impl_->num_components; ++c) {
    if (!anchored[c]) {
      ThrowExpected("shell fit", "an accepted pair on every connected part of the template",
                    "none on part " + std::to_string(c) + " of " +
                        std::to_string(impl_->num_components) +
                        " (the scan does not cover it, or the rejection rules removed every pair)");
    }
  }

  FillMatrix(ks, kb, kc, weights, &impl_->matrix);
  impl_->ks = ks;
  impl_->kb = kb;
  impl_->kc = kc;
  impl_->weights = weights;
  impl_->factorized = false;
}

void ShellSystem::FillMatrix(double ks, double kb, double kc, const Eigen::VectorXd& weights,
                             Eigen::SparseMatrix<double>* matrix) const {
  double c[3];
  if (options_.energy == ShellEnergy::kPaper) {
    c[0] = ks * ks;
    c[1] = -ks * kb;
    c[2] = kb * kb;
  } else {
    c[0] = ks;
    c[1] = kb;
    c[2] = 0.0;
  }
  Eigen::Map<Eigen::VectorXd> values(matrix->valuePtr(), matrix->nonZeros());
  values =
      c[0] * impl_->term_values[0] + c[1] * impl_->term_values[1] + c[2] * impl_->term_values[2];
  for (int i = 0; i < num_vertices(); ++i) values[impl_->diagonal_position[i]] += kc * weights[i];
}

void ShellSystem::FactorizeAhead(double ks, double kb, double kc, const Eigen::VectorXd& weights) {
  CHECK_EQ(weights.size(), num_vertices());
  if (options_.linear_solver != ShellLinearSolver::kCholmodSupernodal ||
      !impl_->cholmod->analysed()) {
    return;
  }
  if (impl_->FactorOf(ks, kb, kc)) return;
  if (impl_->ahead != nullptr && impl_->ahead->Of(ks, kb, kc)) return;
  impl_->ahead.reset();  // Another request's: joined and dropped.
  auto job = std::make_unique<FactorAhead>();
  job->ks = ks;
  job->kb = kb;
  job->kc = kc;
  job->weights = weights;
  job->matrix = impl_->matrix;
  FillMatrix(ks, kb, kc, weights, &job->matrix);
  job->factor->CopyAnalysis(*impl_->cholmod);
  FactorAhead* target = job.get();
  const auto factorize = [target] {
    const Stopwatch stopwatch;
    target->definite = target->factor->Factorize(target->matrix);
    target->seconds = stopwatch.Seconds();
    target->done = true;
  };
  if (MaxThreads() > 1) {
    job->thread = std::thread(factorize);
  } else {
    // The same arithmetic as on another thread, so that the fit does not depend on the cores.
    factorize();
    impl_->factorization_seconds += job->seconds;
  }
  impl_->ahead = std::move(job);
}

double ShellSystem::TakeFactorAhead(double ks, double kb, double kc) {
  if (impl_->ahead == nullptr) return 0.0;
  FactorAhead& job = *impl_->ahead;
  // For other coefficients (a later stage's): it waits for them.
  if (!job.Of(ks, kb, kc)) return 0.0;
  const Stopwatch wait;
  if (job.thread.joinable()) job.thread.join();
  const double waited = wait.Seconds();
  impl_->factorization_ahead_seconds += job.seconds;
  if (job.definite) {
    std::swap(impl_->cholmod, job.factor);
    impl_->factor_ks = ks;
    impl_->factor_kb = kb;
    impl_->factor_kc = kc;
    impl_->factor_weights = job.weights;
    impl_->updates_since_factorization = 0;
    ++impl_->num_factorizations;
    ++impl_->num_factorizations_ahead;
  }
  impl_->ahead.reset();
  return waited;
}

void ShellSystem::Factorize(double ks, double kb, double kc, const Eigen::VectorXd& weights) {
  const int n = num_vertices();
  CHECK_EQ(weights.size(), n);
  // Nothing changed (a stage whose rejections are decided once): the factorisation is current.
  if (impl_->factorized && impl_->preconditioned_steps == 0 && ks == impl_->ks && kb == impl_->kb &&
      kc == impl_->kc && weights == impl_->weights) {
    return;
  }
  const Stopwatch stopwatch;
  SetMatrix(ks, kb, kc, weights);
  impl_->preconditioned_steps = 0;

  bool definite = true;
  switch (options_.linear_solver) {
    case ShellLinearSolver::kCholmodSupernodal: {
      if (!impl_->cholmod->analysed()) impl_->cholmod->Analyze(impl_->matrix);
      // The wait for a factor made ahead counts as factorisation time.
      const double waited = TakeFactorAhead(ks, kb, kc);
      // Same coefficients and few changed weights: a low-rank update of the factor is exact and
      // far cheaper than a refactorisation (a fit changes a handful of pairs per iteration).
      std::vector<std::pair<int, double>> changes;
      const bool same_coefficients = impl_->FactorOf(ks, kb, kc);
      if (same_coefficients) {
        for (int i = 0; i < n; ++i) {
          if (weights[i] != impl_->factor_weights[i]) {
            changes.emplace_back(i, kc * (weights[i] - impl_->factor_weights[i]));
          }
        }
      }
      const bool update = same_coefficients &&
                          static_cast<int>(changes.size()) <= options_.max_update_rank &&
                          impl_->updates_since_factorization + static_cast<int>(changes.size()) <=
                              options_.max_updates_between_factorizations;
      if (update && impl_->cholmod->UpdateDiagonal(changes)) {
        impl_->updates_since_factorization += static_cast<int>(changes.size());
        ++impl_->num_updates;
        impl_->update_seconds += stopwatch.Seconds() - waited;
        impl_->factorization_seconds += waited;
      } else {
        definite = impl_->cholmod->Factorize(impl_->matrix);
        impl_->updates_since_factorization = 0;
        ++impl_->num_factorizations;
        impl_->factorization_seconds += stopwatch.Seconds();
      }
      break;
    }
    case ShellLinearSolver::kSimplicialLdlt:
      if (!impl_->analysed) impl_->ldlt.analyzePattern(impl_->matrix);
      impl_->ldlt.factorize(impl_->matrix);
      definite = impl_->ldlt.info() == Eigen::Success && impl_->ldlt.vectorD().minCoeff() > 0.0;
      ++impl_->num_factorizations;
      impl_->factorization_seconds += stopwatch.Seconds();
      break;
    case ShellLinearSolver::kConjugateGradient:
      impl_->cg.setTolerance(options_.cg_tolerance);
      impl_->cg.setMaxIterations(options_.cg_max_iterations);
      impl_->cg.compute(impl_->matrix);
      definite = impl_->cg.info() == Eigen::Success;
      break;
  }
  impl_->analysed = true;
  if (!definite) {
    impl_->factor_ks = -1.0;  // The factor no longer matches any coefficients.
    ThrowExpected("shell fit", "a positive definite system",
                  "a failed " + ShellLinearSolverName(options_.linear_solver) +
                      " factorisation (coefficients or weights too extreme)");
  }
  impl_->factorized = true;
  impl_->factor_ks = ks;
  impl_->factor_kb = kb;
  impl_->factor_kc = kc;
  impl_->factor_weights = weights;
}

Eigen::MatrixXd ShellSystem::Solve(const Eigen::MatrixXd& targets,
                                   const Eigen::MatrixXd* initial_guess) const {
  CHECK(impl_->factorized) << "Solve() before a successful Factorize()";
  const int n = num_vertices();
  CHECK_EQ(targets.rows(), n);
  const Stopwatch stopwatch;
  Eigen::MatrixXd rhs(n, targets.cols());
  for (int i = 0; i < n; ++i) {
    // Rejected rows may hold anything (NaN included); they must not reach the solve.
    rhs.row(i) = impl_->weights[i] > 0.0 ? (impl_->kc * impl_->weights[i] * targets.row(i)).eval()
                                         : Eigen::RowVectorXd::Zero(targets.cols());
  }
  impl_->last_cg_iterations = 0;
  if (impl_->preconditioned_steps > 0) {
    CHECK(initial_guess != nullptr && initial_guess->rows() == n &&
          initial_guess->cols() == targets.cols())
        << "Solve() on a kept factor needs an initial guess";
    Eigen::MatrixXd solution = PreconditionedSteps(rhs, *initial_guess);
    impl_->solve_seconds += stopwatch.Seconds();
    return solution;
  }
  switch (options_.linear_solver) {
    case ShellLinearSolver::kCholmodSupernodal: {
      Eigen::MatrixXd solution = impl_->cholmod->Solve(rhs, impl_->SolvesOnTwoThreads());
      impl_->solve_seconds += stopwatch.Seconds();
      return solution;
    }
    case ShellLinearSolver::kSimplicialLdlt: {
      Eigen::MatrixXd solution = impl_->ldlt.solve(rhs);
      impl_->solve_seconds += stopwatch.Seconds();
      return solution;
    }
    case ShellLinearSolver::kConjugateGradient:
      break;
  }
  Eigen::MatrixXd solution(n, targets.cols());
  for (int col = 0; col < rhs.cols(); ++col) {
    const Eigen::VectorXd guess = initial_guess != nullptr
                                      ? Eigen::VectorXd(initial_guess->col(col))
                                      : Eigen::VectorXd::Zero(n);
    solution.col(col) = impl_->cg.solveWithGuess(rhs.col(col), guess);
    impl_->last_cg_iterations += static_cast<int>(impl_->cg.iterations());
    if (impl_->cg.info() != Eigen::Success) {
      LOG(WARNING) << "shell fit: conjugate gradients stopped after " << impl_->cg.iterations()
                   << " iterations at relative residual " << impl_->cg.error() << " (tolerance "
                   << options_.cg_tolerance << "); raise cg_max_iterations or use cholmod";
    }
  }
  impl_->solve_seconds += stopwatch.Seconds();
  return solution;
}

Eigen::MatrixXd ShellSystem::PreconditionedSteps(const Eigen::MatrixXd& rhs,
                                                 const Eigen::MatrixXd& guess) const {
  // Preconditioned conjugate gradients, one independent run per column, all columns sharing
  // each multiply by K and each solve with the kept factor F.
  const SparseMatrix& K = impl_->matrix;
  const int columns = static_cast<int>(rhs.cols());
  Eigen::MatrixXd x = guess;
  const bool two_threads = impl_->SolvesOnTwoThreads();
  Eigen::MatrixXd r = rhs - MultiplySymmetric(K, x, two_threads);
  Eigen::MatrixXd z = impl_->cholmod->Solve(r, two_threads);
  Eigen::MatrixXd p = z;
  Eigen::VectorXd rz(columns);
  for (int c = 0; c < columns; ++c) rz[c] = r.col(c).dot(z.col(c));
  for (int step = 0; step < impl_->preconditioned_steps; ++step) {
    const Eigen::MatrixXd Kp = MultiplySymmetric(K, p, two_threads);
    for (int c = 0; c < columns; ++c) {
      const double curvature = p.col(c).dot(Kp.col(c));
      if (!(curvature > 0.0)) continue;  // This column is solved (p = 0).
      const double alpha = rz[c] / curvature;
      x.col(c) += alpha * p.col(c);
      r.col(c) -= alpha * Kp.col(c);
    }
    if (step + 1 == impl_->preconditioned_steps) break;
    z = impl_->cholmod->Solve(r, two_threads);
    for (int c = 0; c < columns; ++c) {
      const double rz_next = r.col(c).dot(z.col(c));
      p.col(c) = z.col(c) + (rz[c] > 0.0 ? rz_next / rz[c] : 0.0) * p.col(c);
      rz[c] = rz_next;
    }
  }
  impl_->last_cg_iterations = impl_->preconditioned_steps * columns;
  return x;
}

ShellSystem::EnergyTerms ShellSystem::Energy(const Eigen::MatrixXd& d,
                                             const Eigen::MatrixXd& targets) const {
  CHECK(impl_->factorized) << "Energy() before a successful Factorize()";
  const int n = num_vertices();
  CHECK_EQ(d.rows(), n);
  CHECK_EQ(targets.rows(), n);
  EnergyTerms energy;
  energy.shell = ShellEnergyAt(d, impl_->ks, impl_->kb);
  for (int i = 0; i < n; ++i) {
    if (impl_->weights[i] > 0.0) {
      energy.fit += impl_->kc * impl_->weights[i] * (d.row(i) - targets.row(i)).squaredNorm();
    }
  }
  return energy;
}

double ShellSystem::ShellEnergyAt(const Eigen::MatrixXd& d, double ks, double kb) const {
  CHECK_EQ(d.rows(), num_vertices());
  if (options_.energy == ShellEnergy::kPaper) {
    const Eigen::MatrixXd Ld = operators_.laplacian * d;
    return (-ks * Ld + kb * (operators_.laplacian * Ld)).squaredNorm();
  }
  const Eigen::MatrixXd Cd = operators_.cotangent * d;
  return -ks * (d.array() * Cd.array()).sum() +
         kb * (operators_.mass.cwiseInverse().asDiagonal() * Cd).cwiseProduct(Cd).sum();
}

Eigen::SparseMatrix<double, Eigen::RowMajor> ShellSystem::PaperOperator(double ks,
                                                                        double kb) const {
  const SparseMatrix& L = operators_.laplacian;
  const SparseMatrix L2 =
      options_.energy == ShellEnergy::kPaper ? impl_->laplacian_squared : SparseMatrix(L * L);
  Eigen::SparseMatrix<double, Eigen::RowMajor> A = -ks * L + kb * L2;
  A.makeCompressed();
  return A;
}

}  // namespace facefit
