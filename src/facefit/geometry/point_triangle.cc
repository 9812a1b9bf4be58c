#include "facefit/geometry/point_triangle.h"

#include <algorithm>

namespace facefit {
namespace {

// Closest point on the segment from `a` to `b`: a + t (b - a), t in [0, 1]; t = 0 when a == b.
double ClosestOnSegment(const Eigen::Vector3d& query, const Eigen::Vector3d& a,
                        const Eigen::Vector3d& b, double* t) {
  const Eigen::Vector3d ab = b - a;
  const double length_squared = ab.squaredNorm();
  *t = length_squared > 0.0 ? std::clamp((query - a).dot(ab) / length_squared, 0.0, 1.0) : 0.0;
  return (query - (a + *t * ab)).squaredNorm();
}

// The best of the three edges: exact for a degenerate triangle, whose area is on its edges.
double ClosestOnEdges(const Eigen::Vector3d& query, const Eigen::Vector3d& a,
                      const Eigen::Vector3d& b, const Eigen::Vector3d& c,
                      Eigen::Vector3d* closest, Eigen::Vector3d* barycentric) {
  double t_ab, t_bc, t_ca;
  const double d_ab = ClosestOnSegment(query, a, b, &t_ab);
  const double d_bc = ClosestOnSegment(query, b, c, &t_bc);
  const double d_ca = ClosestOnSegment(query, c, a, &t_ca);
  if (d_ab <= d_bc && d_ab <= d_ca) {
    *barycentric = Eigen::Vector3d(1.0 - t_ab, t_ab, 0.0);
  } else if (d_bc <= d_ca) {
    *barycentric = Eigen::Vector3d(0.0, 1.0 - t_bc, t_bc);
  } else {
    *barycentric = Eigen::Vector3d(t_ca, 0.0, 1.0 - t_ca);
  }
  *closest = (*barycentric)(0) * a + (*barycentric)(1) * b + (*barycentric)(2) * c;
  return (query - *closest).squaredNorm();
}

}  // namespace

double ClosestPointOnTriangle(const Eigen::Vector3d& query, const Eigen::Vector3d& a,
                              const Eigen::Vector3d& b, const Eigen::Vector3d& c,
                              Eigen::Vector3d* closest, Eigen::Vector3d* barycentric) {
  const Eigen::Vector3d ab = b - a, ac = c - a, ap = query - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0.0 && d2 <= 0.0) {  // Vertex region of a.
    *barycentric = Eigen::Vector3d(1.0, 0.0, 0.0);
    *closest = a;
    return ap.squaredNorm();
  }
  const Eigen::Vector3d bp = query - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0.0 && d4 <= d3) {  // Vertex region of b.
    *barycentric = Eigen::Vector3d(0.0, 1.0, 0.0);
    *closest = b;
    return bp.squaredNorm();
  }
  // Each denominator below is a squared edge length or squared doubled area; one that is not
  // positive means a degenerate triangle, handled by its edges.
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0) {  // Edge region of ab.
    const double denominator = d1 - d3;
    if (!(denominator > 0.0)) return ClosestOnEdges(query, a, b, c, closest, barycentric);
    const double v = std::min(d1 / denominator, 1.0);
    *barycentric = Eigen::Vector3d(1.0 - v, v, 0.0);
    *closest = a + v * ab;
    return (query - *closest).squaredNorm();
  }
  const Eigen::Vector3d cp = query - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0.0 && d5 <= d6) {  // Vertex region of c.
    *barycentric = Eigen::Vector3d(0.0, 0.0, 1.0);
    *closest = c;
    return cp.squaredNorm();
  }
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0) {  // Edge region of ac.
    const double denominator = d2 - d6;
    if (!(denominator > 0.0)) return ClosestOnEdges(query, a, b, c, closest, barycentric);
    const double w = std::min(d2 / denominator, 1.0);
    *barycentric = Eigen::Vector3d(1.0 - w, 0.0, w);
    *closest = a + w * ac;
    return (query - *closest).squaredNorm();
  }
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0.0 && d4 - d3 >= 0.0 && d5 - d6 >= 0.0) {  // Edge region of bc.
    const double denominator = (d4 - d3) + (d5 - d6);
    if (!(denominator > 0.0)) return ClosestOnEdges(query, a, b, c, closest, barycentric);
    const double w = std::min((d4 - d3) / denominator, 1.0);
    *barycentric = Eigen::Vector3d(0.0, 1.0 - w, w);
    *closest = b + w * (c - b);
    return (query - *closest).squaredNorm();
  }
  // Face region. Rounding can leave a weight negative for a nearly degenerate triangle; the
  // closest point is then on an edge to within that rounding.
  const double denominator = va + vb + vc;
  if (!(denominator > 0.0) || va < 0.0 || vb < 0.0 || vc < 0.0) {
    return ClosestOnEdges(query, a, b, c, closest, barycentric);
  }
  const double v = vb / denominator, w = vc / denominator;
  *barycentric = Eigen::Vector3d(1.0 - v - w, v, w);
  *closest = a + v * ab + w * ac;
  return (query - *closest).squaredNorm();
}

}  // namespace facefit
