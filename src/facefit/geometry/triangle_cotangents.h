#pragma once
// Per-triangle cotangents shared by the cotangent and mass matrices.

#include <Eigen/Core>

#include "facefit/mesh/mesh.h"

namespace facefit {

// Corner dot products and doubled area of triangle f, the pieces every cotangent formula needs.
struct TriangleCorners {
  Eigen::Vector3d dot;            // dot(k): (p_{k+1} - p_k) . (p_{k+2} - p_k), the angle at k.
  Eigen::Vector3d squared_edge;   // squared_edge(k): |p_{k+2} - p_{k+1}|^2, edge opposite k.
  double double_area = 0.0;       // |(p1 - p0) x (p2 - p0)|.
};
TriangleCorners MeasureTriangle(const Points& positions, const Triangles& triangles, int f);

// Smallest doubled area, relative to the sum of squared edge lengths, used as the common
// cotangent denominator. Below it a triangle is treated as this flat (angles of about 1e-6 rad),
// so its cotangents stay finite (|cot| <= ~1e6). Using ONE denominator for all three corners
// keeps cot_a cot_b + cot_b cot_c + cot_c cot_a >= 0, i.e. the triangle's contribution to the
// cotangent matrix stays negative semi-definite even when clamped.
constexpr double kMinRelativeDoubleArea = 1e-6;

// cot of the angle at each corner of triangle f: dot(k) / max(2A, kMinRelativeDoubleArea * sum
// of squared edges); all zero for a triangle collapsed to a point. Dimensionless (scale-free).
Eigen::Vector3d TriangleCotangents(const Points& positions, const Triangles& triangles, int f);

}  // namespace facefit
