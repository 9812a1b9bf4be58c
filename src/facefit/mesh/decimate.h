#pragma once
// Decimation for display (the report's 3D view): vertex clustering on a uniform grid. Every
// vertex falls into one cubic cell, each occupied cell becomes one vertex at the mean of its
// members, and a triangle survives when its corners land in three different cells. Linear time
// and robust to any input (holes, non-manifold scans, several components), at the price of
// ignoring features, which a picture can afford and a fit could not.
#include <vector>

#include "facefit/mesh/mesh.h"

namespace facefit {

struct Decimation {
  // Cluster positions and colours (the mean of the members'); triangles in the input's winding.
  // Normals, UVs and the texture are dropped (a grid cell straddles UV seams).
  Mesh mesh;
  // For every input vertex, its vertex in `mesh` (-1 for a vertex no triangle uses, which is
  // dropped), so per-vertex data (morph targets, frames) can follow: MeanOverClusters.
  std::vector<int> vertex_of;
  double cell_size = 0.0;  // Edge of the grid's cells (the mesh's units).
};

// `mesh` with at most `max_triangles` triangles (> 0): the finest grid that meets the budget,
// found by a few passes that refine the cell size from the surface area. A mesh within budget
// comes back unchanged (vertex_of the identity, cell_size 0).
Decimation DecimateForDisplay(const Mesh& mesh, int max_triangles);

// The mean of `values` (#input vertices by 3) over each cluster of `decimation`.
Points MeanOverClusters(const Decimation& decimation, const Points& values);

}  // namespace facefit
