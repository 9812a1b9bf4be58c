#include "facefit/io/obj.h"

#include <glog/logging.h>
#include <tiny_obj_loader.h>

#include <charconv>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <vector>

#include "facefit/io/corner_attributes.h"
#include "facefit/io/file_bytes.h"
#include "facefit/mesh/normals.h"
#include "facefit/util/atomic_file.h"
#include "facefit/util/errors.h"
#include "facefit/util/text_lines.h"

namespace facefit {
namespace {

static_assert(sizeof(tinyobj::real_t) == sizeof(double),
              "facefit_io must link tinyobjloader_double (TINYOBJLOADER_USE_DOUBLE)");

// tinyobjloader stores a polygon's corner count in an unsigned char.
constexpr size_t kMaxPolygonCorners = 255;
// Largest face index magnitude accepted (tinyobjloader stores indices as int).
constexpr long long kMaxIndex = std::numeric_limits<int>::max() - 1;

// What the validating pass learns about the file before tinyobjloader parses it.
// Numbers are taken from this pass: tinyobjloader's own parser is not correctly rounded, which
// would break exact round trips.
struct ObjScan {
  int num_vertices = 0;
  bool all_vertices_colored = true;
  std::vector<double> positions;  // Flattened x y z.
  std::vector<double> colors;     // Flattened r g b, for the leading vertices that have them.
  std::vector<double> texcoords;  // Flattened u v.
  std::vector<double> normals;    // Flattened x y z.
  std::vector<int> face_lines;  // Line number of every `f` line, in order.
};

// tinyobjloader turns unparsable numbers into 0 and does not report NaN/Inf; this pass refuses
// them with the line, checks polygon sizes, and parses the numbers (correctly rounded).
ObjScan ScanObj(const std::string& text, const std::string& path) {
  ObjScan scan;
  ForEachLine(text, [&](int line_number, std::string_view line) {
    size_t start = line.find_first_not_of(" \t\r");
    if (start == std::string_view::npos) return;
    line.remove_prefix(start);
    const bool is_vertex = line.size() > 1 && line[0] == 'v' && (line[1] == ' ' || line[1] == '\t');
    const bool is_attribute = line.size() > 2 && line[0] == 'v' && (line[1] == 't' || line[1] == 'n') &&
                              (line[2] == ' ' || line[2] == '\t');
    const bool is_face = line.size() > 1 && line[0] == 'f' && (line[1] == ' ' || line[1] == '\t');
    if (!is_vertex && !is_attribute && !is_face) return;
    TokenScanner tokens(line.substr(is_attribute ? 3 : 2), path);
    std::string_view token;
    double numbers[7];
    int count = 0;
    while (tokens.Next(&token)) {
      if (token[0] == '#') break;
      if (is_face) {
        // "v", "v/t", "v//n" or "v/t/n", each an int (tinyobjloader's atoi would wrap silently).
        size_t start = 0;
        for (int part = 0; part < 3 && start <= token.size(); ++part) {
          const size_t slash = std::min(token.find('/', start), token.size());
          const std::string_view number = token.substr(start, slash - start);
          long long index;
          if (!(number.empty() && part > 0) &&
              (!ParseInt(number, &index) || index < -kMaxIndex || index > kMaxIndex)) {
            ThrowExpected(path + ":" + std::to_string(line_number),
                          "a face corner 'v', 'v/t', 'v//n' or 'v/t/n' of integers",
                          "'" + Quote(token) + "'");
          }
          start = slash + 1;
        }
        ++count;
        continue;
      }
      double value;
      if (!ParseDouble(token, &value) || !std::isfinite(value)) {
        ThrowExpected(path + ":" + std::to_string(line_number), "a finite number",
                      "'" + Quote(token) + "'");
      }
      if (count < 7) numbers[count] = value;
      ++count;
    }
    const std::string where = path + ":" + std::to_string(line_number);
    if (is_vertex) {
      if (count != 3 && count != 4 && count != 6 && count != 7) {
        ThrowExpected(where, "'v x y z [w]' or 'v x y z r g b'", std::to_string(count) + " numbers");
      }
      scan.positions.insert(scan.positions.end(), numbers, numbers + 3);
      scan.all_vertices_colored &= (count >= 6);
      if (scan.all_vertices_colored)
        scan.colors.insert(scan.colors.end(), numbers + 3, numbers + 6);
      ++scan.num_vertices;
    } else if (is_attribute && line[1] == 't') {
      if (count < 1 || count > 3)
        ThrowExpected(where, "'vt u [v [w]]'", std::to_string(count) + " numbers");
      scan.texcoords.push_back(numbers[0]);
      scan.texcoords.push_back(count >= 2 ? numbers[1] : 0.0);
    } else if (is_attribute) {
      if (count != 3) ThrowExpected(where, "'vn x y z'", std::to_string(count) + " numbers");
      scan.normals.insert(scan.normals.end(), numbers, numbers + 3);
    } else {
      if (count < 3 || static_cast<size_t>(count) > kMaxPolygonCorners) {
        ThrowExpected(where, "a face of 3 to 255 corners", std::to_string(count) + " corners");
      }
      scan.face_lines.push_back(line_number);
    }
  });
  if (scan.num_vertices == 0) {
    ThrowExpected(path, "at least one 'v' line", text.empty() ? "an empty file" : "none");
  }
  scan.all_vertices_colored &= scan.num_vertices > 0;
  return scan;
}

constexpr char kMissingMaterialFile[] = " not found";

// Loads .mtl files from one folder (tinyobjloader's own reader splits the folder at ':').
class FolderMaterialReader : public tinyobj::MaterialReader {
 public:
  explicit FolderMaterialReader(std::string folder) : folder_(std::move(folder)) {}
  bool operator()(const std::string& name, std::vector<tinyobj::material_t>* materials,
                  std::map<std::string, int>* material_map, std::string* warn,
                  std::string* err) override {
    const std::string path = (std::filesystem::path(folder_) / name).string();
    std::ifstream stream(path);
    if (!stream) {
      *warn += "material file " + path + kMissingMaterialFile + "; loading without a texture\n";
      return false;
    }
    tinyobj::LoadMtl(material_map, materials, &stream, warn, err);
    return true;
  }

 private:
  std::string folder_;
};

void AppendNumber(std::string* out, double value) {
  char buffer[32];
  const auto result = std::to_chars(buffer, buffer + sizeof(buffer), value);
  out->append(buffer, result.ptr);
}

}  // namespace

Mesh ReadObj(const std::string& path) {
  const std::string text = ReadFileBytes(path);
  const ObjScan scan = ScanObj(text, path);

  tinyobj::attrib_t attrib;
  std::vector<tinyobj::shape_t> shapes;
  std::vector<tinyobj::material_t> materials;
  std::string warn, err;
  std::istringstream stream(text);
  const std::string folder = std::filesystem::path(path).parent_path().string();
  FolderMaterialReader material_reader(folder.empty() ? "." : folder);
  const bool ok = tinyobj::LoadObj(&attrib, &shapes, &materials, &warn, &err, &stream,
                                   &material_reader, /*triangulate=*/false,
                                   /*default_vcols_fallback=*/false);
  if (!warn.empty()) {
    // A missing .mtl makes tinyobjloader add two follow-up lines that say nothing more.
    const bool missing_mtl = warn.find(kMissingMaterialFile) != std::string::npos;
    std::istringstream lines(warn);
    for (std::string line; std::getline(lines, line);) {
      if (line.empty()) continue;
      if (missing_mtl && (line.rfind("Failed to load material file", 0) == 0 ||
                          line.rfind("material [", 0) == 0)) {
        continue;
      }
      LOG(WARNING) << path << ": " << line;
    }
  }
  if (!ok || !err.empty()) {
    std::string message = err;
    while (!message.empty() && message.back() == '\n') message.pop_back();
    throw InputError(path + ": " + (message.empty() ? "not a readable OBJ file" : message));
  }
  const int num_vertices = scan.num_vertices;
  const int num_texcoords = static_cast<int>(scan.texcoords.size() / 2);
  const int num_normals = static_cast<int>(scan.normals.size() / 3);
  if (attrib.vertices.size() != scan.positions.size() ||
      attrib.texcoords.size() != scan.texcoords.size() ||
      attrib.normals.size() != scan.normals.size()) {
    // Only a file whose line breaks are lone '\r' gets here (tinyobjloader splits on them).
    ThrowExpected(path, std::to_string(num_vertices) + " vertices ('v' lines)",
                  std::to_string(attrib.vertices.size() / 3) +
                      " parsed (line breaks must be \\n or \\r\\n)");
  }

  Mesh mesh;
  mesh.positions = Eigen::Map<const Points>(scan.positions.data(), num_vertices, 3);
  if (scan.all_vertices_colored) {
    mesh.colors = Eigen::Map<const Points>(scan.colors.data(), num_vertices, 3);
  }

  // Fan-triangulate every polygon of every shape, validating indices against the file's counts.
  std::vector<int> corner_vertex, corner_texcoord, corner_normal;
  bool all_texcoords = true, any_texcoords = false, all_normals = true, any_normals = false;
  int material_id = -1;
  size_t face_index = 0;
  for (const tinyobj::shape_t& shape : shapes) {
    size_t offset = 0;
    for (size_t f = 0; f < shape.mesh.num_face_vertices.size(); ++f, ++face_index) {
      const size_t corners = shape.mesh.num_face_vertices[f];
      const std::string where =
          path + ":" + (face_index < scan.face_lines.size()
                            ? std::to_string(scan.face_lines[face_index])
                            : " face " + std::to_string(face_index));
      if (offset + corners > shape.mesh.indices.size()) {
        ThrowExpected(where, "a face with its listed corners", "a truncated index list");
      }
      if (material_id < 0 && f < shape.mesh.material_ids.size()) material_id = shape.mesh.material_ids[f];
      for (size_t k = 0; k < corners; ++k) {
        const tinyobj::index_t& index = shape.mesh.indices[offset + k];
        if (index.vertex_index < 0 || index.vertex_index >= num_vertices) {
          ThrowExpected(where, "vertex indices in [1, " + std::to_string(num_vertices) +
                                   "] (or valid negative relative ones)",
                        "an index resolving to " + std::to_string(index.vertex_index + 1));
        }
        if (index.texcoord_index >= num_texcoords ||
            (index.texcoord_index < 0 && index.texcoord_index != -1)) {
          ThrowExpected(where, "texture indices in [1, " + std::to_string(num_texcoords) + "]",
                        "an index resolving to " + std::to_string(index.texcoord_index + 1));
        }
        if (index.normal_index >= num_normals ||
            (index.normal_index < 0 && index.normal_index != -1)) {
          ThrowExpected(where, "normal indices in [1, " + std::to_string(num_normals) + "]",
                        "an index resolving to " + std::to_string(index.normal_index + 1));
        }
      }
      for (size_t k = 1; k + 1 < corners; ++k) {
        for (size_t c : {size_t{0}, k, k + 1}) {
          const tinyobj::index_t& index = shape.mesh.indices[offset + c];
          corner_vertex.push_back(index.vertex_index);
          corner_texcoord.push_back(index.texcoord_index);
          corner_normal.push_back(index.normal_index);
          if (index.texcoord_index >= 0) any_texcoords = true; else all_texcoords = false;
          if (index.normal_index >= 0) any_normals = true; else all_normals = false;
        }
      }
      offset += corners;
    }
  }
  const Eigen::Index num_triangles = static_cast<Eigen::Index>(corner_vertex.size() / 3);
  mesh.triangles = Eigen::Map<const Triangles>(corner_vertex.data(), num_triangles, 3);

  if (any_texcoords && !all_texcoords) {
    LOG(WARNING) << path << ": some faces have texture coordinates and some do not; UVs dropped";
  } else if (any_texcoords) {
    const TexCoords table = Eigen::Map<const TexCoords>(scan.texcoords.data(), num_texcoords, 2);
    if (!PerVertexFromCorners(corner_vertex, corner_texcoord, table, num_vertices, &mesh.uvs)) {
      mesh.uvs = table;
      mesh.uv_triangles = Eigen::Map<const Triangles>(corner_texcoord.data(), num_triangles, 3);
    }
  }
  if (any_normals) {
    const Points table = Eigen::Map<const Points>(scan.normals.data(), num_normals, 3);
    if (!all_normals ||
        !PerVertexFromCorners(corner_vertex, corner_normal, table, num_vertices, &mesh.normals)) {
      VLOG(1) << path << ": normals differ between corners of a vertex; recomputed per vertex";
      mesh.normals = VertexNormals(mesh.positions, mesh.triangles);
    }
  }

  if (material_id < 0 && !materials.empty()) material_id = 0;
  if (material_id >= 0 && material_id < static_cast<int>(materials.size()) &&
      !materials[material_id].diffuse_texname.empty()) {
    mesh.texture_path = ResolveBeside(path, materials[material_id].diffuse_texname);
  }
  for (size_t m = 0; m < materials.size(); ++m) {
    if (static_cast<int>(m) != material_id && !materials[m].diffuse_texname.empty() &&
        ResolveBeside(path, materials[m].diffuse_texname) != mesh.texture_path) {
      LOG(WARNING) << path << ": several textured materials; using the texture of the first ("
                   << mesh.texture_path << ")";
      break;
    }
  }
  return mesh;
}

void WriteObj(const std::string& path, const Mesh& mesh) {
  mesh.CheckConsistent();
  namespace fs = std::filesystem;
  std::string out = "# written by facefit\n";
  std::string mtl_name;
  if (!mesh.texture_path.empty()) {
    mtl_name = fs::path(path).stem().string() + ".mtl";
    out += "mtllib " + mtl_name + "\n";
  }
  for (int i = 0; i < mesh.num_vertices(); ++i) {
    out += "v";
    for (int k = 0; k < 3; ++k) {
      out += ' ';
      AppendNumber(&out, mesh.positions(i, k));
    }
    if (mesh.has_colors()) {
      for (int k = 0; k < 3; ++k) {
        out += ' ';
        AppendNumber(&out, mesh.colors(i, k));
      }
    }
    out += '\n';
  }
  for (Eigen::Index i = 0; i < mesh.uvs.rows(); ++i) {
    out += "vt ";
    AppendNumber(&out, mesh.uvs(i, 0));
    out += ' ';
    AppendNumber(&out, mesh.uvs(i, 1));
    out += '\n';
  }
  for (Eigen::Index i = 0; i < mesh.normals.rows(); ++i) {
    out += "vn";
    for (int k = 0; k < 3; ++k) {
      out += ' ';
      AppendNumber(&out, mesh.normals(i, k));
    }
    out += '\n';
  }
  if (!mtl_name.empty()) out += "usemtl material0\n";
  for (int f = 0; f < mesh.num_triangles(); ++f) {
    out += "f";
    for (int k = 0; k < 3; ++k) {
      const int v = mesh.triangles(f, k) + 1;
      out += ' ' + std::to_string(v);
      if (mesh.has_uvs()) {
        out += '/' + std::to_string(mesh.has_per_corner_uvs() ? mesh.uv_triangles(f, k) + 1 : v);
      }
      if (mesh.has_normals()) out += (mesh.has_uvs() ? "/" : "//") + std::to_string(v);
    }
    out += '\n';
  }
  if (!mtl_name.empty()) {
    const std::string mtl_path = (fs::path(path).parent_path() / mtl_name).string();
    WriteFileAtomically(mtl_path, "# written by facefit\nnewmtl material0\nKa 1 1 1\nKd 1 1 1\n"
                                  "map_Kd " + RelativeToFolderOf(path, mesh.texture_path) + "\n");
  }
  WriteFileAtomically(path, out);
}

}  // namespace facefit
