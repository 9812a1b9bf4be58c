// facefit info FILE...: what a mesh file holds and what is wrong with it.

#include <gflags/gflags.h>
#include <glog/logging.h>

#include <filesystem>
#include <iomanip>
#include <iostream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "apps/command.h"
#include "facefit/io/read_mesh.h"
#include "facefit/mesh/topology.h"
#include "facefit/util/errors.h"

DEFINE_bool(json, false, "Print one JSON object per file and line instead of the text report.");

namespace facefit::app {
namespace {

// The unit a face or head scan is probably in, from its bounding-box diagonal: a face or head is
// 0.15-0.5 m across, so ~0.05-1 means metres, ~5-70 centimetres, ~70-1000 millimetres.
std::string GuessUnit(double diagonal) {
  if (diagonal >= 0.05 && diagonal < 1.0) return "m";
  if (diagonal >= 5.0 && diagonal < 70.0) return "cm";
  if (diagonal >= 70.0 && diagonal <= 1000.0) return "mm";
  return "unknown";
}

nlohmann::json Describe(const std::string& path, const Mesh& mesh) {
  nlohmann::json info;
  info["file"] = path;
  info["format"] = MeshFormatOf(path);
  info["vertices"] = mesh.num_vertices();
  info["triangles"] = mesh.num_triangles();
  info["has_uv"] = mesh.has_uvs();
  info["uv_layout"] = !mesh.has_uvs() ? "none" : mesh.has_per_corner_uvs() ? "per_corner" : "per_vertex";
  info["has_normals"] = mesh.has_normals();
  info["has_colors"] = mesh.has_colors();
  info["texture"] = mesh.texture_path;
  std::error_code error;
  info["texture_exists"] =
      !mesh.texture_path.empty() && std::filesystem::is_regular_file(mesh.texture_path, error);
  info["has_pixels"] = mesh.pixels.rows() > 0;
  info["boundary_loops"] = BoundaryLoops(mesh.triangles, mesh.num_vertices()).size();
  info["nonmanifold_edges"] = CountNonManifoldEdges(mesh.triangles);
  info["degenerate_triangles"] = DegenerateTriangles(mesh.positions, mesh.triangles).size();
  info["unreferenced_vertices"] = UnreferencedVertices(mesh.triangles, mesh.num_vertices()).size();
  int components = 0;
  ConnectedComponents(mesh.triangles, mesh.num_vertices(), &components);
  info["components"] = components;
  Eigen::RowVector3d low = Eigen::RowVector3d::Zero(), high = Eigen::RowVector3d::Zero();
  if (mesh.num_vertices() > 0) {
    low = mesh.positions.colwise().minCoeff();
    high = mesh.positions.colwise().maxCoeff();
  }
  info["bbox_min"] = {low(0), low(1), low(2)};
  info["bbox_max"] = {high(0), high(1), high(2)};
  const double diagonal = (high - low).norm();
  info["bbox_diagonal"] = diagonal;
  info["unit_guess"] = GuessUnit(diagonal);
  return info;
}

void PrintText(const nlohmann::json& info) {
  std::ostringstream out;
  out << std::setprecision(6);
  out << info["file"].get<std::string>() << "\n";
  out << "  format " << info["format"].get<std::string>() << ", " << info["vertices"] << " vertices, "
      << info["triangles"] << " triangles\n";
  out << "  uv " << info["uv_layout"].get<std::string>() << ", normals "
      << (info["has_normals"].get<bool>() ? "yes" : "no") << ", colours "
      << (info["has_colors"].get<bool>() ? "yes" : "no") << ", texture ";
  if (info["texture"].get<std::string>().empty()) {
    out << "none\n";
  } else {
    out << info["texture"].get<std::string>()
        << (info["texture_exists"].get<bool>() ? " (exists)" : " (MISSING)") << "\n";
  }
  out << "  boundary loops " << info["boundary_loops"] << ", non-manifold edges "
      << info["nonmanifold_edges"] << ", degenerate triangles " << info["degenerate_triangles"]
      << ", unreferenced vertices " << info["unreferenced_vertices"] << ", components "
      << info["components"] << "\n";
  const auto& low = info["bbox_min"];
  const auto& high = info["bbox_max"];
  out << "  bounding box [" << low[0].get<double>() << ", " << low[1].get<double>() << ", "
      << low[2].get<double>() << "] to [" << high[0].get<double>() << ", " << high[1].get<double>()
      << ", " << high[2].get<double>() << "], diagonal " << info["bbox_diagonal"].get<double>()
      << ", unit guess " << info["unit_guess"].get<std::string>() << "\n";
  std::cout << out.str();
}

int RunInfo(const std::vector<std::string>& files) {
  if (files.empty()) throw InputError("facefit info: expected one or more mesh files, found none");
  int exit_code = 0;
  for (const std::string& path : files) {
    try {
      const nlohmann::json info = Describe(path, ReadMesh(path));
      if (FLAGS_json) {
        std::cout << info.dump() << "\n";
      } else {
        PrintText(info);
      }
    } catch (const InputError& error) {
      // One message per bad file; the other files are still described.
      std::cerr << "facefit info: error: " << error.what() << "\n";
      exit_code = 2;
    }
  }
  return exit_code;
}

}  // namespace

FACEFIT_REGISTER_COMMAND("info", "Describe mesh files: counts, attributes, topology defects, unit guess",
                         "FILE... [--json]", {"cmd_info.cc"}, RunInfo);

}  // namespace facefit::app
