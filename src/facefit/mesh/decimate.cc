// See decimate.h.
#include "facefit/mesh/decimate.h"

#include <glog/logging.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <numeric>
#include <unordered_map>
#include <unordered_set>

#include "facefit/mesh/normals.h"

namespace facefit {
namespace {

// Triangles and clusters of one grid: the cell index of every used vertex, then the triangles
// whose corners fall in three different cells (each cell set once, whatever its winding).
struct Clustering {
  std::vector<int> vertex_of;
  int num_clusters = 0;
  std::vector<Eigen::Vector3i> triangles;
};

Clustering Cluster(const Mesh& mesh, const std::vector<bool>& used, double cell) {
  const Eigen::Vector3d lo = mesh.positions.colwise().minCoeff().transpose();
  Clustering out;
  out.vertex_of.assign(mesh.num_vertices(), -1);
  std::unordered_map<std::uint64_t, int> cluster_of_cell;
  cluster_of_cell.reserve(mesh.num_vertices() / 4 + 16);
  for (int v = 0; v < mesh.num_vertices(); ++v) {
    if (!used[v]) continue;
    // 21 bits per axis: cells are at least 1/2^20 of the extent (DecimateForDisplay's bound).
    std::uint64_t key = 0;
    for (int a = 0; a < 3; ++a) {
      const auto c = static_cast<std::uint64_t>(std::floor((mesh.positions(v, a) - lo(a)) / cell));
      key = (key << 21) | (c & ((1u << 21) - 1));
    }
    const auto [it, inserted] = cluster_of_cell.emplace(key, out.num_clusters);
    if (inserted) ++out.num_clusters;
    out.vertex_of[v] = it->second;
  }
  std::unordered_set<std::uint64_t> seen;
  seen.reserve(mesh.num_triangles());
  for (int f = 0; f < mesh.num_triangles(); ++f) {
    const Eigen::Vector3i t(out.vertex_of[mesh.triangles(f, 0)],
                            out.vertex_of[mesh.triangles(f, 1)],
                            out.vertex_of[mesh.triangles(f, 2)]);
    if (t(0) == t(1) || t(1) == t(2) || t(0) == t(2)) continue;
    std::array<std::uint64_t, 3> sorted = {static_cast<std::uint64_t>(t(0)),
                                           static_cast<std::uint64_t>(t(1)),
                                           static_cast<std::uint64_t>(t(2))};
    std::sort(sorted.begin(), sorted.end());
    if (!seen.insert((sorted[0] << 42) | (sorted[1] << 21) | sorted[2]).second) continue;
    out.triangles.push_back(t);
  }
  return out;
}

}  // namespace

Points MeanOverClusters(const Decimation& decimation, const Points& values) {
  CHECK_EQ(values.rows(), static_cast<Eigen::Index>(decimation.vertex_of.size()));
  Points sum = Points::Zero(decimation.mesh.num_vertices(), 3);
  Eigen::VectorXd count = Eigen::VectorXd::Zero(decimation.mesh.num_vertices());
  for (size_t v = 0; v < decimation.vertex_of.size(); ++v) {
    const int c = decimation.vertex_of[v];
    if (c < 0) continue;
    sum.row(c) += values.row(v);
    count(c) += 1.0;
  }
  for (int c = 0; c < sum.rows(); ++c) sum.row(c) /= std::max(count(c), 1.0);
  return sum;
}

Decimation DecimateForDisplay(const Mesh& mesh, int max_triangles) {
  CHECK_GT(max_triangles, 0);
  Decimation out;
  if (mesh.num_triangles() <= max_triangles) {
    out.mesh = mesh;
    out.vertex_of.resize(mesh.num_vertices());
    std::iota(out.vertex_of.begin(), out.vertex_of.end(), 0);
    return out;
  }
  std::vector<bool> used(mesh.num_vertices(), false);
  for (int f = 0; f < mesh.num_triangles(); ++f) {
    for (int k = 0; k < 3; ++k) used[mesh.triangles(f, k)] = true;
  }
  const double extent =
      (mesh.positions.colwise().maxCoeff() - mesh.positions.colwise().minCoeff()).maxCoeff();
  // A surface cut into cells of edge s keeps about area / s^2 clusters and twice as many
  // triangles; each pass rescales s by the square root of how far the count missed.
  const double area = FaceAreas(mesh.positions, mesh.triangles).sum();
  double cell = std::max(std::sqrt(2.0 * area / max_triangles), extent / (1 << 20));
  Clustering best;
  double best_cell = 0.0;
  for (int pass = 0; pass < 8; ++pass) {
    Clustering clustering = Cluster(mesh, used, cell);
    const int count = static_cast<int>(clustering.triangles.size());
    if (count <= max_triangles) {
      if (best_cell == 0.0 || cell < best_cell) {
        best = std::move(clustering);
        best_cell = cell;
      }
      // Within 10 % of the budget is fine enough for a picture.
      if (count >= 0.9 * max_triangles) break;
      cell *= std::max(std::sqrt(static_cast<double>(count) / max_triangles), 0.7);
    } else {
      cell *= std::sqrt(static_cast<double>(count) / max_triangles) * 1.02;
    }
    cell = std::max(cell, extent / (1 << 20));
    if (best_cell != 0.0 && cell >= best_cell) cell = best_cell * 0.97;
  }
  // Every pass over budget (pathological inputs): coarsen until one fits.
  while (best_cell == 0.0) {
    cell *= 1.5;
    Clustering clustering = Cluster(mesh, used, cell);
    if (static_cast<int>(clustering.triangles.size()) <= max_triangles) {
      best = std::move(clustering);
      best_cell = cell;
    }
  }
  out.cell_size = best_cell;
  out.vertex_of = std::move(best.vertex_of);
  out.mesh.triangles.resize(static_cast<Eigen::Index>(best.triangles.size()), 3);
  for (size_t f = 0; f < best.triangles.size(); ++f)
    out.mesh.triangles.row(f) = best.triangles[f].transpose();
  out.mesh.positions = Points::Zero(best.num_clusters, 3);
  out.mesh.positions = MeanOverClusters(out, mesh.positions);
  if (mesh.has_colors()) out.mesh.colors = MeanOverClusters(out, mesh.colors);
  return out;
}

}  // namespace facefit
