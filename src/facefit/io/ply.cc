#include "facefit/io/ply.h"

#include <glog/logging.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstring>
#include <limits>
#include <vector>

#include "facefit/io/file_bytes.h"
#include "facefit/util/atomic_file.h"
#include "facefit/util/errors.h"

namespace facefit {
namespace {

enum class PlyType { kInt8, kUint8, kInt16, kUint16, kInt32, kUint32, kFloat32, kFloat64 };
enum class PlyFormat { kAscii, kBinaryLittleEndian, kBinaryBigEndian };

int SizeOf(PlyType type) {
  switch (type) {
    case PlyType::kInt8:
    case PlyType::kUint8: return 1;
    case PlyType::kInt16:
    case PlyType::kUint16: return 2;
    case PlyType::kInt32:
    case PlyType::kUint32:
    case PlyType::kFloat32: return 4;
    case PlyType::kFloat64: return 8;
  }
  return 0;
}

bool IsInteger(PlyType type) { return type != PlyType::kFloat32 && type != PlyType::kFloat64; }

bool ParseType(std::string_view name, PlyType* type) {
  static const std::pair<const char*, PlyType> kNames[] = {
      {"char", PlyType::kInt8},     {"int8", PlyType::kInt8},       {"uchar", PlyType::kUint8},
      {"uint8", PlyType::kUint8},   {"short", PlyType::kInt16},     {"int16", PlyType::kInt16},
      {"ushort", PlyType::kUint16}, {"uint16", PlyType::kUint16},   {"int", PlyType::kInt32},
      {"int32", PlyType::kInt32},   {"uint", PlyType::kUint32},     {"uint32", PlyType::kUint32},
      {"float", PlyType::kFloat32}, {"float32", PlyType::kFloat32}, {"double", PlyType::kFloat64},
      {"float64", PlyType::kFloat64}};
  for (const auto& [spelling, value] : kNames) {
    if (name == spelling) {
      *type = value;
      return true;
    }
  }
  return false;
}

// Divisor that maps an integer colour channel onto [0, 1].
double ColorScale(PlyType type) {
  switch (type) {
    case PlyType::kInt16:
    case PlyType::kUint16: return 65535.0;
    case PlyType::kFloat32:
    case PlyType::kFloat64: return 1.0;
    default: return 255.0;
  }
}

// What a property means to us; kSkip for everything we do not read.
enum class Role { kSkip, kX, kY, kZ, kNx, kNy, kNz, kRed, kGreen, kBlue, kU, kV, kIndices, kTexcoord };

struct PlyProperty {
  std::string name;
  PlyType type = PlyType::kFloat32;  // The value type (of list items for a list).
  bool is_list = false;
  PlyType count_type = PlyType::kUint8;
  Role role = Role::kSkip;
};

struct PlyElement {
  std::string name;
  long long count = 0;
  int line = 0;
  std::vector<PlyProperty> properties;
};

struct PlyHeader {
  PlyFormat format = PlyFormat::kAscii;
  std::vector<PlyElement> elements;
  std::string texture_file;
  size_t data_offset = 0;
  int data_line = 1;  // Line number of the first data byte (for ASCII messages).
};

std::vector<std::string_view> SplitWords(std::string_view line) {
  std::vector<std::string_view> words;
  size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && (line[i] == ' ' || line[i] == '\t' || line[i] == '\r')) ++i;
    const size_t start = i;
    while (i < line.size() && line[i] != ' ' && line[i] != '\t' && line[i] != '\r') ++i;
    if (i > start) words.push_back(line.substr(start, i - start));
  }
  return words;
}

Role VertexRole(std::string_view name) {
  static const std::pair<const char*, Role> kNames[] = {
      {"x", Role::kX},          {"y", Role::kY},
      {"z", Role::kZ},          {"nx", Role::kNx},
      {"ny", Role::kNy},        {"nz", Role::kNz},
      {"red", Role::kRed},      {"green", Role::kGreen},
      {"blue", Role::kBlue},    {"diffuse_red", Role::kRed},
      {"diffuse_green", Role::kGreen}, {"diffuse_blue", Role::kBlue},
      {"u", Role::kU},          {"v", Role::kV},
      {"s", Role::kU},          {"t", Role::kV},
      {"texture_u", Role::kU},  {"texture_v", Role::kV},
      {"texture_s", Role::kU},  {"texture_t", Role::kV}};
  for (const auto& [spelling, role] : kNames) {
    if (name == spelling) return role;
  }
  return Role::kSkip;
}

PlyHeader ParseHeader(const std::string& bytes, const std::string& name) {
  if (bytes.empty()) ThrowExpected(name + ":1", "a PLY file ('ply' on the first line)", "an empty file");
  PlyHeader header;
  size_t pos = 0;
  int line_number = 0;
  bool have_format = false;
  while (true) {
    if (pos >= bytes.size()) {
      ThrowExpected(name + ":" + std::to_string(line_number + 1), "'end_header'", "end of file");
    }
    const size_t end = bytes.find('\n', pos);
    const std::string_view line(bytes.data() + pos,
                                (end == std::string::npos ? bytes.size() : end) - pos);
    pos = end == std::string::npos ? bytes.size() : end + 1;
    ++line_number;
    const std::string where = name + ":" + std::to_string(line_number);
    const std::vector<std::string_view> words = SplitWords(line);
    if (line_number == 1) {
      if (words.size() != 1 || words[0] != "ply") {
        ThrowExpected(where, "'ply' (the PLY magic line)", "'" + Quote(line) + "'");
      }
      continue;
    }
    if (words.empty()) continue;
    const std::string_view keyword = words[0];
    if (keyword == "end_header") break;
    if (keyword == "comment" || keyword == "obj_info") {
      if (words.size() >= 3 && words[1] == "TextureFile") {
        // The name may contain spaces: take the rest of the line after "TextureFile".
        const size_t at = line.find("TextureFile") + std::strlen("TextureFile");
        std::string_view rest = line.substr(at);
        while (!rest.empty() && (rest.front() == ' ' || rest.front() == '\t')) rest.remove_prefix(1);
        while (!rest.empty() && (rest.back() == '\r' || rest.back() == ' ')) rest.remove_suffix(1);
        header.texture_file = std::string(rest);
      }
      continue;
    }
    if (keyword == "format") {
      if (words.size() != 3) ThrowExpected(where, "'format <type> 1.0'", "'" + Quote(line) + "'");
      if (words[1] == "ascii") {
        header.format = PlyFormat::kAscii;
      } else if (words[1] == "binary_little_endian") {
        header.format = PlyFormat::kBinaryLittleEndian;
      } else if (words[1] == "binary_big_endian") {
        header.format = PlyFormat::kBinaryBigEndian;
      } else {
        ThrowExpected(where, "ascii, binary_little_endian or binary_big_endian",
                      "'" + Quote(words[1]) + "'");
      }
      have_format = true;
      continue;
    }
    if (keyword == "element") {
      long long count;
      if (words.size() != 3 || !ParseInt(words[2], &count) || count < 0 ||
          count > std::numeric_limits<int>::max()) {
        ThrowExpected(where, "'element <name> <count>' with a count in [0, 2^31)",
                      "'" + Quote(line) + "'");
      }
      PlyElement element;
      element.name = std::string(words[1]);
      element.count = count;
      element.line = line_number;
      header.elements.push_back(element);
      continue;
    }
    if (keyword == "property") {
      if (header.elements.empty()) {
        ThrowExpected(where, "an 'element' line before the first 'property'", "'" + Quote(line) + "'");
      }
      PlyElement& element = header.elements.back();
      PlyProperty property;
      if (words.size() == 5 && words[1] == "list") {
        property.is_list = true;
        if (!ParseType(words[2], &property.count_type) || !IsInteger(property.count_type) ||
            !ParseType(words[3], &property.type)) {
          ThrowExpected(where, "'property list <integer type> <type> <name>'", "'" + Quote(line) + "'");
        }
        property.name = std::string(words[4]);
      } else if (words.size() == 3) {
        if (!ParseType(words[1], &property.type)) {
          ThrowExpected(where, "a PLY type (char uchar short ushort int uint float double ...)",
                        "'" + Quote(words[1]) + "'");
        }
        property.name = std::string(words[2]);
      } else {
        ThrowExpected(where, "'property <type> <name>' or 'property list <type> <type> <name>'",
                      "'" + Quote(line) + "'");
      }
      if (element.name == "vertex" && !property.is_list) {
        property.role = VertexRole(property.name);
      } else if (element.name == "face" && property.is_list) {
        if (property.name == "vertex_indices" || property.name == "vertex_index") {
          if (!IsInteger(property.type)) {
            ThrowExpected(where, "an integer type for face indices", "'" + Quote(words[3]) + "'");
          }
          property.role = Role::kIndices;
        } else if (property.name == "texcoord") {
          property.role = Role::kTexcoord;
        }
      }
      element.properties.push_back(property);
      continue;
    }
    ThrowExpected(where, "a PLY header line (format, element, property, comment, end_header)",
                  "'" + Quote(line) + "'");
  }
  if (!have_format) ThrowExpected(name, "a 'format' line in the PLY header", "none");
  header.data_offset = pos;
  header.data_line = line_number + 1;
  return header;
}

// Reads values of the binary body with a bounds check on every access.
class BinaryReader {
 public:
  BinaryReader(const std::string& bytes, size_t offset, bool swap, const std::string& name)
      : data_(reinterpret_cast<const unsigned char*>(bytes.data())),
        size_(bytes.size()), pos_(offset), swap_(swap), name_(name) {}

  double Read(PlyType type, const PlyElement& element, long long index, const PlyProperty& property) {
    const int size = SizeOf(type);
    if (pos_ + size > size_) Truncated(element, index, property, size);
    unsigned char raw[8];
    std::memcpy(raw, data_ + pos_, size);
    pos_ += size;
    if (swap_) std::reverse(raw, raw + size);
    switch (type) {
      case PlyType::kInt8: { int8_t v; std::memcpy(&v, raw, 1); return v; }
      case PlyType::kUint8: return raw[0];
      case PlyType::kInt16: { int16_t v; std::memcpy(&v, raw, 2); return v; }
      case PlyType::kUint16: { uint16_t v; std::memcpy(&v, raw, 2); return v; }
      case PlyType::kInt32: { int32_t v; std::memcpy(&v, raw, 4); return v; }
      case PlyType::kUint32: { uint32_t v; std::memcpy(&v, raw, 4); return v; }
      case PlyType::kFloat32: { float v; std::memcpy(&v, raw, 4); return v; }
      case PlyType::kFloat64: { double v; std::memcpy(&v, raw, 8); return v; }
    }
    return 0.0;
  }
  void Skip(size_t bytes, const PlyElement& element, long long index, const PlyProperty& property) {
    if (bytes > size_ - pos_) Truncated(element, index, property, bytes);
    pos_ += bytes;
  }
  size_t remaining() const { return size_ - pos_; }
  size_t position() const { return pos_; }
  std::string Where() const { return name_ + ": byte " + std::to_string(pos_); }

 private:
  [[noreturn]] void Truncated(const PlyElement& element, long long index,
                              const PlyProperty& property, size_t bytes) const {
    ThrowExpected(Where(),
                  std::to_string(bytes) + " more bytes for property '" + property.name + "' of " +
                      element.name + " " + std::to_string(index) + " (of " +
                      std::to_string(element.count) + " declared)",
                  "end of file (" + std::to_string(size_ - pos_) + " bytes left; truncated)");
  }
  const unsigned char* data_;
  size_t size_;
  size_t pos_;
  bool swap_;
  const std::string& name_;
};

class AsciiReader {
 public:
  AsciiReader(const std::string& bytes, size_t offset, int first_line, const std::string& name)
      : scanner_(std::string_view(bytes).substr(offset), name, first_line),
        remaining_(bytes.size() - offset) {}

  double Read(PlyType type, const PlyElement& element, long long index, const PlyProperty& property) {
    std::string_view token;
    if (!scanner_.Next(&token)) {
      ThrowExpected(scanner_.Where(),
                    "a value for property '" + property.name + "' of " + element.name + " " +
                        std::to_string(index) + " (of " + std::to_string(element.count) +
                        " declared)",
                    "end of file");
    }
    if (IsInteger(type)) {
      long long value;
      if (!ParseInt(token, &value)) {
        ThrowExpected(scanner_.Where(), "an integer for property '" + property.name + "'",
                      "'" + Quote(token) + "'");
      }
      return static_cast<double>(value);
    }
    double value;
    if (!ParseDouble(token, &value)) {
      ThrowExpected(scanner_.Where(), "a number for property '" + property.name + "'",
                    "'" + Quote(token) + "'");
    }
    return value;
  }
  void Skip(size_t, const PlyElement&, long long, const PlyProperty&) {}  // Unused for ASCII.
  size_t remaining() const { return remaining_; }
  std::string Where() const { return scanner_.Where(); }

 private:
  TokenScanner scanner_;
  size_t remaining_;
};

struct Corner {
  int vertex;
  double u, v;
};

template <typename Reader>
Mesh ReadBody(Reader* reader, const PlyHeader& header, bool binary, const std::string& name) {
  Mesh mesh;
  bool have_vertices = false;
  std::vector<int> triangles;        // Flattened, 3 per triangle.
  std::vector<double> corner_uvs;    // Flattened, 6 per triangle (when every face has texcoords).
  bool all_faces_have_texcoords = true;
  int skipped_small_faces = 0;
  std::vector<long long> polygon;
  std::vector<double> polygon_uvs;
  for (const PlyElement& element : header.elements) {
    if (element.properties.empty() && element.name != "vertex") continue;  // Nothing to read.
    // Minimum bytes (binary) or tokens (ASCII, each at least 2 bytes with its separator) that one
    // instance needs; a count the rest of the file cannot hold is refused before any allocation.
    size_t minimum = 0;
    for (const PlyProperty& property : element.properties) {
      minimum += binary ? SizeOf(property.is_list ? property.count_type : property.type) : 2;
    }
    if (minimum > 0 && static_cast<unsigned long long>(element.count) >
                           (reader->remaining() + 1) / minimum) {
      ThrowExpected(name + ":" + std::to_string(element.line),
                    std::to_string(element.count) + " " + element.name + " elements (" +
                        std::to_string(minimum) + (binary ? " bytes" : " bytes (ASCII)") +
                        " each at least) as the header says",
                    "only " + std::to_string(reader->remaining()) +
                        " bytes after the header (a truncated file or a wrong count)");
    }
    if (element.name == "vertex") {
      if (have_vertices) ThrowExpected(name + ":" + std::to_string(element.line), "one vertex element", "two");
      have_vertices = true;
      bool has[14] = {};
      for (const PlyProperty& property : element.properties) has[static_cast<int>(property.role)] = true;
      if (!has[int(Role::kX)] || !has[int(Role::kY)] || !has[int(Role::kZ)]) {
        ThrowExpected(name + ":" + std::to_string(element.line), "vertex properties x, y and z",
                      "some missing");
      }
      const bool normals = has[int(Role::kNx)] && has[int(Role::kNy)] && has[int(Role::kNz)];
      const bool colors = has[int(Role::kRed)] && has[int(Role::kGreen)] && has[int(Role::kBlue)];
      const bool uvs = has[int(Role::kU)] && has[int(Role::kV)];
      const Eigen::Index n = element.count;
      mesh.positions.resize(n, 3);
      if (normals) mesh.normals.resize(n, 3);
      if (colors) mesh.colors.resize(n, 3);
      if (uvs) mesh.uvs.resize(n, 2);
      for (Eigen::Index i = 0; i < n; ++i) {
        for (const PlyProperty& property : element.properties) {
          if (property.is_list) {
            const double count = reader->Read(property.count_type, element, i, property);
            if (count < 0) ThrowExpected(reader->Where(), "a list count >= 0", std::to_string(count));
            // Every item takes at least a byte; this also keeps the count convertible to an integer.
            if (count > static_cast<double>(reader->remaining())) {
              ThrowExpected(reader->Where(),
                            "a list count for '" + property.name + "' the rest of the file can hold",
                            std::to_string(count) + " with " + std::to_string(reader->remaining()) +
                                " bytes left (truncated)");
            }
            if (binary) {
              reader->Skip(static_cast<size_t>(count) * SizeOf(property.type), element, i, property);
            } else {
              for (long long k = 0; k < static_cast<long long>(count); ++k) {
                reader->Read(property.type, element, i, property);
              }
            }
            continue;
          }
          if (binary && property.role == Role::kSkip) {
            reader->Skip(SizeOf(property.type), element, i, property);
            continue;
          }
          const double value = reader->Read(property.type, element, i, property);
          switch (property.role) {
            case Role::kX: mesh.positions(i, 0) = value; break;
            case Role::kY: mesh.positions(i, 1) = value; break;
            case Role::kZ: mesh.positions(i, 2) = value; break;
            case Role::kNx: if (normals) mesh.normals(i, 0) = value; break;
            case Role::kNy: if (normals) mesh.normals(i, 1) = value; break;
            case Role::kNz: if (normals) mesh.normals(i, 2) = value; break;
            case Role::kRed: if (colors) mesh.colors(i, 0) = value / ColorScale(property.type); break;
            case Role::kGreen: if (colors) mesh.colors(i, 1) = value / ColorScale(property.type); break;
            case Role::kBlue: if (colors) mesh.colors(i, 2) = value / ColorScale(property.type); break;
            case Role::kU: if (uvs) mesh.uvs(i, 0) = value; break;
            case Role::kV: if (uvs) mesh.uvs(i, 1) = value; break;
            default: break;
          }
        }
        if (!mesh.positions.row(i).allFinite()) {
          ThrowExpected(reader->Where() + " (vertex " + std::to_string(i) + ")",
                        "finite x y z", "a NaN or infinite coordinate");
        }
        if ((normals && !mesh.normals.row(i).allFinite()) ||
            (colors && !mesh.colors.row(i).allFinite()) || (uvs && !mesh.uvs.row(i).allFinite())) {
          ThrowExpected(reader->Where() + " (vertex " + std::to_string(i) + ")",
                        "finite normal, colour and texture values", "a NaN or infinite value");
        }
      }
      continue;
    }
    const bool is_face = element.name == "face";
    if (is_face) {
      if (!have_vertices) {
        ThrowExpected(name + ":" + std::to_string(element.line),
                      "the vertex element before the face element", "faces first");
      }
      if (std::none_of(element.properties.begin(), element.properties.end(),
                       [](const PlyProperty& p) { return p.role == Role::kIndices; })) {
        ThrowExpected(name + ":" + std::to_string(element.line),
                      "a face property 'list <int type> <int type> vertex_indices'", "none");
      }
      triangles.reserve(static_cast<size_t>(element.count) * 3);
    }
    const long long num_vertices = mesh.positions.rows();
    for (long long i = 0; i < element.count; ++i) {
      polygon.clear();
      polygon_uvs.clear();
      bool face_has_texcoords = false;
      for (const PlyProperty& property : element.properties) {
        if (!property.is_list) {
          if (binary) {
            reader->Skip(SizeOf(property.type), element, i, property);
          } else {
            reader->Read(property.type, element, i, property);
          }
          continue;
        }
        const double count_value = reader->Read(property.count_type, element, i, property);
        if (count_value < 0) {
          ThrowExpected(reader->Where(), "a list count >= 0 for '" + property.name + "'",
                        std::to_string(static_cast<long long>(count_value)));
        }
        // Every item takes at least a byte; this also keeps the count convertible to an integer.
        if (count_value > static_cast<double>(reader->remaining())) {
          ThrowExpected(reader->Where(),
                        "a list count for '" + property.name + "' the rest of the file can hold",
                        std::to_string(count_value) + " with " + std::to_string(reader->remaining()) +
                            " bytes left (truncated)");
        }
        const size_t count = static_cast<size_t>(count_value);
        if (binary && count > reader->remaining() / SizeOf(property.type)) {
          ThrowExpected(reader->Where(),
                        std::to_string(count) + " list items for '" + property.name + "' of " +
                            element.name + " " + std::to_string(i),
                        "only " + std::to_string(reader->remaining()) + " bytes left (truncated)");
        }
        if (property.role == Role::kSkip || !is_face) {
          if (binary) {
            reader->Skip(count * SizeOf(property.type), element, i, property);
          } else {
            for (size_t k = 0; k < count; ++k) reader->Read(property.type, element, i, property);
          }
          continue;
        }
        for (size_t k = 0; k < count; ++k) {
          const double value = reader->Read(property.type, element, i, property);
          if (property.role == Role::kIndices) {
            if (value < 0 || value >= static_cast<double>(num_vertices)) {
              ThrowExpected(reader->Where() + " (face " + std::to_string(i) + ")",
                            "vertex indices in [0, " + std::to_string(num_vertices) + ")",
                            std::to_string(static_cast<long long>(value)));
            }
            polygon.push_back(static_cast<long long>(value));
          } else {
            if (!std::isfinite(value)) {
              ThrowExpected(reader->Where() + " (face " + std::to_string(i) + ")",
                            "finite texture coordinates", "a NaN or infinite value");
            }
            polygon_uvs.push_back(value);
          }
        }
        if (property.role == Role::kTexcoord) face_has_texcoords = true;
      }
      if (!is_face) continue;
      if (polygon.size() < 3) {
        ++skipped_small_faces;
        continue;
      }
      const bool usable_uvs = face_has_texcoords && polygon_uvs.size() == 2 * polygon.size();
      if (!usable_uvs) all_faces_have_texcoords = false;
      for (size_t k = 1; k + 1 < polygon.size(); ++k) {
        const size_t corners[3] = {0, k, k + 1};
        for (size_t c : corners) {
          triangles.push_back(static_cast<int>(polygon[c]));
          if (usable_uvs && all_faces_have_texcoords) {
            corner_uvs.push_back(polygon_uvs[2 * c]);
            corner_uvs.push_back(polygon_uvs[2 * c + 1]);
          }
        }
      }
    }
  }
  if (!have_vertices) ThrowExpected(name, "a 'vertex' element in the PLY header", "none");
  if (skipped_small_faces > 0) {
    LOG(WARNING) << name << ": skipped " << skipped_small_faces
                 << " faces with fewer than 3 corners";
  }
  const Eigen::Index num_triangles = static_cast<Eigen::Index>(triangles.size() / 3);
  mesh.triangles = Eigen::Map<const Triangles>(triangles.data(), num_triangles, 3);
  if (all_faces_have_texcoords && num_triangles > 0 &&
      corner_uvs.size() == static_cast<size_t>(num_triangles) * 6) {
    // Per-corner texcoords take precedence over per-vertex u v.
    mesh.uvs = Eigen::Map<const TexCoords>(corner_uvs.data(), num_triangles * 3, 2);
    mesh.uv_triangles.resize(num_triangles, 3);
    for (Eigen::Index f = 0; f < num_triangles; ++f) {
      mesh.uv_triangles.row(f) << 3 * f, 3 * f + 1, 3 * f + 2;
    }
  }
  return mesh;
}

void AppendNumber(std::string* out, double value) {
  char buffer[32];
  const auto result = std::to_chars(buffer, buffer + sizeof(buffer), value);
  out->append(buffer, result.ptr);
}

// Writes `value` in host order, which the writer's "binary_little_endian" header requires to be
// little-endian.
static_assert(__BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__, "the PLY writer assumes a little-endian host");
template <typename T>
void AppendBinary(std::string* out, T value) {
  char raw[sizeof(T)];
  std::memcpy(raw, &value, sizeof(T));
  out->append(raw, sizeof(T));
}

}  // namespace

Mesh ParsePly(const std::string& bytes, const std::string& name) {
  const PlyHeader header = ParseHeader(bytes, name);
  Mesh mesh;
  if (header.format == PlyFormat::kAscii) {
    AsciiReader reader(bytes, header.data_offset, header.data_line, name);
    mesh = ReadBody(&reader, header, /*binary=*/false, name);
  } else {
    constexpr bool kHostLittleEndian = (__BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__);
    const bool swap = (header.format == PlyFormat::kBinaryLittleEndian) != kHostLittleEndian;
    BinaryReader reader(bytes, header.data_offset, swap, name);
    mesh = ReadBody(&reader, header, /*binary=*/true, name);
  }
  if (!header.texture_file.empty()) mesh.texture_path = ResolveBeside(name, header.texture_file);
  return mesh;
}

Mesh ReadPly(const std::string& path) { return ParsePly(ReadFileBytes(path), path); }

void WritePly(const std::string& path, const Mesh& mesh, bool ascii) {
  mesh.CheckConsistent();
  const bool per_vertex_uvs = mesh.has_uvs() && !mesh.has_per_corner_uvs();
  std::string out = "ply\nformat ";
  out += ascii ? "ascii" : "binary_little_endian";
  out += " 1.0\ncomment written by facefit\n";
  if (!mesh.texture_path.empty()) {
    out += "comment TextureFile " + RelativeToFolderOf(path, mesh.texture_path) + "\n";
  }
  out += "element vertex " + std::to_string(mesh.num_vertices()) + "\n";
  out += "property double x\nproperty double y\nproperty double z\n";
  if (mesh.has_normals()) out += "property double nx\nproperty double ny\nproperty double nz\n";
  if (mesh.has_colors()) out += "property uchar red\nproperty uchar green\nproperty uchar blue\n";
  if (per_vertex_uvs) out += "property double u\nproperty double v\n";
  out += "element face " + std::to_string(mesh.num_triangles()) + "\n";
  out += "property list uchar int vertex_indices\n";
  if (mesh.has_per_corner_uvs()) out += "property list uchar double texcoord\n";
  out += "end_header\n";
  auto color_byte = [](double c) {
    return static_cast<unsigned char>(std::lround(std::clamp(c, 0.0, 1.0) * 255.0));
  };
  for (int i = 0; i < mesh.num_vertices(); ++i) {
    double values[8];
    int count = 0;
    for (int k = 0; k < 3; ++k) values[count++] = mesh.positions(i, k);
    if (mesh.has_normals()) for (int k = 0; k < 3; ++k) values[count++] = mesh.normals(i, k);
    if (ascii) {
      for (int k = 0; k < count; ++k) {
        if (k > 0) out += ' ';
        AppendNumber(&out, values[k]);
      }
      if (mesh.has_colors()) {
        for (int k = 0; k < 3; ++k) out += " " + std::to_string(color_byte(mesh.colors(i, k)));
      }
      if (per_vertex_uvs) {
        for (int k = 0; k < 2; ++k) {
          out += ' ';
          AppendNumber(&out, mesh.uvs(i, k));
        }
      }
      out += '\n';
    } else {
      for (int k = 0; k < count; ++k) AppendBinary(&out, values[k]);
      if (mesh.has_colors()) for (int k = 0; k < 3; ++k) out += static_cast<char>(color_byte(mesh.colors(i, k)));
      if (per_vertex_uvs) for (int k = 0; k < 2; ++k) AppendBinary(&out, mesh.uvs(i, k));
    }
  }
  for (int f = 0; f < mesh.num_triangles(); ++f) {
    if (ascii) {
      out += "3";
      for (int k = 0; k < 3; ++k) out += " " + std::to_string(mesh.triangles(f, k));
      if (mesh.has_per_corner_uvs()) {
        out += " 6";
        for (int k = 0; k < 3; ++k) {
          for (int j = 0; j < 2; ++j) {
            out += ' ';
            AppendNumber(&out, mesh.uvs(mesh.uv_triangles(f, k), j));
          }
        }
      }
      out += '\n';
    } else {
      out += static_cast<char>(3);
      for (int k = 0; k < 3; ++k) AppendBinary(&out, static_cast<int32_t>(mesh.triangles(f, k)));
      if (mesh.has_per_corner_uvs()) {
        out += static_cast<char>(6);
        for (int k = 0; k < 3; ++k) {
          for (int j = 0; j < 2; ++j) AppendBinary(&out, mesh.uvs(mesh.uv_triangles(f, k), j));
        }
      }
    }
  }
  WriteFileAtomically(path, out, /*binary=*/true);
}

}  // namespace facefit
