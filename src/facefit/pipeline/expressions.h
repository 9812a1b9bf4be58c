#pragma once
// Expression sets for deformation transfer and rigs: the files of a folder or a list, read and
// checked against the neutral they were made for (same vertex count and triangles).
#include <string>
#include <vector>

#include "facefit/mesh/mesh.h"
#include "solvers/closed_form/deformation_transfer.h"

namespace facefit {

struct ExpressionSet {
  std::vector<std::string> names;  // File stems ("browDown_L" for browDown_L.obj).
  std::vector<std::string> files;
  std::vector<Points> shapes;  // #V by 3 each, in the neutral's frame and units.
};

// An expression's name: its file's stem ("smile" for smile.obj, "scan" for scan.abs.gz).
std::string ExpressionName(const std::string& path);

// `spec` is a folder (every file in it with a mesh extension facefit reads, in name order) or a
// comma-separated list of files (in that order). Throws InputError for a missing path, a folder
// without mesh files, or two files with one stem.
std::vector<std::string> ExpressionFiles(const std::string& spec);

// Throws InputError naming `path`, `reference_path` and both counts when `mesh` does not have
// the reference's vertex count, triangle count or triangles.
void CheckSameTopology(const Mesh& mesh, const std::string& path, const Mesh& reference,
                       const std::string& reference_path);

// Reads every file (parse errors name the file and line) and checks its topology against
// `neutral`.
ExpressionSet ReadExpressions(const std::vector<std::string>& files, const Mesh& neutral,
                              const std::string& neutral_path);

struct TransferRun {
  std::vector<Points> shapes;  // One per expression, in the target's frame and units.
  double setup_seconds = 0.0;  // Terms, assembly and factorisation (once per target).
  double transfer_seconds = 0.0;  // All expressions after the factorisation.
  int kept_triangles = 0;      // Triangles in the energy ...
  int skipped_triangles = 0;   // ... and left out as slivers.
  int components = 0;
};

// Every expression of `set` (made for `source_neutral`) onto `target` (same topology), with one
// factorisation (solvers/closed_form/deformation_transfer.h).
TransferRun TransferExpressions(const Mesh& source_neutral, const ExpressionSet& set,
                                const Mesh& target, const DeformationTransferOptions& options);

}  // namespace facefit
