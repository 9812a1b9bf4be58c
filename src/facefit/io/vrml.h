#pragma once
// VRML 2.0 meshes as BU-3DFE / BU-4DFE store them: Shapes holding an IndexedFaceSet with
// `coord Coordinate { point [...] }`, `coordIndex [... -1 ...]` (polygons fan-triangulated),
// optional `texCoord TextureCoordinate { point [...] }` with `texCoordIndex`, optional per-vertex
// `color Color { color [...] }`, and an `ImageTexture { url "..." }`. Commas and `#` comments
// are whitespace; several Shapes are concatenated (indices offset); DEF/USE of Coordinate and
// TextureCoordinate nodes are followed; every other node and field is skipped. Units are the
// file's (millimetres for BU-3DFE).

#include <string>

#include "facefit/mesh/mesh.h"

namespace facefit {

// Throws InputError with the file and line for an empty file or a missing "#VRML V2.0" header,
// unbalanced brackets (naming the line of the unclosed or stray bracket), a non-finite number,
// an index out of range, or a texCoordIndex whose polygons do not match coordIndex.
Mesh ReadVrml(const std::string& path);

// Parses VRML text already in memory; `name` is used in messages and to resolve the texture.
Mesh ParseVrml(const std::string& text, const std::string& name);

// Writes one Shape in the layout ReadVrml takes (per-corner UVs as texCoordIndex, per-vertex UVs
// indexed by coordIndex, colours as a per-vertex Color node, the texture as an ImageTexture url
// relative to the file's folder when possible). Atomic.
void WriteVrml(const std::string& path, const Mesh& mesh);

}  // namespace facefit
