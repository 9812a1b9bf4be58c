#include "facefit/geometry/closest_point.h"

#include <glog/logging.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <map>
#include <memory>
#include <nanoflann.hpp>
#include <thread>
#include <utility>
#include <vector>

#include "facefit/geometry/point_triangle.h"
#include "facefit/mesh/normals.h"
#include "facefit/mesh/topology.h"
#include "facefit/util/errors.h"
#include "facefit/util/parallel.h"

namespace facefit {
namespace {

// nanoflann view of a packed x, y, z array.
struct PackedPoints {
  std::vector<double> xyz;
  size_t kdtree_get_point_count() const { return xyz.size() / 3; }
  double kdtree_get_pt(size_t i, size_t dim) const { return xyz[3 * i + dim]; }
  template <class BoundingBox>
  bool kdtree_get_bbox(BoundingBox&) const {
    return false;
  }
};

using KdTree = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<double, PackedPoints>,
                                                   PackedPoints, 3, std::uint32_t>;

// Points per k-d tree leaf: larger than nanoflann's default of 10, as leaves are contiguous in
// memory (StoreInTreeOrder) while every tree level costs a cache miss.
constexpr int kLeafSize = 16;

// Relative slack on every pruning bound, far above the rounding of the squared distances the
// k-d tree compares (a few ulps) so that rounding can never prune the true closest triangle.
constexpr double kBoundSlack = 1e-9;

// Triangles whose bounding-sphere radius is within a factor of 2 of each other share a level.
struct Level {
  PackedPoints centres;               // Bounding-sphere centres.
  // All per-triangle arrays are in the tree's order (StoreInTreeOrder).
  std::vector<double> radii;          // Bounding-sphere radii, inflated by kBoundSlack.
  std::vector<double> corners;        // 9 per triangle: a, b, c, packed for locality.
  std::vector<int> triangles;         // Mesh triangle of every entry.
  double max_radius = 0.0;            // Largest of `radii`.
  Eigen::AlignedBox3d centre_box;     // Box of the centres, to skip a level quickly.
  std::unique_ptr<KdTree> tree;
};

// Smallest sphere around a triangle: on the longest edge's midpoint for a right or obtuse
// triangle, at the circumcentre otherwise. The radius is measured afterwards as the largest
// centre-to-corner distance, so it bounds the triangle whatever rounding did to the centre.
void BoundingSphere(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c,
                    Eigen::Vector3d* centre, double* radius) {
  const Eigen::Vector3d p[3] = {a, b, c};
  int obtuse = -1;
  for (int k = 0; k < 3; ++k) {
    if ((p[(k + 1) % 3] - p[k]).dot(p[(k + 2) % 3] - p[k]) <= 0.0) obtuse = k;
  }
  if (obtuse >= 0) {
    *centre = 0.5 * (p[(obtuse + 1) % 3] + p[(obtuse + 2) % 3]);
  } else {
    const Eigen::Vector3d ab = b - a, ac = c - a, n = ab.cross(ac);
    *centre = a + (ac.squaredNorm() * n.cross(ab) + ab.squaredNorm() * ac.cross(n)) /
                      (2.0 * n.squaredNorm());
    if (!centre->allFinite()) *centre = (a + b + c) / 3.0;
  }
  *radius = std::max({(a - *centre).norm(), (b - *centre).norm(), (c - *centre).norm()});
}

// A slot names a triangle by its level (top bits) and its place in the level's tree order.
constexpr int kSlotLevelShift = 26;
constexpr std::uint32_t kSlotPlaceMask = (1u << kSlotLevelShift) - 1;

std::uint32_t Slot(int level, size_t place) {
  return (static_cast<std::uint32_t>(level) << kSlotLevelShift) | static_cast<std::uint32_t>(place);
}

// A triangle's lower bound from the query and its slot.
using BoundedSlot = std::pair<double, std::uint32_t>;

// nanoflann result set that keeps, of the triangles whose bounding-sphere lower bound
// |q - c_t| - r_t (clamped at 0) from the query is at most `radius`, the kCapacity + 1 of the
// lowest lower bounds, over the levels it is given one after the other: a max-heap in `kept`.
// Once it is full, a triangle can only enter below the heap's top, so nanoflann need report only
// centres within that (or `radius`) plus the level's largest radius; every triangle it does not
// report, or that leaves the heap, has a lower bound of at least Reach(). `levels` are the
// index's, which the slots name.
class NearestTriangleCollector {
 public:
  NearestTriangleCollector(const Eigen::Vector3d& query, const std::vector<Level>& levels,
                           double radius, std::vector<BoundedSlot>* kept)
      : query_(query), levels_(levels), radius_(radius), kept_(kept) {
    kept_->clear();
  }

  void SetLevel(const Level* level) {
    level_ = level;
    level_index_ = static_cast<int>(level - levels_.data());
    UpdateWorst();
  }

  bool addPoint(double centre_squared_distance, std::uint32_t i) {
    const double lower_bound = std::max(0.0, std::sqrt(centre_squared_distance) - level_->radii[i]);
    if (lower_bound > Reach() || (Full() && lower_bound == Reach())) return true;
    kept_->emplace_back(lower_bound, Slot(level_index_, i));
    std::push_heap(kept_->begin(), kept_->end());
    if (kept_->size() > kHeld) {
      std::pop_heap(kept_->begin(), kept_->end());
      kept_->pop_back();
    }
    if (Full()) UpdateWorst();
    return true;
  }
  double worstDist() const { return worst_; }
  bool full() const { return true; }

  // Whether any triangle of `level` can enter the heap.
  bool LevelCanImprove(const Level& level) const {
    const double reach = (Reach() + level.max_radius) * (1.0 + kBoundSlack);
    return level.centre_box.squaredExteriorDistance(query_) <= reach * reach;
  }
  bool Full() const { return kept_->size() == kHeld; }
  // No triangle left out of the heap has a lower lower bound (the heap's top, once full).
  double Reach() const { return Full() ? kept_->front().first : radius_; }

 private:
  static constexpr size_t kHeld = NearbyTriangles::kCapacity + 1;

  void UpdateWorst() {
    const double reach = (Reach() + level_->max_radius) * (1.0 + kBoundSlack);
    worst_ = reach * reach;
  }

  const Eigen::Vector3d query_;
  const std::vector<Level>& levels_;
  const double radius_;
  std::vector<BoundedSlot>* kept_;
  const Level* level_ = nullptr;
  int level_index_ = 0;
  double worst_ = std::numeric_limits<double>::infinity();
};

// The closest of some triangles found so far.
struct BestTriangle {
  double squared = std::numeric_limits<double>::infinity();
  int triangle = -1;
  Eigen::Vector3d point = Eigen::Vector3d::Zero();
  Eigen::Vector3d barycentric = Eigen::Vector3d::Zero();
};

// nanoflann result set that does the exact search within one level (see the header for why it is
// exact). nanoflann reports every centre closer than sqrt(worstDist()); each reported triangle is
// tested exactly, and worstDist() shrinks as the best distance does.
class ClosestTriangleSearch {
 public:
  explicit ClosestTriangleSearch(const Eigen::Vector3d& query) : query_(query) {}

  // Starts from triangle f (mesh index) with corners a, b, c as the best so far: its distance
  // bounds the search from the start, and the search still finds any closer triangle.
  void Seed(int f, const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c) {
    best_squared_ = ClosestPointOnTriangle(query_, a, b, c, &best_point_, &best_barycentric_);
    best_triangle_ = f;
  }

  void SetLevel(const Level* level) {
    level_ = level;
    UpdateWorst();
  }

  bool addPoint(double centre_squared_distance, std::uint32_t i) {
    const double lower_bound = std::sqrt(centre_squared_distance) - level_->radii[i];
    if (lower_bound > 0.0 && lower_bound * lower_bound >= best_squared_) return true;
    const double* corner = &level_->corners[9 * static_cast<size_t>(i)];
    Eigen::Vector3d point, barycentric;
    const double squared = ClosestPointOnTriangle(
        query_, Eigen::Map<const Eigen::Vector3d>(corner), Eigen::Map<const Eigen::Vector3d>(corner + 3),
        Eigen::Map<const Eigen::Vector3d>(corner + 6), &point, &barycentric);
    if (squared < best_squared_) {
      best_squared_ = squared;
      best_triangle_ = level_->triangles[i];
      best_point_ = point;
      best_barycentric_ = barycentric;
      UpdateWorst();
    }
    return true;
  }
  double worstDist() const { return worst_; }
  bool full() const { return true; }

  // Whether any triangle of `level` can beat the best so far.
  bool LevelCanImprove(const Level& level) const {
    const double reach = std::sqrt(best_squared_) + level.max_radius;
    return level.centre_box.squaredExteriorDistance(query_) <= reach * reach * (1.0 + kBoundSlack);
  }

  BestTriangle Best() const {
    return {best_squared_, best_triangle_, best_point_, best_barycentric_};
  }

 private:
  void UpdateWorst() {
    if (!std::isfinite(best_squared_)) {
      worst_ = std::numeric_limits<double>::infinity();
      return;
    }
    const double reach = (std::sqrt(best_squared_) + level_->max_radius) * (1.0 + kBoundSlack);
    worst_ = reach * reach;
  }

  const Eigen::Vector3d query_;
  const Level* level_ = nullptr;
  double best_squared_ = std::numeric_limits<double>::infinity();
  double worst_ = std::numeric_limits<double>::infinity();
  int best_triangle_ = -1;
  Eigen::Vector3d best_point_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d best_barycentric_ = Eigen::Vector3d::Zero();
};

// Runs `results` (a ClosestTriangleSearch or a NearestTriangleCollector for `query`) over every
// level it can still gain from, smallest triangles first.
template <typename ResultSet>
void SearchLevels(const std::vector<Level>& levels, const Eigen::Vector3d& query,
                  ResultSet* results) {
  const nanoflann::SearchParams params(0, 0.0f, false);
  for (const Level& level : levels) {
    if (!results->LevelCanImprove(level)) continue;
    results->SetLevel(&level);
    level.tree->findNeighbors(*results, query.data(), params);
  }
}

// Spreads a 10-bit integer so that its bits land on every third bit.
std::uint32_t SpreadBits(std::uint32_t x) {
  x &= 0x3ff;
  x = (x | (x << 16)) & 0x030000ff;
  x = (x | (x << 8)) & 0x0300f00f;
  x = (x | (x << 4)) & 0x030c30c3;
  x = (x | (x << 2)) & 0x09249249;
  return x;
}

// Query indices in Morton (Z-curve) order over their bounding box. Consecutive queries then
// touch the same tree nodes and triangles, which matters because a search is bound by memory
// latency: in random order a batch runs about twice slower.
std::vector<int> SpatialOrder(const Points& queries) {
  const int count = static_cast<int>(queries.rows());
  if (count == 0) return {};
  std::vector<std::pair<std::uint32_t, int>> keyed(count);
  const Eigen::RowVector3d lo = queries.colwise().minCoeff();
  const Eigen::RowVector3d hi = queries.colwise().maxCoeff();
  const double extent = (hi - lo).maxCoeff();
  const double scale = extent > 0.0 && std::isfinite(extent) ? 1023.0 / extent : 0.0;
  for (int i = 0; i < count; ++i) {
    std::uint32_t code = 0;
    for (int d = 0; d < 3; ++d) {
      const double cell = std::clamp((queries(i, d) - lo(d)) * scale, 0.0, 1023.0);
      code |= SpreadBits(static_cast<std::uint32_t>(std::isfinite(cell) ? cell : 0.0)) << d;
    }
    keyed[i] = {code, i};
  }
  std::sort(keyed.begin(), keyed.end());
  std::vector<int> order(count);
  for (int i = 0; i < count; ++i) order[i] = keyed[i].second;
  return order;
}

// How far, in median triangle radii, a new list reaches beyond the best distance known at the
// query (its margin for later moves), and how far a query whose list fell short of its closest
// triangle moves before it lists again. Speed case, fit pairs per iteration without factorising
// ahead: 6.3, 6.4, 6.7, 6.8 ms at 1, 2, 3, 5 (longer reaches cost more to list than they save).
constexpr double kNearbyReach = 1.0;

// Below this many queries per thread, starting a thread costs more than it saves.
constexpr int kMinQueriesPerThread = 256;

// `values` (`stride` entries per item) reordered so that item p is the old item order[p].
template <typename T>
std::vector<T> Permuted(const std::vector<T>& values, const std::vector<std::uint32_t>& order,
                        int stride) {
  std::vector<T> permuted(values.size());
  for (size_t p = 0; p < order.size(); ++p) {
    std::copy_n(values.begin() + stride * static_cast<size_t>(order[p]), stride,
                permuted.begin() + stride * p);
  }
  return permuted;
}

// Queries are memory-bound: a search touches ~100 tree nodes and points scattered over megabytes.
// nanoflann's leaves cover ranges of its index array `vAcc`; storing the points in that order
// (and making vAcc the identity) puts every leaf's points, and the data stored beside them,
// contiguously in memory. Returns the old index of every point in its new place.
std::vector<std::uint32_t> StoreInTreeOrder(KdTree* tree, PackedPoints* points) {
  std::vector<std::uint32_t> order = tree->vAcc;
  points->xyz = Permuted(points->xyz, order, 3);
  for (size_t p = 0; p < tree->vAcc.size(); ++p) tree->vAcc[p] = static_cast<std::uint32_t>(p);
  return order;
}

}  // namespace

struct SurfaceIndex::Impl {
  Points positions;
  Triangles triangles;
  Points vertex_normals;
  Points face_normals;
  std::vector<bool> boundary_vertices;
  // boundary_edges(f, k): the edge of f opposite corner k has no other triangle.
  Eigen::Matrix<bool, Eigen::Dynamic, 3, Eigen::RowMajor> boundary_edges;
  std::vector<Level> levels;  // Ascending radius.
  double nearby_reach = 0.0;  // kNearbyReach median triangle radii.
  PackedPoints vertices;  // In vertex_tree's order.
  std::unique_ptr<KdTree> vertex_tree;
  std::vector<std::uint32_t> vertex_from_tree_order;  // Mesh vertex of every tree point.

  void BuildLevels();
  void BuildBoundaryTables();
  void BuildVertexTree();
  double SquaredDistanceTo(const Eigen::Vector3d& query, int triangle) const;
  BestTriangle Search(const Eigen::Vector3d& query, int hint) const;
  void TestListed(const Eigen::Vector3d& query, double moved, const NearbyTriangles::Listed* listed,
                  int count, BestTriangle* best) const;
  BestTriangle SearchNearby(const Eigen::Vector3d& query, NearbyTriangles::Query* state,
                            NearbyTriangles::Listed* listed, std::vector<BoundedSlot>* found,
                            bool* from_list) const;
  SurfacePoint Finish(const Eigen::Vector3d& query, const BestTriangle& best) const;
};

void SurfaceIndex::Impl::BuildLevels() {
  const int num_triangles = static_cast<int>(triangles.rows());
  std::vector<Eigen::Vector3d> centres(num_triangles);
  std::vector<double> radii(num_triangles);
  for (int f = 0; f < num_triangles; ++f) {
    BoundingSphere(positions.row(triangles(f, 0)), positions.row(triangles(f, 1)),
                   positions.row(triangles(f, 2)), &centres[f], &radii[f]);
    radii[f] *= 1.0 + kBoundSlack;
  }
  // Levels by powers of two of the median radius: a big or skinny triangle widens the search
  // only of its own level, not of the many ordinary triangles.
  std::vector<double> sorted = radii;
  std::nth_element(sorted.begin(), sorted.begin() + num_triangles / 2, sorted.end());
  double unit = sorted[num_triangles / 2];
  if (!(unit > 0.0)) unit = *std::max_element(radii.begin(), radii.end());
  nearby_reach = kNearbyReach * unit;
  std::map<int, std::vector<int>> members;
  for (int f = 0; f < num_triangles; ++f) {
    const int level = unit > 0.0 && radii[f] > 2.0 * unit
                          ? static_cast<int>(std::floor(std::log2(radii[f] / unit)))
                          : 0;
    members[level].push_back(f);
  }
  // Each tree keeps a reference to its level's centres: no reallocation after this.
  CHECK_LE(members.size(), size_t{1} << (32 - kSlotLevelShift)) << "levels do not fit a slot";
  levels.reserve(members.size());
  for (const auto& [unused_level, faces] : members) {
    CHECK_LE(faces.size(), size_t{kSlotPlaceMask} + 1) << "a level's triangles do not fit a slot";
    Level& level = levels.emplace_back();
    level.centres.xyz.resize(3 * faces.size());
    for (size_t p = 0; p < faces.size(); ++p) {
      level.max_radius = std::max(level.max_radius, radii[faces[p]]);
      level.centre_box.extend(centres[faces[p]]);
      for (int d = 0; d < 3; ++d) level.centres.xyz[3 * p + d] = centres[faces[p]](d);
    }
    level.tree = std::make_unique<KdTree>(3, level.centres,
                                          nanoflann::KDTreeSingleIndexAdaptorParams(kLeafSize));
    // The per-triangle arrays are written once, straight in tree order: permuted copies doubled
    // the fresh memory, whose page faults cost more than the arithmetic.
    const std::vector<std::uint32_t> order = StoreInTreeOrder(level.tree.get(), &level.centres);
    level.triangles.resize(faces.size());
    level.radii.resize(faces.size());
    level.corners.resize(9 * faces.size());
    for (size_t p = 0; p < order.size(); ++p) {
      const int f = faces[order[p]];
      level.triangles[p] = f;
      level.radii[p] = radii[f];
      for (int k = 0; k < 3; ++k) {
        for (int d = 0; d < 3; ++d) level.corners[9 * p + 3 * k + d] = positions(triangles(f, k), d);
      }
    }
  }
}

void SurfaceIndex::Impl::BuildBoundaryTables() {
  // One edge sort serves both boundary tables.
  const Triangles counts = EdgeFaceCounts(triangles);
  boundary_edges = (counts.array() == 1).matrix();
  boundary_vertices = BoundaryVertexFlags(triangles, counts, static_cast<int>(positions.rows()));
}

void SurfaceIndex::Impl::BuildVertexTree() {
  vertices.xyz.assign(positions.data(), positions.data() + positions.size());
  vertex_tree =
      std::make_unique<KdTree>(3, vertices, nanoflann::KDTreeSingleIndexAdaptorParams(kLeafSize));
  vertex_from_tree_order = StoreInTreeOrder(vertex_tree.get(), &vertices);
}

double SurfaceIndex::Impl::SquaredDistanceTo(const Eigen::Vector3d& query, int triangle) const {
  Eigen::Vector3d point, barycentric;
  return ClosestPointOnTriangle(query, positions.row(triangles(triangle, 0)).transpose(),
                                positions.row(triangles(triangle, 1)).transpose(),
                                positions.row(triangles(triangle, 2)).transpose(), &point,
                                &barycentric);
}

BestTriangle SurfaceIndex::Impl::Search(const Eigen::Vector3d& query, int hint) const {
  ClosestTriangleSearch search(query);
  if (hint >= 0) {
    CHECK_LT(hint, triangles.rows()) << "closest-point hint is not a triangle";
    const auto corner = [&](int k) -> Eigen::Vector3d {
      return positions.row(triangles(hint, k)).transpose();
    };
    search.Seed(hint, corner(0), corner(1), corner(2));
  }
  SearchLevels(levels, query, &search);
  return search.Best();
}

// Tests the listed triangles in the order of their lower bounds at the list's origin; the query
// has `moved` from there, so a lower bound here is at least the listed one minus `moved`, and
// the rest of the list cannot beat *best once that exceeds it.
void SurfaceIndex::Impl::TestListed(const Eigen::Vector3d& query, double moved,
                                    const NearbyTriangles::Listed* listed, int count,
                                    BestTriangle* best) const {
  for (int k = 0; k < count; ++k) {
    const double lower_bound = listed[k].lower_bound - moved;
    if (lower_bound > 0.0 && lower_bound * lower_bound >= best->squared) break;
    const Level& level = levels[listed[k].slot >> kSlotLevelShift];
    const size_t place = listed[k].slot & kSlotPlaceMask;
    const double* corner = &level.corners[9 * place];
    Eigen::Vector3d point, barycentric;
    const double squared =
        ClosestPointOnTriangle(query, Eigen::Map<const Eigen::Vector3d>(corner),
                               Eigen::Map<const Eigen::Vector3d>(corner + 3),
                               Eigen::Map<const Eigen::Vector3d>(corner + 6), &point, &barycentric);
    if (squared < best->squared) *best = {squared, level.triangles[place], point, barycentric};
  }
}

// NearbyTriangles' rule (closest_point.h): the answer from the list while the query stays close
// enough to where the list was made. Else a new list at the query (the triangles of the lowest
// lower bounds), whose best triangle is the answer when it lies within the list's reach. A query
// whose list did not reach its closest triangle (far above a dense surface, more triangles nearly
// as close than a list holds) searches the tree from its last answer until it has moved
// nearby_reach from there.
BestTriangle SurfaceIndex::Impl::SearchNearby(const Eigen::Vector3d& query,
                                              NearbyTriangles::Query* state,
                                              NearbyTriangles::Listed* listed,
                                              std::vector<BoundedSlot>* found,
                                              bool* from_list) const {
  const double moved = (query - state->origin).norm();
  *from_list = false;
  if (state->count > 0 && moved < state->reach) {
    BestTriangle best;
    TestListed(query, moved, listed, state->count, &best);
    if (std::sqrt(best.squared) + moved < state->reach * (1.0 - kBoundSlack)) {
      *from_list = true;
      return best;
    }
  }
  if (state->count == 0 && state->triangle >= 0 && moved < nearby_reach) {
    const BestTriangle best = Search(query, state->triangle);
    state->triangle = best.triangle;
    return best;
  }
  // The closest triangle is no farther than the best one known here, so the list need reach
  // only that far and a little beyond (how far the query may move before it lists again).
  BestTriangle known;
  if (state->triangle >= 0) {
    known.squared = SquaredDistanceTo(query, state->triangle);
    known.triangle = state->triangle;
  } else {
    known = Search(query, -1);
  }
  NearestTriangleCollector collector(query, levels, std::sqrt(known.squared) + nearby_reach, found);
  SearchLevels(levels, query, &collector);
  // A full heap's top is left out of the list too.
  const double reach = collector.Reach();
  if (collector.Full()) {
    std::pop_heap(found->begin(), found->end());
    found->pop_back();
  }
  std::sort(found->begin(), found->end());
  const int count = static_cast<int>(found->size());
  for (int k = 0; k < count; ++k) {
    const double lower_bound = (*found)[k].first;
    float rounded = static_cast<float>(lower_bound);
    if (rounded > lower_bound) rounded = std::nextafter(rounded, 0.0f);
    listed[k] = {rounded, (*found)[k].second};
  }
  BestTriangle best;
  TestListed(query, 0.0, listed, count, &best);
  if (std::sqrt(best.squared) < reach * (1.0 - kBoundSlack)) {
    *state = {query, reach, best.triangle, count};
    return best;
  }
  // The list stops short of the closest triangle: the tree's exact search.
  best = Search(query, known.triangle);
  *state = {query, 0.0, best.triangle, 0};
  return best;
}

SurfacePoint SurfaceIndex::Impl::Finish(const Eigen::Vector3d& query,
                                        const BestTriangle& best) const {
  SurfacePoint result;
  const int f = best.triangle;
  CHECK_GE(f, 0) << "closest point of a non-finite query " << query.transpose();
  result.triangle = f;
  result.point = best.point;
  result.barycentric = best.barycentric;
  result.distance = std::sqrt(best.squared);
  Eigen::Vector3d normal = Eigen::Vector3d::Zero();
  for (int k = 0; k < 3; ++k) {
    normal += result.barycentric(k) * vertex_normals.row(triangles(f, k)).transpose();
  }
  const double length = normal.norm();
  result.normal = length > 1e-12 ? Eigen::Vector3d(normal / length)
                                 : Eigen::Vector3d(face_normals.row(f).transpose());
  for (int k = 0; k < 3 && !result.on_boundary; ++k) {
    const double weight = result.barycentric(k);
    result.on_boundary = (weight <= kBoundaryBarycentricTolerance && boundary_edges(f, k)) ||
                         (weight >= 1.0 - kBoundaryBarycentricTolerance &&
                          boundary_vertices[triangles(f, k)]);
  }
  return result;
}

SurfaceIndex::SurfaceIndex(const Mesh& mesh) : impl_(std::make_unique<Impl>()) {
  if (mesh.num_triangles() == 0) {
    ThrowExpected("surface for closest points", "a mesh with at least one triangle",
                  std::to_string(mesh.num_vertices()) + " vertices and no triangles");
  }
  mesh.CheckConsistent();
  if (!mesh.positions.allFinite()) {
    ThrowExpected("surface for closest points", "finite vertex positions", "NaN or infinity");
  }
  Impl& impl = *impl_;
  impl.positions = mesh.positions;
  impl.triangles = mesh.triangles;
  // The parts are independent: on two cores the build takes the longer of the two halves.
  std::thread side([&impl] {
    impl.BuildBoundaryTables();
    impl.BuildVertexTree();
  });
  impl.vertex_normals =
      mesh.has_normals() ? mesh.normals : VertexNormals(mesh.positions, mesh.triangles);
  impl.face_normals = FaceNormals(mesh.positions, mesh.triangles);
  impl.BuildLevels();
  side.join();
}

SurfaceIndex::~SurfaceIndex() = default;
SurfaceIndex::SurfaceIndex(SurfaceIndex&&) noexcept = default;
SurfaceIndex& SurfaceIndex::operator=(SurfaceIndex&&) noexcept = default;

SurfacePoint SurfaceIndex::Closest(const Eigen::Vector3d& query, int hint) const {
  return impl_->Finish(query, impl_->Search(query, hint));
}

std::vector<SurfacePoint> SurfaceIndex::ClosestAll(const Points& queries) const {
  std::vector<SurfacePoint> results(queries.rows());
  const std::vector<int> order = SpatialOrder(queries);
  ParallelChunks(static_cast<int>(queries.rows()), kMinQueriesPerThread, [&](int begin, int end) {
    for (int k = begin; k < end; ++k) {
      const int q = order[k];
      results[q] = Closest(queries.row(q).transpose());
    }
  });
  return results;
}

std::vector<SurfacePoint> SurfaceIndex::ClosestAll(const Points& queries,
                                                   NearbyTriangles* nearby) const {
  const int count = static_cast<int>(queries.rows());
  if (nearby->index_ != this || static_cast<int>(nearby->queries_.size()) != count) {
    *nearby = NearbyTriangles();
    nearby->index_ = this;
    nearby->queries_.resize(count);
    nearby->listed_.resize(static_cast<size_t>(count) * NearbyTriangles::kCapacity);
    // The queries move little between calls: their first order stays a good one.
    nearby->order_ = SpatialOrder(queries);
  }
  std::vector<SurfacePoint> results(count);
  std::atomic<long> listed_answers{0};
  ParallelChunks(count, kMinQueriesPerThread, [&](int begin, int end) {
    std::vector<BoundedSlot> found;
    long listed_here = 0;
    for (int k = begin; k < end; ++k) {
      // What is kept about a query is stored in the queries' spatial order, for locality.
      const int q = nearby->order_[k];
      const size_t first = static_cast<size_t>(k) * NearbyTriangles::kCapacity;
      const Eigen::Vector3d query = queries.row(q).transpose();
      bool listed = false;
      results[q] =
          impl_->Finish(query, impl_->SearchNearby(query, &nearby->queries_[k],
                                                   &nearby->listed_[first], &found, &listed));
      listed_here += listed;
    }
    listed_answers += listed_here;
  });
  nearby->num_listed_answers_ += listed_answers;
  nearby->num_searches_ += count - listed_answers;
  return results;
}

int SurfaceIndex::NearestVertex(const Eigen::Vector3d& query, double* squared_distance) const {
  std::uint32_t index = 0;
  double squared = std::numeric_limits<double>::infinity();
  nanoflann::KNNResultSet<double, std::uint32_t> result(1);
  result.init(&index, &squared);
  impl_->vertex_tree->findNeighbors(result, query.data(), nanoflann::SearchParams(0, 0.0f, false));
  if (squared_distance != nullptr) *squared_distance = squared;
  return static_cast<int>(impl_->vertex_from_tree_order[index]);
}

std::vector<int> SurfaceIndex::NearestVertexAll(const Points& queries) const {
  std::vector<int> results(queries.rows());
  const std::vector<int> order = SpatialOrder(queries);
  ParallelChunks(static_cast<int>(queries.rows()), kMinQueriesPerThread, [&](int begin, int end) {
    for (int k = begin; k < end; ++k) results[order[k]] = NearestVertex(queries.row(order[k]).transpose());
  });
  return results;
}

const Points& SurfaceIndex::positions() const { return impl_->positions; }
const Triangles& SurfaceIndex::triangles() const { return impl_->triangles; }
const Points& SurfaceIndex::vertex_normals() const { return impl_->vertex_normals; }
const std::vector<bool>& SurfaceIndex::boundary_vertices() const { return impl_->boundary_vertices; }

}  // namespace facefit
