#pragma once
// Wavefront OBJ meshes through tinyobjloader (double precision).
//
// Reading keeps the vertex order of the `v` lines, fan-triangulates polygons (corner 0 with each
// following pair), and concatenates every group/object. Texture coordinates and normals become
// per-vertex attributes when every corner of a vertex names the same `vt` (resp. `vn`) row or the
// same values; otherwise UVs are kept per corner (uv_triangles) and normals are recomputed
// (area-weighted, mesh/normals.h). `v x y z r g b` colours are read when every vertex has them.
// The texture is the first material's map_Kd, resolved relative to the .mtl's folder; a missing
// .mtl or image is a warning only. Units are the file's.

#include <string>

#include "facefit/mesh/mesh.h"

namespace facefit {

// Throws InputError with the file and line for an empty file, a non-finite or malformed number,
// a face with an index of 0, out of range or negative after resolving relative indices, or a
// polygon of more than 255 corners.
Mesh ReadObj(const std::string& path);

// Writes `v` (with colours when present), `vt` (one per vertex, or the per-corner table), `vn`
// and `f` lines with shortest round-trip decimal numbers, so ReadObj(WriteObj(m)) == m. With a
// texture, also writes "<stem>.mtl" beside it (map_Kd relative to the folder when possible) and
// references it. Both files atomic.
void WriteObj(const std::string& path, const Mesh& mesh);

}  // namespace facefit
