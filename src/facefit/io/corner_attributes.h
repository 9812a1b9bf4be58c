#pragma once
// Turning per-corner attributes (OBJ vt/vn, VRML texCoordIndex) into per-vertex ones when the
// corners of every vertex agree.

#include <Eigen/Core>
#include <vector>

#include "facefit/mesh/mesh.h"

namespace facefit {

// `values` is #A by K; `vertex_of_corner` and `value_of_corner` give, for every triangle corner,
// its vertex and its row of `values`. When all corners of each vertex name the same row or rows
// with equal values, sets `per_vertex` (#V by K; zero rows for vertices no corner names) and
// returns true; returns false otherwise and leaves `per_vertex` unchanged.
template <typename Matrix>
bool PerVertexFromCorners(const std::vector<int>& vertex_of_corner,
                          const std::vector<int>& value_of_corner, const Matrix& values,
                          int num_vertices, Matrix* per_vertex) {
  std::vector<int> chosen(num_vertices, -1);
  for (size_t c = 0; c < vertex_of_corner.size(); ++c) {
    const int v = vertex_of_corner[c];
    const int a = value_of_corner[c];
    if (chosen[v] < 0) {
      chosen[v] = a;
    } else if (chosen[v] != a && values.row(a) != values.row(chosen[v])) {
      return false;
    }
  }
  per_vertex->setZero(num_vertices, values.cols());
  for (int v = 0; v < num_vertices; ++v) {
    if (chosen[v] >= 0) per_vertex->row(v) = values.row(chosen[v]);
  }
  return true;
}

}  // namespace facefit
