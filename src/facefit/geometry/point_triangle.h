#pragma once
// Exact closest point on one triangle (Ericson, Real-Time Collision Detection, section 5.1.5):
// the query is classified into the Voronoi region of a vertex, an edge or the face by signs of
// dot products, and projected there. Positions in any unit.

#include <Eigen/Core>

namespace facefit {

// Closest point to `query` on the triangle (a, b, c). Sets *closest and *barycentric (weights of
// a, b, c: each in [0, 1], summing to 1; exactly 0 on the edge or vertex regions). Returns the
// squared distance |query - closest|^2. Degenerate triangles (collinear or coincident corners)
// are handled as the union of their three edges.
double ClosestPointOnTriangle(const Eigen::Vector3d& query, const Eigen::Vector3d& a,
                              const Eigen::Vector3d& b, const Eigen::Vector3d& c,
                              Eigen::Vector3d* closest, Eigen::Vector3d* barycentric);

}  // namespace facefit
