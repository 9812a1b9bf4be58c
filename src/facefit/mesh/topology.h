#pragma once
// Combinatorial structure of a triangle mesh: edges, boundary, rings, components, defects.
// Every function takes the triangle list (#F by 3) and the vertex count (vertices may be
// unreferenced); none reorders vertices.

#include <Eigen/Core>
#include <vector>

#include "facefit/mesh/mesh.h"

namespace facefit {

using Edges = Eigen::Matrix<int, Eigen::Dynamic, 2, Eigen::RowMajor>;

// Undirected edges, each once as (i, j) with i < j, sorted lexicographically. #E by 2.
Edges UniqueEdges(const Triangles& triangles);

// For every triangle f and corner k, the number of triangles sharing the edge opposite corner k
// (edge (F(f,(k+1)%3), F(f,(k+2)%3))). 1 marks a boundary edge, > 2 a non-manifold one. #F by 3.
Triangles EdgeFaceCounts(const Triangles& triangles);

// Boundary loops as ordered vertex cycles, longest first. A boundary edge is one used by exactly
// one triangle. Vertices where several loops touch are visited once per loop.
std::vector<std::vector<int>> BoundaryLoops(const Triangles& triangles, int num_vertices);

// true for every vertex on a boundary edge. Size num_vertices.
std::vector<bool> BoundaryVertexFlags(const Triangles& triangles, int num_vertices);
// The same from edge_face_counts = EdgeFaceCounts(triangles), for a caller that needs the counts
// too (one edge sort instead of two).
std::vector<bool> BoundaryVertexFlags(const Triangles& triangles, const Triangles& edge_face_counts,
                                      int num_vertices);

// Sorted neighbour lists (vertices sharing an edge). Size num_vertices.
std::vector<std::vector<int>> OneRings(const Triangles& triangles, int num_vertices);

// Sorted lists of vertices within two edges, excluding the vertex itself.
std::vector<std::vector<int>> TwoRings(const std::vector<std::vector<int>>& one_rings);

// Connected components over shared edges; an unreferenced vertex is a component of its own.
// Returns the component label of every vertex (0-based, in order of first vertex) and sets *count.
Eigen::VectorXi ConnectedComponents(const Triangles& triangles, int num_vertices, int* count);

// Number of undirected edges used by more than two triangles.
int CountNonManifoldEdges(const Triangles& triangles);

// Triangles with a repeated vertex index or an area at most `relative_area_tolerance` times the
// square of the mean of their own three edge lengths (a shape test, so independent of the mesh's
// unit and of the other triangles' sizes: collinear and coincident corners are caught, a small
// but well-shaped triangle is not). Ascending indices.
std::vector<int> DegenerateTriangles(const Points& positions, const Triangles& triangles,
                                     double relative_area_tolerance = 1e-12);

// Vertices used by no triangle.
std::vector<int> UnreferencedVertices(const Triangles& triangles, int num_vertices);

// Result of removing degenerate triangles and unreferenced vertices.
struct CleanedMesh {
  Mesh mesh;
  std::vector<int> new_from_old;  // Size old #V; -1 for removed vertices.
  std::vector<int> old_from_new;  // Size new #V.
  std::vector<int> kept_triangles;  // Old indices of the triangles kept, in order.
};
// Keeps the relative order of the vertices that remain; carries every per-vertex attribute.
CleanedMesh RemoveDegenerateAndUnreferenced(const Mesh& mesh);

}  // namespace facefit
