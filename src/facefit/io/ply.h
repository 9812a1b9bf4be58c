#pragma once
// Stanford PLY meshes, ASCII and binary (little and big endian), read and written by hand.
//
// Vertex properties read: x y z; nx ny nz; colours red green blue [alpha] (also diffuse_red ...,
// integer types scaled by their maximum, e.g. uchar / 255, floats taken as [0, 1]); texture
// coordinates under u v, s t, texture_u texture_v or texture_s texture_t. Face properties read:
// vertex_indices or vertex_index (any integer list type; polygons fan-triangulated) and a
// per-corner texcoord list (2 numbers per corner). Every other property and element is skipped by
// its declared type. A "comment TextureFile NAME" line (MeshLab's convention) sets texture_path,
// resolved relative to the file's folder. Units are the file's.

#include <string>

#include "facefit/mesh/mesh.h"

namespace facefit {

// Throws InputError naming the file and the header line or byte offset on any malformed input:
// an empty file, a bad header, a count the file is too short to hold, truncated data, an index
// out of range, a non-finite value.
Mesh ReadPly(const std::string& path);

// Parses PLY bytes already in memory; `name` is used in messages and to resolve the texture.
Mesh ParsePly(const std::string& bytes, const std::string& name);

// Writes positions, normals, UVs (per vertex as u v, per corner as a face texcoord list) as
// double, colours as uchar (rounded from [0, 1]), faces as uchar-counted int lists, and the
// texture as a "comment TextureFile" line (relative to the file's folder when possible).
// Binary little-endian unless `ascii`. Atomic.
void WritePly(const std::string& path, const Mesh& mesh, bool ascii = false);

}  // namespace facefit
