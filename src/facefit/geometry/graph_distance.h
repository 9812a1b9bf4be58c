#pragma once
// Shortest edge-path distances over a triangle mesh (Dijkstra on the edge graph, edge lengths
// as weights): an upper bound of the geodesic distance that is cheap and exact on the graph.

#include <vector>

#include "facefit/mesh/mesh.h"

namespace facefit {

// Distance of every vertex (#V) of (positions, triangles) to the nearest of `sources` along
// edges, in the positions' units; +infinity where no path reaches. `sources` may be empty.
std::vector<double> EdgePathDistances(const Points& positions, const Triangles& triangles,
                                      const std::vector<int>& sources);

}  // namespace facefit
