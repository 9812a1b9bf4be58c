#pragma once
// Face areas and normals; area-weighted vertex normals. Positions in any unit.

#include <Eigen/Core>

#include "facefit/mesh/mesh.h"

namespace facefit {

// Area of every triangle. Size #F.
Eigen::VectorXd FaceAreas(const Points& positions, const Triangles& triangles);

// Unit normal of every triangle by the right-hand rule; zero for a degenerate triangle. #F by 3.
Points FaceNormals(const Points& positions, const Triangles& triangles);

// Unit vertex normals: the area-weighted sum of the incident face normals, normalised. A vertex
// with no (non-degenerate) incident triangle gets zero. #V by 3.
Points VertexNormals(const Points& positions, const Triangles& triangles);

// The area-weighted mean of the face normals: sum_f A_f n_f / sum_f A_f. Its length, in [0, 1],
// says how much the surface faces one way: near 1 for a range scan seen from one side (the
// direction points toward the scanner), near 0 for a closed surface. Zero for a mesh without
// area.
Eigen::Vector3d MeanFacing(const Points& positions, const Triangles& triangles);

// Mean edge length over all triangle edges (each interior edge counted twice, which does not
// matter for a scale). Zero for an empty mesh.
double MeanEdgeLength(const Points& positions, const Triangles& triangles);

}  // namespace facefit
