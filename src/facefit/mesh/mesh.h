#pragma once
// The triangle mesh every stage of facefit passes around.
//
// A template's vertex order is its identity: vertex i of every fitted face is the same anatomical
// point. Loading and saving never reorder vertices; any cleaning returns an index map.

#include <Eigen/Core>
#include <string>

namespace facefit {

// #V by 3 positions (or normals, or RGB colours); row-major so a vertex is 3 contiguous doubles,
// which is also the layout of a per-vertex Ceres parameter block.
using Points = Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>;
// #F by 3 vertex indices of counter-clockwise triangles (outward normal by the right-hand rule).
using Triangles = Eigen::Matrix<int, Eigen::Dynamic, 3, Eigen::RowMajor>;
// #UV by 2 texture coordinates, (u, v) with v up, as OBJ stores them.
using TexCoords = Eigen::Matrix<double, Eigen::Dynamic, 2, Eigen::RowMajor>;
// #V by 2 integer (row, column) pixel of a range-image vertex.
using Pixels = Eigen::Matrix<int, Eigen::Dynamic, 2, Eigen::RowMajor>;

struct Mesh {
  Points positions;     // #V by 3, in the file's units.
  Triangles triangles;  // #F by 3, polygons fan-triangulated on load.

  // Optional attributes; each is either empty or sized as stated.
  Points normals;  // #V by 3 unit vertex normals.
  Points colors;   // #V by 3 RGB in [0, 1].
  // Texture coordinates: per vertex when uv_triangles is empty (uvs is #V by 2); per corner
  // otherwise (uv_triangles is #F by 3, indexing rows of uvs).
  TexCoords uvs;
  Triangles uv_triangles;
  std::string texture_path;  // Image file of the texture, as resolved when loaded; may be empty.
  Pixels pixels;             // Range-image pixel of each vertex (FRGC .abs); may be empty.

  int num_vertices() const { return static_cast<int>(positions.rows()); }
  int num_triangles() const { return static_cast<int>(triangles.rows()); }
  bool has_normals() const { return normals.rows() > 0; }
  bool has_colors() const { return colors.rows() > 0; }
  bool has_uvs() const { return uvs.rows() > 0; }
  bool has_per_corner_uvs() const { return uv_triangles.rows() > 0; }

  // Programmer-error check that every attribute is sized consistently and every index in range.
  void CheckConsistent() const;
};

}  // namespace facefit
