#pragma once
// Mesh files by extension: .obj, .ply, .abs / .abs.gz (FRGC), .wrl (VRML, BU-3DFE/BU-4DFE).
// Vertex order is always kept. Every failure on user input throws InputError with the file,
// the line or byte offset where known, and what was expected.

#include <string>
#include <vector>

#include "facefit/mesh/mesh.h"

namespace facefit {

// The extensions ReadMesh takes: ".obj", ".ply", ".abs", ".abs.gz", ".wrl" (any case in paths).
const std::vector<std::string>& MeshExtensions();
// The entry of MeshExtensions() that `path` ends with (ignoring case), empty when none.
std::string MeshExtensionOf(const std::string& path);

// "obj", "ply", "abs", "wrl"; throws InputError for an unknown extension.
std::string MeshFormatOf(const std::string& path);

Mesh ReadMesh(const std::string& path);

// Writes atomically (temporary name, then rename). .obj also writes a .mtl beside it when the
// mesh has a texture; .ply is binary little-endian unless `ascii`. .abs and .wrl are written
// with the layouts their readers take (for synthetic scans).
void WriteMesh(const std::string& path, const Mesh& mesh, bool ascii = false);

}  // namespace facefit
