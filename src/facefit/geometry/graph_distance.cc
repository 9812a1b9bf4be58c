#include "facefit/geometry/graph_distance.h"

#include <functional>
#include <limits>
#include <queue>
#include <utility>

#include "facefit/mesh/topology.h"

namespace facefit {

std::vector<double> EdgePathDistances(const Points& positions, const Triangles& triangles,
                                      const std::vector<int>& sources) {
  const int n = static_cast<int>(positions.rows());
  const std::vector<std::vector<int>> rings = OneRings(triangles, n);
  std::vector<double> distance(n, std::numeric_limits<double>::infinity());
  using Entry = std::pair<double, int>;
  std::priority_queue<Entry, std::vector<Entry>, std::greater<Entry>> queue;
  for (const int s : sources) {
    distance[s] = 0.0;
    queue.push({0.0, s});
  }
  while (!queue.empty()) {
    const auto [d, v] = queue.top();
    queue.pop();
    if (d > distance[v]) continue;
    for (const int w : rings[v]) {
      const double next = d + (positions.row(v) - positions.row(w)).norm();
      if (next < distance[w]) {
        distance[w] = next;
        queue.push({next, w});
      }
    }
  }
  return distance;
}

}  // namespace facefit
