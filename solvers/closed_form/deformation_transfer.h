#pragma once
// Deformation transfer (Sumner & Popovic 2004; method.md section 4): carry an expression made for
// a source neutral onto a target of the same topology (a fitted face), as one sparse
// least-squares system factorised once per target and solved for every expression.
//
// Unknowns: the target's vertices x_i and one fourth point q_j per triangle (geometry/
// deformation_gradient.h). Each kept triangle j has its target frame W_j (on the target neutral)
// and its source gradient S_j = V~_j V_j^-1 (source expression over source neutral). With
// R the rotation of the least-squares similarity from the source neutral to the target (both
// frames may differ: a fit lives in its scan's frame and units), the energy is
//
//   E(x, q) = sum_j w_j || [x_j2 - x_j1, x_j3 - x_j1, q_j - x_j1] W_j^-1 - R S_j R' ||_F^2
//           = sum_j w_j || X_j G_j - M_j ||_F^2,   G_j = D W_j^-1 (4 by 3),  M_j = R S_j R',
//
// X_j = [x_j1 x_j2 x_j3 q_j] (3 by 4), D = [-1 -1 -1; 1 0 0; 0 1 0; 0 0 1]. The normal equations
// K u = B, K = sum_j w_j G_j G_j' (scattered, one 4 by 4 block per triangle), B = sum_j w_j G_j
// M_j', share K across the three coordinates and across expressions: only B changes.
//
// Gauge: E is blind to translating a connected component (the columns of D sum to zero). One
// vertex per component is held at its neutral position while solving, and the component is then
// translated so that its centroid moves as the source's did (scaled and turned by the source to
// target similarity). That is exactly the minimiser of E with the centroid constraint, so no
// expression drifts and the source's own rigid motion of a component (an eyeball, the jaw) comes
// along. Triangles below the shape quality bound on the source or the target are left out (a
// sliver's frame is near-singular, its gradient noise); a vertex no kept triangle touches takes
// the source's displacement, scaled and turned. Area weights (the default) make E the
// discretised integral of |T - S|^2, so tiny triangles weigh what they cover.
//
// Exactness: onto the source neutral itself (or any similarity of it), E = 0 is reached by the
// similarity of the source expression, which the gauge reproduces; what is left is round-off
// (bench-transfer: 4e-14 of the diagonal on ICT's template, 3e-12 after scaling by 1e-3).
#include <Eigen/Core>
#include <memory>
#include <vector>

#include "facefit/geometry/sim3.h"
#include "facefit/mesh/mesh.h"

namespace facefit {

struct DeformationTransferOptions {
  // Triangles whose shape quality (geometry/deformation_gradient.h: |e1 x e2| / longest edge^2,
  // 0.87 for an equilateral) is below this on the source neutral or the target are left out of
  // the energy. Default 1e-6 (frames conditioned worse than ~1e6 carry no gradient). In [0, 0.5).
  double min_triangle_quality = 1e-6;
  // Weigh each triangle's term by its area on the target (true; the continuous energy) or by 1
  // (false; Sumner and Popovic's sum). Default true.
  bool area_weighted = true;

  // Throws InputError naming the field when a value is out of range.
  void Check() const;
};

// The energy of the file comment, built once per (source neutral, target) pair; both solver
// paths (this closed form and solvers/ceres/transfer_problem.h) minimise exactly this.
struct TransferTerms {
  int num_vertices = 0;
  Triangles triangles;      // The shared triangle list (#F by 3).
  std::vector<int> kept;    // Indices into `triangles` of the terms of E.
  // Per kept triangle: G_j (4 by 3), w_j, and V_j^-1 of the source neutral.
  std::vector<Eigen::Matrix<double, 4, 3>> operators;
  std::vector<double> weights;
  std::vector<Eigen::Matrix3d> source_inverse_frames;
  // Least-squares similarity from the source neutral's touched vertices to the target's.
  Sim3 target_from_source;
  // Per vertex: its component over the kept triangles, or -1 when no kept triangle touches it.
  Eigen::VectorXi component;
  int num_components = 0;
  std::vector<int> anchors;  // The held vertex of each component (its lowest index).
};

// Builds the terms. `source_neutral` and `target` have the same #V and triangle list (the
// caller checks; here a CHECK).
TransferTerms MakeTransferTerms(const Mesh& source_neutral, const Mesh& target,
                                const DeformationTransferOptions& options);

// M_j = R S_j R' for every kept triangle: the source's gradients in the target's frame.
// `source_neutral` / `source_expression`: #V by 3, the source's frame and units.
std::vector<Eigen::Matrix3d> TargetGradients(const TransferTerms& terms,
                                             const Points& source_neutral,
                                             const Points& source_expression);

// E(x, q) for vertices x (#V by 3) and fourth points q (#kept by 3).
double TransferEnergy(const TransferTerms& terms, const std::vector<Eigen::Matrix3d>& gradients,
                      const Points& vertices, const Points& fourth_points);

// The gauge of the file comment, applied to a minimiser `vertices` (#V by 3) found with the
// anchors held anywhere: translates every component onto its centroid target and gives the
// untouched vertices the source's displacement. `target`: the target neutral (#V by 3).
void PlaceComponents(const TransferTerms& terms, const Points& target,
                     const Points& source_neutral, const Points& source_expression,
                     Points* vertices);

class DeformationTransfer {
 public:
  // Builds the terms and factorises K (CHOLMOD's simplicial Cholesky: for three right-hand
  // sides on a 9.4k-vertex K it solves faster than the supernodal one).
  DeformationTransfer(const Mesh& source_neutral, const Mesh& target,
                      const DeformationTransferOptions& options = DeformationTransferOptions());
  ~DeformationTransfer();
  DeformationTransfer(const DeformationTransfer&) = delete;
  DeformationTransfer& operator=(const DeformationTransfer&) = delete;

  // The target wearing `source_expression` (#V by 3, the source neutral's frame and units), in
  // the target's frame and units. `fourth_points` (optional) receives q (#kept by 3).
  Points Transfer(const Points& source_expression, Points* fourth_points = nullptr) const;

  // Every expression at once (as Transfer of each, one multi-column solve: faster per
  // expression).
  std::vector<Points> TransferAll(const std::vector<Points>& source_expressions) const;

  const TransferTerms& terms() const { return terms_; }
  double setup_seconds() const { return setup_seconds_; }  // Terms, assembly, factorisation.

 private:
  struct Solver;
  // K's right side for one expression (#unknowns by 3); `frames` (optional) receives V~_j'.
  Eigen::MatrixXd RightSide(const Points& source_expression,
                            std::vector<Eigen::Matrix3d>* frames) const;
  // The vertices from a solution (#unknowns by 3), the gauge applied.
  Points Place(const Points& source_expression,
               const Eigen::Ref<const Eigen::MatrixXd>& solution) const;

  TransferTerms terms_;
  Points source_neutral_;
  Points target_;
  std::unique_ptr<Solver> solver_;
  double setup_seconds_ = 0.0;
};

}  // namespace facefit
