#pragma once
// Exact closest points on a triangle surface (a scan): a nanoflann k-d tree narrows the search,
// an exact point-triangle projection (point_triangle.h) decides. Positions are in the surface's
// frame and units; distances in the same units.
//
// Why the search is exact. Every triangle t gets a bounding sphere (centre c_t, radius r_t:
// every point of t is within r_t of c_t), so for a query q
//     dist(q, t) >= |q - c_t| - r_t.
// Triangles are grouped into levels by radius (powers of two of the median radius), one k-d tree
// over the sphere centres per level, with R = the level's largest radius. With U the distance to
// the best triangle found so far, a triangle of the level can only beat U if
//     |q - c_t| < U + R,
// so a k-d tree search that reports every centre within U + R (a radius that shrinks as U does;
// nanoflann prunes a node only when a lower bound of its distance exceeds it) and tests each
// reported triangle exactly misses no triangle closer than U. A level whose centres' bounding box
// is farther than U + R is skipped. The bounds get a relative slack of 1e-9, far above rounding.
// The levels keep a few large or skinny triangles from widening the search around the many
// small ones: a mix of triangle sizes costs little. Queries that move a little from one call to
// the next (a fit's iterations) are answered from short lists kept per query (NearbyTriangles),
// exact by the same bound.
//
// Thread safety: const methods may be called concurrently.

#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <vector>

#include "facefit/mesh/mesh.h"

namespace facefit {

// A closest point counts as on an edge (vertex) when the barycentric weight of the opposite corner
// is at most this (of the vertex at least 1 minus this). The exact projection gives weights of
// exactly 0 and 1 for points projected onto an edge or a vertex, so this only absorbs rounding.
constexpr double kBoundaryBarycentricTolerance = 1e-10;

struct SurfacePoint {
  Eigen::Vector3d point = Eigen::Vector3d::Zero();        // Closest point on the surface.
  int triangle = -1;                                      // Triangle it lies on.
  Eigen::Vector3d barycentric = Eigen::Vector3d::Zero();  // Of `point` in `triangle`.
  double distance = 0.0;                                  // |query - point|.
  // Unit, interpolated from vertex normals with `barycentric`; the face normal where the
  // interpolation cancels out.
  Eigen::Vector3d normal = Eigen::Vector3d::Zero();
  // The point lies on a boundary edge (an edge of `triangle` used by no other triangle) or at a
  // boundary vertex, within kBoundaryBarycentricTolerance.
  bool on_boundary = false;
};

class SurfaceIndex;

// What SurfaceIndex::ClosestAll(queries, nearby) keeps per query between calls. A call that
// searches the tree for a query at q also lists the triangles nearest q, up to kCapacity of them
// by their bounding-sphere lower bound |q - c_t| - r_t, with `reach`: a bound below every
// unlisted triangle's distance from q. At a later call the query sits at q' = q + delta; the
// distance to a triangle is 1-Lipschitz, so every unlisted triangle is at least reach - |delta|
// from q', and the best listed triangle, when closer than that, is the exact answer. Otherwise
// the query searches the tree again and relists. The lists are tested in the order of their lower
// bounds, which move by at most |delta| too, so a test stops after the first few triangles.
class NearbyTriangles {
 public:
  // Most triangles listed per query: their lower bounds grow with the list, so a longer list
  // reaches farther (fewer searches) at the price of memory (8 bytes a triangle).
  static constexpr int kCapacity = 32;

  // Answers taken from the lists and answers that searched the tree, over all calls so far.
  long num_listed_answers() const { return num_listed_answers_; }
  long num_searches() const { return num_searches_; }

 private:
  friend class SurfaceIndex;
  struct Query {
    Eigen::Vector3d origin = Eigen::Vector3d::Zero();  // Where the list was made.
    double reach = 0.0;     // Every unlisted triangle is farther than this from `origin`.
    int triangle = -1;      // The last answer's triangle, the next search's hint (-1: none).
    int count = 0;          // Listed triangles.
  };
  // A listed triangle: its lower bound at the query's `origin` (rounded down to a float, so that
  // a query's first few fill one cache line) and its place in the index.
  struct Listed {
    float lower_bound = 0.0f;
    std::uint32_t slot = 0;
  };
  std::vector<Query> queries_;
  std::vector<Listed> listed_;  // kCapacity per query, ascending lower bound.
  std::vector<int> order_;      // Spatial order of the queries, from the first call.
  const SurfaceIndex* index_ = nullptr;  // The index the lists point into.
  long num_listed_answers_ = 0;
  long num_searches_ = 0;
};

class SurfaceIndex {
 public:
  // Indexes `mesh` (positions and triangles; its vertex normals when present, else area-weighted
  // ones). Copies what it needs: `mesh` may go away afterwards. Throws InputError for a mesh with
  // no triangle. Build time is O(#F log #F).
  explicit SurfaceIndex(const Mesh& mesh);
  ~SurfaceIndex();
  SurfaceIndex(SurfaceIndex&&) noexcept;
  SurfaceIndex& operator=(SurfaceIndex&&) noexcept;

  // Exact: the same distance as a brute-force search over every triangle. `query` must be finite.
  // No allocation per query. `hint` (a triangle index, or -1 for none) only makes the search
  // faster when it is near the answer, such as the query's closest triangle before it moved a
  // little: its distance bounds the search from the start. A tie with the hint keeps the hint.
  SurfacePoint Closest(const Eigen::Vector3d& query, int hint = -1) const;
  // Closest() for every row of `queries` (#Q by 3), spread over all cores. Size #Q.
  std::vector<SurfacePoint> ClosestAll(const Points& queries) const;
  // The same for queries that move a little from one call to the next (a fit's template
  // vertices between iterations): `nearby` keeps what the last call learnt about each query (see
  // NearbyTriangles) and answers most of them without a tree search; the answers are as exact as
  // Closest()'s. `nearby` starts empty, and starts over when #Q or the index changes.
  std::vector<SurfacePoint> ClosestAll(const Points& queries, NearbyTriangles* nearby) const;

  // Nearest vertex only (no surface projection), over all vertices (referenced or not); sets
  // *squared_distance when given.
  int NearestVertex(const Eigen::Vector3d& query, double* squared_distance = nullptr) const;
  // NearestVertex() for every row of `queries` (#Q by 3), spread over all cores. Size #Q.
  std::vector<int> NearestVertexAll(const Points& queries) const;

  const Points& positions() const;          // #V by 3.
  const Triangles& triangles() const;       // #F by 3.
  const Points& vertex_normals() const;     // #V by 3.
  const std::vector<bool>& boundary_vertices() const;  // Size #V.

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace facefit
