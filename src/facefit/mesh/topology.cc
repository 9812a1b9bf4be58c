#include "facefit/mesh/topology.h"

#include <Eigen/Geometry>
#include <glog/logging.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numeric>
#include <utility>

namespace facefit {
namespace {

// An undirected edge (i < j) packed into one sortable key.
std::int64_t EdgeKey(int i, int j) {
  if (i > j) std::swap(i, j);
  return (static_cast<std::int64_t>(i) << 32) | static_cast<std::uint32_t>(j);
}

struct CornerEdge {
  std::int64_t key;
  int face;
  int corner;  // The edge is opposite this corner.
};

// Every triangle's three edges, sorted by key (then face) so equal edges are adjacent. A counting
// sort on the smaller vertex, then an insertion sort of each vertex's few edges: linear time, where
// one sort of all 3F edges was a third of building a 100k-vertex scan's closest-point index.
std::vector<CornerEdge> SortedCornerEdges(const Triangles& triangles) {
  const int num_faces = static_cast<int>(triangles.rows());
  if (num_faces == 0) return {};
  CHECK_GE(triangles.minCoeff(), 0) << "negative vertex index in a triangle";
  const int num_vertices = triangles.maxCoeff() + 1;
  std::vector<int> bucket_start(num_vertices + 1, 0);
  for (int f = 0; f < num_faces; ++f) {
    for (int k = 0; k < 3; ++k) {
      ++bucket_start[std::min(triangles(f, (k + 1) % 3), triangles(f, (k + 2) % 3)) + 1];
    }
  }
  std::partial_sum(bucket_start.begin(), bucket_start.end(), bucket_start.begin());
  std::vector<int> next(bucket_start.begin(), bucket_start.end() - 1);
  std::vector<CornerEdge> edges(3 * static_cast<size_t>(num_faces));
  for (int f = 0; f < num_faces; ++f) {  // Ascending faces, so each bucket is face-sorted.
    for (int k = 0; k < 3; ++k) {
      const int a = triangles(f, (k + 1) % 3), b = triangles(f, (k + 2) % 3);
      edges[next[std::min(a, b)]++] = {EdgeKey(a, b), f, k};
    }
  }
  for (int v = 0; v < num_vertices; ++v) {
    // Stable on the key, so equal keys keep their face order.
    for (int i = bucket_start[v] + 1; i < bucket_start[v + 1]; ++i) {
      const CornerEdge edge = edges[i];
      int j = i;
      for (; j > bucket_start[v] && edges[j - 1].key > edge.key; --j) edges[j] = edges[j - 1];
      edges[j] = edge;
    }
  }
  return edges;
}

int Find(std::vector<int>& parent, int i) {
  while (parent[i] != i) {
    parent[i] = parent[parent[i]];
    i = parent[i];
  }
  return i;
}

}  // namespace

Edges UniqueEdges(const Triangles& triangles) {
  const std::vector<CornerEdge> corner_edges = SortedCornerEdges(triangles);
  std::vector<std::int64_t> keys;
  keys.reserve(corner_edges.size());
  for (const CornerEdge& e : corner_edges) {
    if (keys.empty() || keys.back() != e.key) keys.push_back(e.key);
  }
  Edges edges(static_cast<Eigen::Index>(keys.size()), 2);
  for (size_t e = 0; e < keys.size(); ++e) {
    edges(e, 0) = static_cast<int>(keys[e] >> 32);
    edges(e, 1) = static_cast<int>(keys[e] & 0xffffffff);
  }
  return edges;
}

Triangles EdgeFaceCounts(const Triangles& triangles) {
  const std::vector<CornerEdge> corner_edges = SortedCornerEdges(triangles);
  Triangles counts(triangles.rows(), 3);
  for (size_t begin = 0; begin < corner_edges.size();) {
    size_t end = begin;
    while (end < corner_edges.size() && corner_edges[end].key == corner_edges[begin].key) ++end;
    for (size_t e = begin; e < end; ++e) {
      counts(corner_edges[e].face, corner_edges[e].corner) = static_cast<int>(end - begin);
    }
    begin = end;
  }
  return counts;
}

std::vector<std::vector<int>> BoundaryLoops(const Triangles& triangles, int num_vertices) {
  const Triangles counts = EdgeFaceCounts(triangles);
  // Boundary edges, directed as their triangle runs (so loops of an oriented mesh all turn the
  // same way), and for every vertex the boundary edges touching it.
  std::vector<std::pair<int, int>> edges;
  for (int f = 0; f < triangles.rows(); ++f) {
    for (int k = 0; k < 3; ++k) {
      if (counts(f, k) == 1) edges.emplace_back(triangles(f, (k + 1) % 3), triangles(f, (k + 2) % 3));
    }
  }
  std::vector<std::vector<int>> incident(num_vertices);
  for (int e = 0; e < static_cast<int>(edges.size()); ++e) {
    incident[edges[e].first].push_back(e);
    incident[edges[e].second].push_back(e);
  }

  // Walk unused boundary edges. A walk that comes back to a vertex already on its path closes a
  // loop there (so a vertex where loops touch is visited once per loop); a walk that dead-ends
  // (inconsistently oriented or non-manifold boundary) is kept as an open chain.
  std::vector<bool> used(edges.size(), false);
  std::vector<int> position_on_path(num_vertices, -1);
  std::vector<std::vector<int>> loops;
  for (int start = 0; start < static_cast<int>(edges.size()); ++start) {
    if (used[start]) continue;
    used[start] = true;
    std::vector<int> path = {edges[start].first};
    position_on_path[edges[start].first] = 0;
    int current = edges[start].second;
    while (true) {
      if (position_on_path[current] >= 0) {
        const int at = position_on_path[current];
        loops.emplace_back(path.begin() + at, path.end());
        for (size_t i = at; i < path.size(); ++i) position_on_path[path[i]] = -1;
        path.resize(at);
      }
      position_on_path[current] = static_cast<int>(path.size());
      path.push_back(current);
      int next_edge = -1;
      // Prefer an edge leaving `current` in its triangle's direction.
      for (int e : incident[current]) {
        if (!used[e] && edges[e].first == current) {
          next_edge = e;
          break;
        }
      }
      if (next_edge < 0) {
        for (int e : incident[current]) {
          if (!used[e]) {
            next_edge = e;
            break;
          }
        }
      }
      if (next_edge < 0) break;
      used[next_edge] = true;
      current = edges[next_edge].first == current ? edges[next_edge].second : edges[next_edge].first;
    }
    // `path` now holds what remains after closed loops were cut off: a dead-end chain, or just
    // the last vertex of a loop that closed on itself.
    for (int v : path) position_on_path[v] = -1;
    if (path.size() > 1) loops.push_back(std::move(path));
  }
  std::stable_sort(loops.begin(), loops.end(),
                   [](const std::vector<int>& a, const std::vector<int>& b) {
                     return a.size() > b.size();
                   });
  return loops;
}

std::vector<bool> BoundaryVertexFlags(const Triangles& triangles, int num_vertices) {
  return BoundaryVertexFlags(triangles, EdgeFaceCounts(triangles), num_vertices);
}

std::vector<bool> BoundaryVertexFlags(const Triangles& triangles, const Triangles& edge_face_counts,
                                      int num_vertices) {
  CHECK_EQ(edge_face_counts.rows(), triangles.rows());
  std::vector<bool> flags(num_vertices, false);
  for (int f = 0; f < triangles.rows(); ++f) {
    for (int k = 0; k < 3; ++k) {
      if (edge_face_counts(f, k) == 1) {
        flags[triangles(f, (k + 1) % 3)] = true;
        flags[triangles(f, (k + 2) % 3)] = true;
      }
    }
  }
  return flags;
}

std::vector<std::vector<int>> OneRings(const Triangles& triangles, int num_vertices) {
  std::vector<std::vector<int>> rings(num_vertices);
  for (int f = 0; f < triangles.rows(); ++f) {
    for (int k = 0; k < 3; ++k) {
      const int i = triangles(f, k), j = triangles(f, (k + 1) % 3);
      if (i == j) continue;
      rings[i].push_back(j);
      rings[j].push_back(i);
    }
  }
  for (std::vector<int>& ring : rings) {
    std::sort(ring.begin(), ring.end());
    ring.erase(std::unique(ring.begin(), ring.end()), ring.end());
  }
  return rings;
}

std::vector<std::vector<int>> TwoRings(const std::vector<std::vector<int>>& one_rings) {
  std::vector<std::vector<int>> rings(one_rings.size());
  for (size_t i = 0; i < one_rings.size(); ++i) {
    std::vector<int>& ring = rings[i];
    for (int j : one_rings[i]) {
      ring.push_back(j);
      ring.insert(ring.end(), one_rings[j].begin(), one_rings[j].end());
    }
    std::sort(ring.begin(), ring.end());
    ring.erase(std::unique(ring.begin(), ring.end()), ring.end());
    ring.erase(std::remove(ring.begin(), ring.end(), static_cast<int>(i)), ring.end());
  }
  return rings;
}

Eigen::VectorXi ConnectedComponents(const Triangles& triangles, int num_vertices, int* count) {
  std::vector<int> parent(num_vertices);
  std::iota(parent.begin(), parent.end(), 0);
  for (int f = 0; f < triangles.rows(); ++f) {
    for (int k = 0; k < 3; ++k) {
      const int a = Find(parent, triangles(f, k)), b = Find(parent, triangles(f, (k + 1) % 3));
      if (a != b) parent[std::max(a, b)] = std::min(a, b);
    }
  }
  Eigen::VectorXi labels(num_vertices);
  std::vector<int> label_of_root(num_vertices, -1);
  int next = 0;
  for (int v = 0; v < num_vertices; ++v) {
    const int root = Find(parent, v);
    if (label_of_root[root] < 0) label_of_root[root] = next++;
    labels(v) = label_of_root[root];
  }
  if (count != nullptr) *count = next;
  return labels;
}

int CountNonManifoldEdges(const Triangles& triangles) {
  const std::vector<CornerEdge> corner_edges = SortedCornerEdges(triangles);
  int non_manifold = 0;
  for (size_t begin = 0; begin < corner_edges.size();) {
    size_t end = begin;
    while (end < corner_edges.size() && corner_edges[end].key == corner_edges[begin].key) ++end;
    non_manifold += (end - begin > 2);
    begin = end;
  }
  return non_manifold;
}

std::vector<int> DegenerateTriangles(const Points& positions, const Triangles& triangles,
                                     double relative_area_tolerance) {
  std::vector<int> degenerate;
  for (int f = 0; f < triangles.rows(); ++f) {
    const int a = triangles(f, 0), b = triangles(f, 1), c = triangles(f, 2);
    if (a == b || b == c || c == a) {
      degenerate.push_back(f);
      continue;
    }
    const Eigen::Vector3d pa = positions.row(a), pb = positions.row(b), pc = positions.row(c);
    const double area = 0.5 * (pb - pa).cross(pc - pa).norm();
    const double mean_edge = ((pb - pa).norm() + (pc - pb).norm() + (pa - pc).norm()) / 3.0;
    if (!(area > relative_area_tolerance * mean_edge * mean_edge)) degenerate.push_back(f);
  }
  return degenerate;
}

std::vector<int> UnreferencedVertices(const Triangles& triangles, int num_vertices) {
  std::vector<bool> referenced(num_vertices, false);
  for (int f = 0; f < triangles.rows(); ++f) {
    for (int k = 0; k < 3; ++k) referenced[triangles(f, k)] = true;
  }
  std::vector<int> unreferenced;
  for (int v = 0; v < num_vertices; ++v) {
    if (!referenced[v]) unreferenced.push_back(v);
  }
  return unreferenced;
}

CleanedMesh RemoveDegenerateAndUnreferenced(const Mesh& mesh) {
  mesh.CheckConsistent();
  const int num_vertices = mesh.num_vertices();
  std::vector<bool> drop_triangle(mesh.num_triangles(), false);
  for (int f : DegenerateTriangles(mesh.positions, mesh.triangles)) drop_triangle[f] = true;

  CleanedMesh cleaned;
  std::vector<bool> referenced(num_vertices, false);
  for (int f = 0; f < mesh.num_triangles(); ++f) {
    if (drop_triangle[f]) continue;
    cleaned.kept_triangles.push_back(f);
    for (int k = 0; k < 3; ++k) referenced[mesh.triangles(f, k)] = true;
  }
  cleaned.new_from_old.assign(num_vertices, -1);
  for (int v = 0; v < num_vertices; ++v) {
    if (!referenced[v]) continue;
    cleaned.new_from_old[v] = static_cast<int>(cleaned.old_from_new.size());
    cleaned.old_from_new.push_back(v);
  }

  const int new_vertices = static_cast<int>(cleaned.old_from_new.size());
  const int new_triangles = static_cast<int>(cleaned.kept_triangles.size());
  Mesh& out = cleaned.mesh;
  auto gather_rows = [&](const auto& in, auto* result) {
    if (in.rows() == 0) return;
    result->resize(new_vertices, in.cols());
    for (int v = 0; v < new_vertices; ++v) result->row(v) = in.row(cleaned.old_from_new[v]);
  };
  gather_rows(mesh.positions, &out.positions);
  gather_rows(mesh.normals, &out.normals);
  gather_rows(mesh.colors, &out.colors);
  gather_rows(mesh.pixels, &out.pixels);
  out.triangles.resize(new_triangles, 3);
  for (int f = 0; f < new_triangles; ++f) {
    for (int k = 0; k < 3; ++k) {
      out.triangles(f, k) = cleaned.new_from_old[mesh.triangles(cleaned.kept_triangles[f], k)];
    }
  }
  if (mesh.has_per_corner_uvs()) {
    out.uvs = mesh.uvs;
    out.uv_triangles.resize(new_triangles, 3);
    for (int f = 0; f < new_triangles; ++f) {
      out.uv_triangles.row(f) = mesh.uv_triangles.row(cleaned.kept_triangles[f]);
    }
  } else {
    gather_rows(mesh.uvs, &out.uvs);
  }
  out.texture_path = mesh.texture_path;
  out.CheckConsistent();
  return cleaned;
}

}  // namespace facefit
