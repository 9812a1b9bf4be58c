#include "facefit/pipeline/expressions.h"

#include <algorithm>
#include <filesystem>
#include <set>
#include <sstream>

#include "facefit/io/read_mesh.h"
#include "facefit/util/errors.h"
#include "facefit/util/stopwatch.h"

namespace facefit {
namespace fs = std::filesystem;

namespace {

bool IsMeshFile(const fs::path& path) {
  try {
    MeshFormatOf(path.string());
    return true;
  } catch (const InputError&) {
    return false;
  }
}

}  // namespace

std::string ExpressionName(const std::string& path) {
  std::string name = fs::path(path).filename().string();
  if (name.size() > 3 && name.compare(name.size() - 3, 3, ".gz") == 0) name.resize(name.size() - 3);
  return fs::path(name).stem().string();
}

std::vector<std::string> ExpressionFiles(const std::string& spec) {
  std::vector<std::string> files;
  std::error_code error;
  if (fs::is_directory(spec, error)) {
    for (const fs::directory_entry& entry : fs::directory_iterator(spec, error)) {
      if (entry.is_regular_file() && IsMeshFile(entry.path())) files.push_back(entry.path().string());
    }
    if (error) ThrowExpected(spec, "a readable folder", error.message());
    std::sort(files.begin(), files.end());
    if (files.empty()) ThrowExpected(spec, "a folder with expression meshes (.obj, .ply, ...)", "none");
  } else {
    std::istringstream list(spec);
    for (std::string file; std::getline(list, file, ',');) {
      if (file.empty()) continue;
      if (!fs::is_regular_file(file, error)) ThrowExpected(file, "an expression mesh file", "no such file");
      files.push_back(file);
    }
    if (files.empty()) ThrowExpected("expressions", "a folder or a comma-separated list of files", "'" + spec + "'");
  }
  std::set<std::string> stems;
  for (const std::string& file : files) {
    if (!stems.insert(ExpressionName(file)).second) {
      ThrowExpected(file, "one file per expression name", "a second file named '" + ExpressionName(file) + "'");
    }
  }
  return files;
}

void CheckSameTopology(const Mesh& mesh, const std::string& path, const Mesh& reference,
                       const std::string& reference_path) {
  if (mesh.num_vertices() != reference.num_vertices()) {
    ThrowExpected(path, std::to_string(reference.num_vertices()) + " vertices (as " + reference_path + ")",
                  std::to_string(mesh.num_vertices()));
  }
  if (mesh.num_triangles() != reference.num_triangles()) {
    ThrowExpected(path, std::to_string(reference.num_triangles()) + " triangles (as " + reference_path + ")",
                  std::to_string(mesh.num_triangles()));
  }
  for (int f = 0; f < mesh.num_triangles(); ++f) {
    if (mesh.triangles.row(f) != reference.triangles.row(f)) {
      std::ostringstream found;
      found << "triangle " << f << " (0-based) joining " << mesh.triangles(f, 0) << " "
            << mesh.triangles(f, 1) << " " << mesh.triangles(f, 2) << " instead of "
            << reference.triangles(f, 0) << " " << reference.triangles(f, 1) << " "
            << reference.triangles(f, 2);
      ThrowExpected(path, "the triangles of " + reference_path, found.str());
    }
  }
}

ExpressionSet ReadExpressions(const std::vector<std::string>& files, const Mesh& neutral,
                              const std::string& neutral_path) {
  ExpressionSet set;
  for (const std::string& file : files) {
    const Mesh mesh = ReadMesh(file);
    CheckSameTopology(mesh, file, neutral, neutral_path);
    set.names.push_back(ExpressionName(file));
    set.files.push_back(file);
    set.shapes.push_back(mesh.positions);
  }
  return set;
}

TransferRun TransferExpressions(const Mesh& source_neutral, const ExpressionSet& set,
                                const Mesh& target, const DeformationTransferOptions& options) {
  TransferRun run;
  const DeformationTransfer transfer(source_neutral, target, options);
  run.setup_seconds = transfer.setup_seconds();
  run.kept_triangles = static_cast<int>(transfer.terms().kept.size());
  run.skipped_triangles = target.num_triangles() - run.kept_triangles;
  run.components = transfer.terms().num_components;
  const Stopwatch stopwatch;
  run.shapes = transfer.TransferAll(set.shapes);
  run.transfer_seconds = stopwatch.Seconds();
  return run;
}

}  // namespace facefit
