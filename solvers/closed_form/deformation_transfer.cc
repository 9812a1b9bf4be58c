#include "solvers/closed_form/deformation_transfer.h"

#include <glog/logging.h>

#include <Eigen/CholmodSupport>
#include <Eigen/Sparse>
#include <algorithm>
#include <cmath>
#include <string>

#include "facefit/geometry/deformation_gradient.h"
#include "facefit/mesh/topology.h"
#include "facefit/util/errors.h"
#include "facefit/util/stopwatch.h"
#include "solvers/closed_form/umeyama.h"

namespace facefit {
namespace {

using Operator = Eigen::Matrix<double, 4, 3>;

Eigen::Vector3d Row(const Points& points, int i) { return points.row(i).transpose(); }

// D of the header: the frame [p2 - p1, p3 - p1, q - p1] is X D for X = [p1 p2 p3 q].
Operator FrameDifferences() {
  Operator d;
  d << -1, -1, -1, 1, 0, 0, 0, 1, 0, 0, 0, 1;
  return d;
}

// V~ of triangle t on the expression. A collapsed expression triangle has no fourth vertex;
// its frame keeps the two edges and drops the normal part (the gradient flattens the triangle,
// as the expression does).
Eigen::Matrix3d ExpressionFrame(const Points& expression, const Eigen::Vector3i& t) {
  Eigen::Matrix3d frame;
  frame.col(0) = Row(expression, t(1)) - Row(expression, t(0));
  frame.col(1) = Row(expression, t(2)) - Row(expression, t(0));
  const Eigen::Vector3d n = frame.col(0).cross(frame.col(1));
  const double length = n.norm();
  frame.col(2) = length > 0.0 ? Eigen::Vector3d(n / std::sqrt(length)) : Eigen::Vector3d::Zero();
  return frame;
}

}  // namespace

void DeformationTransferOptions::Check() const {
  if (!(min_triangle_quality >= 0.0 && min_triangle_quality < 0.5)) {
    ThrowExpected("DeformationTransferOptions.min_triangle_quality", "a value in [0, 0.5)",
                  std::to_string(min_triangle_quality));
  }
}

TransferTerms MakeTransferTerms(const Mesh& source_neutral, const Mesh& target,
                                const DeformationTransferOptions& options) {
  options.Check();
  CHECK_EQ(source_neutral.num_vertices(), target.num_vertices());
  CHECK(source_neutral.triangles == target.triangles) << "source and target topology differ";
  TransferTerms terms;
  terms.num_vertices = target.num_vertices();
  terms.triangles = target.triangles;
  const Operator d = FrameDifferences();
  for (int j = 0; j < target.num_triangles(); ++j) {
    const Eigen::Vector3i t = target.triangles.row(j).transpose();
    Eigen::Vector3d s[3], p[3];
    for (int k = 0; k < 3; ++k) {
      s[k] = Row(source_neutral.positions, t(k));
      p[k] = Row(target.positions, t(k));
    }
    const double quality =
        std::min(TriangleShapeQuality(s[0], s[1], s[2]), TriangleShapeQuality(p[0], p[1], p[2]));
    if (!(quality >= options.min_triangle_quality && quality > 0.0)) continue;
    terms.kept.push_back(j);
    terms.operators.push_back(d * TriangleFrame(p[0], p[1], p[2]).inverse());
    terms.weights.push_back(options.area_weighted ? 0.5 * (p[1] - p[0]).cross(p[2] - p[0]).norm()
                                                  : 1.0);
    terms.source_inverse_frames.push_back(TriangleFrame(s[0], s[1], s[2]).inverse());
  }
  if (terms.kept.empty()) {
    ThrowExpected("target", "at least one triangle of positive area (on it and on the source)",
                  "none");
  }

  Triangles kept(terms.kept.size(), 3);
  for (size_t k = 0; k < terms.kept.size(); ++k) kept.row(k) = target.triangles.row(terms.kept[k]);
  int count = 0;
  const Eigen::VectorXi labels = ConnectedComponents(kept, terms.num_vertices, &count);
  std::vector<char> touched(terms.num_vertices, 0);
  for (int k = 0; k < kept.rows(); ++k) {
    for (int c = 0; c < 3; ++c) touched[kept(k, c)] = 1;
  }
  std::vector<int> relabel(count, -1);
  terms.component = Eigen::VectorXi::Constant(terms.num_vertices, -1);
  for (int i = 0; i < terms.num_vertices; ++i) {
    if (!touched[i]) continue;
    int& label = relabel[labels(i)];
    if (label < 0) {
      label = terms.num_components++;
      terms.anchors.push_back(i);
    }
    terms.component(i) = label;
  }

  // The frame change from the vertices the energy sees (a vertex no kept triangle touches
  // follows the rest, and must not tilt it).
  Eigen::VectorXd touched_weights(terms.num_vertices);
  for (int i = 0; i < terms.num_vertices; ++i) touched_weights(i) = touched[i] ? 1.0 : 0.0;
  if (!EstimateSimilarityPointToPoint(source_neutral.positions, target.positions, touched_weights,
                                      ScaleBounds(), /*estimate_scale=*/true,
                                      &terms.target_from_source)) {
    ThrowExpected("target", "vertices spanning a surface (a similarity from the source)",
                  "coincident or collinear vertices");
  }
  return terms;
}

std::vector<Eigen::Matrix3d> TargetGradients(const TransferTerms& terms,
                                             const Points& source_neutral,
                                             const Points& source_expression) {
  CHECK_EQ(source_expression.rows(), terms.num_vertices);
  CHECK_EQ(source_neutral.rows(), terms.num_vertices);
  const Eigen::Matrix3d& r = terms.target_from_source.rotation;
  std::vector<Eigen::Matrix3d> gradients(terms.kept.size());
  for (size_t k = 0; k < terms.kept.size(); ++k) {
    const Eigen::Vector3i t = terms.triangles.row(terms.kept[k]).transpose();
    gradients[k] = r * ExpressionFrame(source_expression, t) * terms.source_inverse_frames[k] *
                   r.transpose();
  }
  return gradients;
}

double TransferEnergy(const TransferTerms& terms, const std::vector<Eigen::Matrix3d>& gradients,
                      const Points& vertices, const Points& fourth_points) {
  CHECK_EQ(gradients.size(), terms.kept.size());
  CHECK_EQ(fourth_points.rows(), static_cast<Eigen::Index>(terms.kept.size()));
  double energy = 0.0;
  for (size_t k = 0; k < terms.kept.size(); ++k) {
    const Eigen::Vector3i t = terms.triangles.row(terms.kept[k]).transpose();
    Eigen::Matrix<double, 3, 4> x;
    for (int c = 0; c < 3; ++c) x.col(c) = Row(vertices, t(c));
    x.col(3) = Row(fourth_points, static_cast<int>(k));
    energy += terms.weights[k] * (x * terms.operators[k] - gradients[k]).squaredNorm();
  }
  return energy;
}

void PlaceComponents(const TransferTerms& terms, const Points& target,
                     const Points& source_neutral, const Points& source_expression,
                     Points* vertices) {
  const Sim3& sim = terms.target_from_source;
  const Eigen::Matrix3d linear = sim.scale * sim.rotation;
  const int n = terms.num_components;
  Eigen::MatrixXd goal = Eigen::MatrixXd::Zero(n, 3);  // Target centroid + its source motion.
  Eigen::MatrixXd current = Eigen::MatrixXd::Zero(n, 3);
  Eigen::VectorXd count = Eigen::VectorXd::Zero(n);
  for (int i = 0; i < terms.num_vertices; ++i) {
    const Eigen::Vector3d motion = linear * (Row(source_expression, i) - Row(source_neutral, i));
    const int c = terms.component(i);
    if (c < 0) {
      vertices->row(i) = target.row(i) + motion.transpose();
      continue;
    }
    goal.row(c) += target.row(i) + motion.transpose();
    current.row(c) += vertices->row(i);
    count(c) += 1.0;
  }
  for (int i = 0; i < terms.num_vertices; ++i) {
    const int c = terms.component(i);
    if (c >= 0) vertices->row(i) += (goal.row(c) - current.row(c)) / count(c);
  }
}

// The fourth point q_j appears in triangle j's term only, so it is eliminated locally (Schur
// complement of its 4 by 4 block) and K is left on the vertices: a third of the unknowns.
// With the block [A a; a' alpha] (vertices, q) and right side [b; beta'], the reduced block is
// A - a a' / alpha, the reduced right side b - a beta' / alpha, and q = (beta' - a' x) / alpha.
struct DeformationTransfer::Solver {
  std::vector<int> unknown;  // Per vertex; -1 for an anchor or an untouched vertex.
  int num_unknowns = 0;
  std::vector<Eigen::Matrix3d> reduced;   // Per kept triangle: A - a a' / alpha.
  std::vector<Eigen::Vector3d> coupling;  // a / alpha.
  std::vector<double> alpha;
  // The right side of triangle j is w G_j M_j' = H_j V~_j' R' with H_j = w G_j R V_j^-T (V_j
  // the source neutral's frame, V~_j the expression's): per expression only V~_j is new, and R'
  // applies once to the assembled right side. Stored reduced: Hr_j = H_top - a H_q / alpha
  // (3 by 3) and H_q (1 by 3, the fourth point's row).
  std::vector<Eigen::Matrix3d> reduced_rhs_operator;
  std::vector<Eigen::RowVector3d> fourth_rhs_operator;
  Eigen::MatrixXd anchor_rhs;  // The anchors' columns of K times their held positions.
  Eigen::SparseMatrix<double> matrix;  // Lower triangle, as factorised.
  Eigen::CholmodSimplicialLLT<Eigen::SparseMatrix<double>> factor;
};

DeformationTransfer::DeformationTransfer(const Mesh& source_neutral, const Mesh& target,
                                         const DeformationTransferOptions& options)
    : source_neutral_(source_neutral.positions), target_(target.positions),
      solver_(std::make_unique<Solver>()) {
  const Stopwatch stopwatch;
  terms_ = MakeTransferTerms(source_neutral, target, options);
  const int num_vertices = terms_.num_vertices;
  const int num_kept = static_cast<int>(terms_.kept.size());
  std::vector<int>& unknown = solver_->unknown;
  unknown.assign(num_vertices, -1);
  std::vector<char> anchored(num_vertices, 0);
  for (const int a : terms_.anchors) anchored[a] = 1;
  for (int i = 0; i < num_vertices; ++i) {
    if (terms_.component(i) >= 0 && !anchored[i]) unknown[i] = solver_->num_unknowns++;
  }

  std::vector<Eigen::Triplet<double>> entries;
  entries.reserve(9 * num_kept);
  solver_->reduced.resize(num_kept);
  solver_->coupling.resize(num_kept);
  solver_->alpha.resize(num_kept);
  solver_->reduced_rhs_operator.resize(num_kept);
  solver_->fourth_rhs_operator.resize(num_kept);
  solver_->anchor_rhs = Eigen::MatrixXd::Zero(solver_->num_unknowns, 3);
  const Eigen::Matrix3d& rotation = terms_.target_from_source.rotation;
  for (int k = 0; k < num_kept; ++k) {
    const Eigen::Matrix4d block =
        terms_.weights[k] * terms_.operators[k] * terms_.operators[k].transpose();
    const double alpha = block(3, 3);
    solver_->alpha[k] = alpha;
    solver_->coupling[k] = block.block<3, 1>(0, 3) / alpha;
    solver_->reduced[k] =
        block.topLeftCorner<3, 3>() - block.block<3, 1>(0, 3) * solver_->coupling[k].transpose();
    const Operator h = terms_.weights[k] * terms_.operators[k] * rotation *
                       terms_.source_inverse_frames[k].transpose();
    solver_->fourth_rhs_operator[k] = h.row(3);
    solver_->reduced_rhs_operator[k] = h.topRows<3>() - solver_->coupling[k] * h.row(3);
    const Eigen::Vector3i t = terms_.triangles.row(terms_.kept[k]).transpose();
    for (int a = 0; a < 3; ++a) {
      const int row = unknown[t(a)];
      if (row < 0) continue;
      for (int b = 0; b < 3; ++b) {
        const int col = unknown[t(b)];
        if (col < 0) {
          solver_->anchor_rhs.row(row) += solver_->reduced[k](a, b) * target_.row(t(b));
        } else if (row >= col) {
          entries.emplace_back(row, col, solver_->reduced[k](a, b));
        }
      }
    }
  }
  solver_->matrix.resize(solver_->num_unknowns, solver_->num_unknowns);
  solver_->matrix.setFromTriplets(entries.begin(), entries.end());
  solver_->factor.compute(solver_->matrix);
  // Every component is connected and has its anchor held, so K is positive definite; failure
  // here means a bug, not bad input.
  CHECK(solver_->factor.info() == Eigen::Success) << "deformation transfer matrix not positive definite";
  setup_seconds_ = stopwatch.Seconds();
}

DeformationTransfer::~DeformationTransfer() = default;

Eigen::MatrixXd DeformationTransfer::RightSide(const Points& source_expression,
                                               std::vector<Eigen::Matrix3d>* frames) const {
  CHECK_EQ(source_expression.rows(), terms_.num_vertices);
  const std::vector<int>& unknown = solver_->unknown;
  const size_t num_kept = terms_.kept.size();
  if (frames != nullptr) frames->resize(num_kept);
  Points assembled = Points::Zero(solver_->num_unknowns, 3);  // Row-major: rows are scattered.
  for (size_t k = 0; k < num_kept; ++k) {
    const Eigen::Vector3i t = terms_.triangles.row(terms_.kept[k]).transpose();
    const Eigen::Matrix3d frame = ExpressionFrame(source_expression, t).transpose();  // V~'.
    if (frames != nullptr) (*frames)[k] = frame;
    const Eigen::Matrix3d local = solver_->reduced_rhs_operator[k] * frame;
    for (int a = 0; a < 3; ++a) {
      const int row = unknown[t(a)];
      if (row >= 0) assembled.row(row) += local.row(a);
    }
  }
  return assembled * terms_.target_from_source.rotation.transpose() - solver_->anchor_rhs;
}

Points DeformationTransfer::Place(const Points& source_expression,
                                  const Eigen::Ref<const Eigen::MatrixXd>& solution) const {
  Points vertices = target_;
  for (int i = 0; i < terms_.num_vertices; ++i) {
    if (solver_->unknown[i] >= 0) vertices.row(i) = solution.row(solver_->unknown[i]);
  }
  PlaceComponents(terms_, target_, source_neutral_, source_expression, &vertices);
  return vertices;
}

Points DeformationTransfer::Transfer(const Points& source_expression,
                                     Points* fourth_points) const {
  std::vector<Eigen::Matrix3d> frames;
  const Eigen::MatrixXd rhs =
      RightSide(source_expression, fourth_points != nullptr ? &frames : nullptr);
  const Points vertices = Place(source_expression, solver_->factor.solve(rhs));
  if (fourth_points != nullptr) {
    // q = (beta' - a' x) / alpha with beta' = H_q V~' R'. The entries of a and alpha sum to
    // zero (K's rows do), so q follows its component's translation.
    const size_t num_kept = terms_.kept.size();
    fourth_points->resize(num_kept, 3);
    for (size_t k = 0; k < num_kept; ++k) {
      const Eigen::Vector3i t = terms_.triangles.row(terms_.kept[k]).transpose();
      const Eigen::RowVector3d beta = solver_->fourth_rhs_operator[k] * frames[k] *
                                      terms_.target_from_source.rotation.transpose();
      Eigen::RowVector3d q = beta / solver_->alpha[k];
      for (int a = 0; a < 3; ++a) q -= solver_->coupling[k](a) * vertices.row(t(a));
      fourth_points->row(k) = q;
    }
  }
  return vertices;
}

std::vector<Points> DeformationTransfer::TransferAll(
    const std::vector<Points>& source_expressions) const {
  // One solve with 3 columns per expression: the factor is read once for all of them.
  const int count = static_cast<int>(source_expressions.size());
  Eigen::MatrixXd rhs(solver_->num_unknowns, 3 * count);
  for (int e = 0; e < count; ++e) rhs.middleCols<3>(3 * e) = RightSide(source_expressions[e], nullptr);
  const Eigen::MatrixXd solution = solver_->factor.solve(rhs);
  std::vector<Points> out;
  out.reserve(count);
  for (int e = 0; e < count; ++e) {
    out.push_back(Place(source_expressions[e], solution.middleCols<3>(3 * e)));
  }
  return out;
}

}  // namespace facefit
