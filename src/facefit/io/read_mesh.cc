#include "facefit/io/read_mesh.h"

#include <glog/logging.h>

#include <filesystem>

#include "facefit/io/file_bytes.h"
#include "facefit/io/frgc_abs.h"
#include "facefit/io/obj.h"
#include "facefit/io/ply.h"
#include "facefit/io/vrml.h"
#include "facefit/util/errors.h"

namespace facefit {

const std::vector<std::string>& MeshExtensions() {
  static const std::vector<std::string> extensions = {".obj", ".ply", ".abs", ".abs.gz", ".wrl"};
  return extensions;
}

std::string MeshExtensionOf(const std::string& path) {
  for (const std::string& extension : MeshExtensions()) {
    if (EndsWithNoCase(path, extension)) return extension;
  }
  return "";
}

std::string MeshFormatOf(const std::string& path) {
  if (EndsWithNoCase(path, ".obj")) return "obj";
  if (EndsWithNoCase(path, ".ply")) return "ply";
  if (EndsWithNoCase(path, ".abs") || EndsWithNoCase(path, ".abs.gz")) return "abs";
  if (EndsWithNoCase(path, ".wrl")) return "wrl";
  const std::string extension = std::filesystem::path(path).extension().string();
  ThrowExpected(path, "a mesh file ending in .obj, .ply, .abs, .abs.gz or .wrl (any case)",
                extension.empty() ? "no extension" : "'" + extension + "'");
}

Mesh ReadMesh(const std::string& path) {
  const std::string format = MeshFormatOf(path);
  Mesh mesh;
  if (format == "obj") {
    mesh = ReadObj(path);
  } else if (format == "ply") {
    mesh = ReadPly(path);
  } else if (format == "abs") {
    mesh = ReadFrgcAbsMesh(path);
  } else {
    mesh = ReadVrml(path);
  }
  mesh.CheckConsistent();
  std::error_code error;
  if (!mesh.texture_path.empty() && !std::filesystem::is_regular_file(mesh.texture_path, error)) {
    LOG(WARNING) << path << ": texture image " << mesh.texture_path
                 << " not found; the mesh is loaded without it";
  }
  VLOG(1) << path << ": " << mesh.num_vertices() << " vertices, " << mesh.num_triangles()
          << " triangles (" << format << ")";
  return mesh;
}

void WriteMesh(const std::string& path, const Mesh& mesh, bool ascii) {
  const std::string format = MeshFormatOf(path);
  if (format == "obj") {
    WriteObj(path, mesh);
  } else if (format == "ply") {
    WritePly(path, mesh, ascii);
  } else if (format == "wrl") {
    WriteVrml(path, mesh);
  } else {
    // A range image needs the pixel grid; only meshes that came from one carry it.
    if (mesh.pixels.rows() != mesh.num_vertices() || mesh.num_vertices() == 0) {
      ThrowExpected(path, "a mesh with range-image pixels (loaded from .abs) to write as .abs",
                    "a mesh without them");
    }
    RangeImage image;
    image.rows = mesh.pixels.col(0).maxCoeff() + 1;
    image.cols = mesh.pixels.col(1).maxCoeff() + 1;
    if (mesh.pixels.minCoeff() < 0) ThrowExpected(path, "pixels >= 0", "a negative pixel");
    image.valid.assign(static_cast<size_t>(image.rows) * image.cols, 0);
    image.xyz.setZero(static_cast<Eigen::Index>(image.valid.size()), 3);
    for (int v = 0; v < mesh.num_vertices(); ++v) {
      const size_t pixel = static_cast<size_t>(mesh.pixels(v, 0)) * image.cols + mesh.pixels(v, 1);
      image.valid[pixel] = 1;
      image.xyz.row(static_cast<Eigen::Index>(pixel)) = mesh.positions.row(v);
    }
    WriteFrgcAbs(path, image);
  }
}

}  // namespace facefit
