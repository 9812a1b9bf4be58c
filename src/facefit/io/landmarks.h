#pragma once
// Landmark files: BU-3DFE .bnd ("index x y z" lines), landmark CSV ("x,y,z" lines as MeshMonk's
// *Landmarks.csv), and vertex-index lists (one 0-based index per line, '#' comments, as
// ICT-FaceKit's landmarks68.txt). Positions are in the units of the mesh they belong to.

#include <string>
#include <vector>

#include "facefit/mesh/mesh.h"

namespace facefit {

struct BndLandmarks {
  std::vector<int> ids;  // The file's index column, in file order. Size #L.
  Points positions;      // #L by 3.
};

// Reads "index x y z" lines (any count; blank lines and '#' comments skipped; a line of only
// "x y z" takes its 0-based line order as index). Throws InputError with the line on anything
// else, a non-finite number, or an empty file.
BndLandmarks ReadBnd(const std::string& path);

// Reads "x,y,z" lines (comma, semicolon or whitespace separated; one non-numeric header line
// allowed first). #L by 3. Throws InputError with the line on a malformed line or empty file.
Points ReadLandmarkCsv(const std::string& path);

// Positions from a .bnd or .csv file by extension; InputError for another extension.
Points ReadLandmarkPositions(const std::string& path);

// Writes "x,y,z" lines with shortest round-trip numbers, atomically.
void WriteLandmarkCsv(const std::string& path, const Points& positions);

// Reads one integer index >= 0 per line ('#' starts a comment; blank lines skipped).
std::vector<int> ReadVertexIndexList(const std::string& path);

// Writes one index per line, atomically.
void WriteVertexIndexList(const std::string& path, const std::vector<int>& indices);

// Throws InputError naming `source` when an index is outside [0, num_vertices).
void CheckIndicesInRange(const std::vector<int>& indices, int num_vertices,
                         const std::string& source);

}  // namespace facefit
