#pragma once
// The thin-shell fit of method.md section 2 (paper eq. 4-5) as one sparse linear system, built
// once and solved many times (libigl's arap_precomputation / arap_solve shape).
//
// Unknowns: a displacement d_i per template vertex (#V by k; k = 3 for positions, 2 or 3 for the
// texture problem of eq. 6, which has the same matrix). Targets t_i (for the shape fit
// t_i = c_i - p_i, the closest scan point minus the rest position) and per-vertex weights w_i.
//
//   paper       (eq. 5)  E(d) = || (-ks L + kb L^2) d ||^2            + kc sum_i w_i |d_i - t_i|^2
//   variational          E(d) = ks d'(-C)d + kb d' C M^-1 C d         + kc sum_i w_i |d_i - t_i|^2
//
// with C the cotangent matrix, M the lumped mass and L = M^-1 C, all on the rest shape (the
// aligned, undeformed template). The minimiser solves K d = kc W t with
//
//   paper:       K = ks^2 L'L - ks kb (L'L^2 + L^2'L) + kb^2 L^2'L^2 + kc W
//   variational: K = ks (-C) + kb C M^-1 C + kc W
//
// Only ks, kb, kc and W change between solves; the sparsity pattern of K never does. So the
// three fixed products are formed once on one merged pattern, the symbolic factorisation is done
// once, and every Factorize() only refills values and refactorises numerically -- or, when only
// a few weights changed since the last factorisation with the same coefficients (a fit iteration
// typically flips 0-60 of 7-9k pairs), updates the CHOLMOD factor in place by rank-one
// updates/downdates, exact and ~30x cheaper than refactorising. Each Solve() handles all k
// right-hand-side columns with one factorisation.
//
// Precondition() is Factorize() for a caller that tolerates an inexact solve: with coefficients
// near the factor's (within FactorReuse::max_ratio) it keeps the factor F of the old matrix and
// Solve() runs a few conjugate-gradient steps on the new K, preconditioned by F, from the
// caller's guess. Why this is enough for the shell fit: its closest-point iteration is a fixed
// point map d -> G(d), and a CG step started at a d that already solves K d = b stays there, so
// the inexact map has the same fixed points; each step lowers E (CG minimises the quadratic
// energy over a growing Krylov space), so the fit's energy test still holds. F^-1 K's spectrum
// stays in [1/r^2, r^2] for a coefficient ratio r (K's shell part scales with ks^2, kb^2, ks kb),
// so a step per iteration goes far. On the ICT template a factorisation costs ~150 ms, a solve
// with it (forward and back substitution, three columns) 3.3 ms on one core and 2.5 on two, and
// Solve() on a kept factor with one CG step (two multiplies by K, one solve) 4.8 and 3.8 ms.
//
// FactorizeAhead() makes the factor of coefficients a later call will ask for while the current
// one keeps serving solves, on the other core: the shell fit factorises a stage during the stage
// before it, and takes the factor over with rank-one updates to the weights changed since.
//
// Normalised unit (why ks, kb, kc mean the same for any scan unit and template resolution):
// the operators are dimensionless. C is scale invariant. The mass M, and so L = M^-1 C, comes in
// one of two normalisations (ShellNormalization):
//   kLocalEdgeLength (default): M_ii = -C_ii / 4, the area of vertex i measured in units of its
//     own edge length (for a regular vertex of unit edge length, equilateral or square, this is
//     exactly its Voronoi area). Every vertex's stencil then looks like a unit-edge vertex's,
//     whatever the local density, and L has O(1) entries everywhere.
//   kMeanEdgeLength: the lumped Voronoi (or barycentric) mass of the template scaled to unit mean
//     edge length, the unit of method.md section 8's prototype. Identical to kLocalEdgeLength on a
//     uniform template (MeshMonk's: vertex areas within 13x), but on a graded one (ICT-FaceKit:
//     areas spanning 1300x, slivers at the mouth corners) L reaches 4.4e3 and the paper matrix,
//     an order-8 operator, reaches condition ~1e17: a double-precision factorisation then returns
//     a solution 9% from the true minimiser (13% between CHOLMOD and LDLT), where a QR solve of
//     the same least-squares problem (3.9 s) and the local normalisation (<1e-10 between
//     backends) do not. So the default is local; mean_edge stays for comparison.
// Displacements, targets and energies stay in the caller's units (the energy is quadratic in
// them), so scaling the scan by s scales the solution by s. The unit being an edge length, a
// coefficient weighs a vertex's ring against its own fit term the same way on a coarse and on a
// fine template (per-vertex stencil invariance); it does not make the physical stiffness per
// millimetre the same across resolutions.

#include <Eigen/Core>
#include <Eigen/Sparse>
#include <memory>
#include <string>

#include "facefit/geometry/massmatrix.h"
#include "facefit/mesh/mesh.h"

namespace facefit {

enum class ShellEnergy {
  kPaper,        // Eq. 5: ||(-ks L + kb L^2) d||^2 + fit.
  kVariational,  // Membrane + thin plate (Botsch & Sorkine 2008): ks d'(-C)d + kb d'CM^-1Cd + fit.
};

enum class ShellLinearSolver {
  // CHOLMOD: supernodal numeric factorisation, kept as LDL' so that cholmod_updown can modify
  // it (CHOLMOD's C API on Eigen's viewAsCholmod views: Eigen's wrapper hides the factor).
  kCholmodSupernodal,
  kSimplicialLdlt,     // Eigen SimplicialLDLT.
  kConjugateGradient,  // Eigen ConjugateGradient, Jacobi preconditioner, warm-started.
};

// "paper", "variational" / "cholmod", "ldlt", "cg"; the parsers throw InputError naming `where`
// and the valid values.
std::string ShellEnergyName(ShellEnergy energy);
ShellEnergy ParseShellEnergy(const std::string& name, const std::string& where);
std::string ShellLinearSolverName(ShellLinearSolver solver);
ShellLinearSolver ParseShellLinearSolver(const std::string& name, const std::string& where);

// How the operators are made unit-free (see the file comment).
enum class ShellNormalization {
  // M_ii = -C_ii / 4 (see the file comment). Well conditioned on any template.
  kLocalEdgeLength,
  // Lumped mass of the template scaled to unit mean edge length (see the file comment).
  kMeanEdgeLength,
};

std::string ShellNormalizationName(ShellNormalization normalization);  // "local" / "mean_edge"
ShellNormalization ParseShellNormalization(const std::string& name, const std::string& where);

struct ShellOperatorOptions {
  // Default kLocalEdgeLength (well conditioned; equal to kMeanEdgeLength on a uniform template).
  ShellNormalization normalization = ShellNormalization::kLocalEdgeLength;
  // Lumped mass used by kMeanEdgeLength. Default kVoronoi.
  MassType mass_type = MassType::kVoronoi;
};

// The rest shape's operators in the normalised unit (see the file comment).
struct ShellOperators {
  // h: the rest positions' mean edge length, in the caller's units (reported; the operators
  // below do not depend on it).
  double length_unit = 1.0;
  // #V by #V cotangent matrix C (scale invariant; negative semi-definite).
  Eigen::SparseMatrix<double> cotangent;
  // #V lumped mass M_ii in normalised units; every entry > 0.
  Eigen::VectorXd mass;
  // #V by #V Laplace-Beltrami operator L = M^-1 C in normalised units.
  Eigen::SparseMatrix<double> laplacian;
};

// positions: #V by 3 rest positions, any unit. triangles: #F by 3. Throws InputError when the
// mesh has no edge length or a vertex has no area (unreferenced, or only degenerate triangles),
// because L = M^-1 C does not exist there.
ShellOperators ComputeShellOperators(const Points& positions, const Triangles& triangles,
                                     const ShellOperatorOptions& options = {});

struct ShellSystemOptions {
  // Which energy K minimises. Default kPaper (eq. 5; method.md section 8 found it the more
  // accurate of the two).
  ShellEnergy energy = ShellEnergy::kPaper;
  // Factorisation backend. Default kCholmodSupernodal (the fastest on face templates).
  ShellLinearSolver linear_solver = ShellLinearSolver::kCholmodSupernodal;
  // CHOLMOD only: when Factorize() is called again with the same ks, kb, kc and at most this
  // many changed weights, the factor is modified by rank-one updates/downdates (exact) instead of
  // being refactorised. >= 0; 0 always refactorises. Default 500: a changed weight costs
  // ~0.26 ms on the ICT template's paper matrix against ~155 ms for a refactorisation, so the
  // break-even is near 600 changes, and near 520-550 on MeshMonk's template and synthetic ones of
  // 8k and 2k vertices (both costs grow alike with the template).
  int max_update_rank = 500;
  // CHOLMOD only: refactorise anyway once this many rank-one modifications accumulated since the
  // last factorisation (bounds the build-up of rounding). >= 0. Default 5000.
  int max_updates_between_factorizations = 5000;
  // Conjugate gradients only: stop when |K x - b| <= cg_tolerance |b| for every column, (0, 1).
  // Default 1e-10 (the solution then agrees with a factorisation to about 1e-8 relative).
  double cg_tolerance = 1e-10;
  // Conjugate gradients only: iteration cap per column, >= 1. Default 20000.
  int cg_max_iterations = 20000;

  // Throws InputError naming the field when a value is out of range.
  void Check() const;
};

// When ShellSystem::Precondition() keeps the factor of other coefficients (see the file comment).
struct FactorReuse {
  // Keep the factor while each of ks, kb and kc is within this factor of the factor's (a ratio,
  // >= 1). Default 1: refactorise at every change of coefficients (exact solves). 8 is the
  // measured choice for the default schedule (ks 50 -> 1 and kb 20 -> 1 in five stages, 2.66x
  // and 2.11x per stage), which then factorises at stages 0 and 3 only.
  double max_ratio = 1.0;
  // Conjugate-gradient steps per Solve() on a kept factor, >= 1. Default 1: in the shell fit, one
  // step per iteration fitted bench-fit's sets from facefit's own pose as well as two or three
  // (README, "Kept factors"), and each step costs a multiply by K and a solve with the factor.
  int cg_steps = 1;
  // With the factor's own coefficients and other weights: true follows the weights exactly
  // (Factorize(): low-rank updates, or a refactorisation past max_update_rank); false keeps the
  // factor for CG steps as with other coefficients. Default true. Tracking's frames change a few
  // hundred weights each (~0.3 ms an update on the ICT template), so a stale factor costs less.
  bool update_own = true;

  // Throws InputError naming the field when a value is out of range.
  void Check() const;
};

class ShellSystem {
 public:
  // `operators` from ComputeShellOperators on the rest shape. Forms the fixed products and their
  // merged pattern; the symbolic factorisation happens on the first Factorize().
  ShellSystem(ShellOperators operators, const ShellSystemOptions& options);
  ~ShellSystem();
  ShellSystem(const ShellSystem&) = delete;
  ShellSystem& operator=(const ShellSystem&) = delete;

  // Sets the coefficients (ks, kb >= 0, kc > 0) and the per-vertex weights (#V, each >= 0) and
  // makes the factorisation current: numerically refactorised, or (CHOLMOD, same coefficients,
  // few changed weights; see max_update_rank) updated in place. Throws InputError when K is not
  // positive definite, which happens when some connected part of the template has no vertex with a
  // positive weight.
  void Factorize(double ks, double kb, double kc, const Eigen::VectorXd& weights);
  // Factorize(), except that with CHOLMOD, when a factor exists and the coefficients differ from
  // its own by at most reuse.max_ratio (each of ks, kb, kc), K takes the new coefficients and
  // weights and the factor stays, to precondition reuse.cg_steps conjugate-gradient steps in
  // every Solve() until the next Factorize() or Precondition() (see the file comment). Returns
  // whether it kept an older factor. The same throws as Factorize().
  bool Precondition(double ks, double kb, double kc, const Eigen::VectorXd& weights,
                    const FactorReuse& reuse);
  // Whether Precondition() with these coefficients would keep the current factor now (false when
  // a factorisation of them ahead is pending: that one is taken).
  bool KeepsFactor(double ks, double kb, double kc, const FactorReuse& reuse) const;

  // Factorises K for these coefficients and weights ahead of the Factorize() or Precondition()
  // that will ask for them (CHOLMOD, after the first Factorize(); otherwise nothing happens): on
  // another thread when MaxThreads() > 1, returning at once while the current factor keeps
  // serving Solve(), and right away otherwise (the same arithmetic, so results do not depend on
  // the cores). The next Factorize() or Precondition() with the same ks, kb and kc takes it over
  // (waiting for it if needed) and updates it to its own weights, or refactorises when too many
  // of them differ (max_update_rank); results equal a factorisation made then up to rounding.
  // The shell fit factorises a stage this way during the one before it (FitSession). A request
  // for other coefficients replaces a pending one; the object then holds one extra factor and
  // one extra copy of K (~30 MB on the ICT template).
  void FactorizeAhead(double ks, double kb, double kc, const Eigen::VectorXd& weights);

  // Minimiser of E for the current factorisation. targets: #V by k (rows of zero weight are
  // ignored), caller's units. initial_guess (#V by k; may be null except after a Precondition()
  // that kept a factor) seeds conjugate gradients. Returns #V by k; after a Precondition() that
  // kept a factor, the guess improved by its CG steps.
  Eigen::MatrixXd Solve(const Eigen::MatrixXd& targets,
                        const Eigen::MatrixXd* initial_guess = nullptr) const;

  // E(d) with the current coefficients and weights (d, targets: #V by k, caller's units; the
  // energy is in those units squared), split into its shell and fit parts.
  struct EnergyTerms {
    double shell = 0.0;
    double fit = 0.0;
    double total() const { return shell + fit; }
  };
  EnergyTerms Energy(const Eigen::MatrixXd& d, const Eigen::MatrixXd& targets) const;
  // The shell part alone for any coefficients (no factorisation needed): ||A d||^2 (paper) or
  // ks d'(-C)d + kb d'CM^-1Cd (variational). d: #V by k, caller's units.
  double ShellEnergyAt(const Eigen::MatrixXd& d, double ks, double kb) const;

  // Conjugate-gradient iterations of the last Solve() (sum over columns); 0 for factorisations.
  int last_cg_iterations() const;
  // Numeric factorisations, low-rank updates and Precondition() calls that kept a factor so far.
  int num_factorizations() const;
  // Of num_factorizations(), those made by FactorizeAhead(), and their seconds on whichever
  // thread made them (factorization_seconds() has only this thread's: the wait for them).
  int num_factorizations_ahead() const;
  double factorization_ahead_seconds() const;
  int num_reuses() const;
  int num_updates() const;
  // Wall seconds spent so far in numeric factorisations (with refilling K's values), in low-rank
  // updates of the factor, and in Solve() (triangular solves, or CG iterations), for the
  // benchmarks' time split.
  double factorization_seconds() const;
  double update_seconds() const;
  double solve_seconds() const;

  const ShellOperators& operators() const { return operators_; }
  const ShellSystemOptions& options() const { return options_; }
  int num_vertices() const { return static_cast<int>(operators_.mass.size()); }
  // Non-zeros of K (full symmetric storage).
  int matrix_nonzeros() const;
  // The shell operator A = -ks L + kb L^2 of the paper energy for given coefficients, #V by #V
  // (the Ceres twin builds one residual per row from it).
  Eigen::SparseMatrix<double, Eigen::RowMajor> PaperOperator(double ks, double kb) const;

 private:
  // K's values for these coefficients and weights (checked), without factorising.
  void SetMatrix(double ks, double kb, double kc, const Eigen::VectorXd& weights);
  // Writes K's values for these coefficients and weights into `matrix` (K's pattern).
  void FillMatrix(double ks, double kb, double kc, const Eigen::VectorXd& weights,
                  Eigen::SparseMatrix<double>* matrix) const;
  // A factor made ahead for these coefficients becomes the factor (the wait for it returned, in
  // seconds); one of other coefficients stays pending.
  double TakeFactorAhead(double ks, double kb, double kc);
  // Solve() on a kept factor: preconditioned CG steps on K x = rhs from `guess`.
  Eigen::MatrixXd PreconditionedSteps(const Eigen::MatrixXd& rhs,
                                      const Eigen::MatrixXd& guess) const;

  struct Impl;
  ShellOperators operators_;
  ShellSystemOptions options_;
  std::unique_ptr<Impl> impl_;
};

}  // namespace facefit
