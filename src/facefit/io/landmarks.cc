#include "facefit/io/landmarks.h"

#include <charconv>
#include <cmath>
#include <cstring>
#include <limits>

#include "facefit/io/file_bytes.h"
#include "facefit/util/atomic_file.h"
#include "facefit/util/errors.h"
#include "facefit/util/text_lines.h"

namespace facefit {
namespace {

// Calls `visit(line_number, fields)` for every non-blank line with its comment removed, the
// fields split at `separators`.
template <typename Visit>
void ForEachFields(const std::string& text, const char* separators, bool hash_comments,
                   Visit visit) {
  ForEachLine(text, [&](int line_number, std::string_view line) {
    if (hash_comments) line = line.substr(0, line.find('#'));
    std::vector<std::string_view> fields;
    size_t i = 0;
    while (i < line.size()) {
      while (i < line.size() && std::strchr(separators, line[i]) != nullptr) ++i;
      const size_t start = i;
      while (i < line.size() && std::strchr(separators, line[i]) == nullptr) ++i;
      if (i > start) fields.push_back(line.substr(start, i - start));
    }
    if (!fields.empty()) visit(line_number, fields);
  });
}

Points ToPoints(const std::vector<double>& flat) {
  return Eigen::Map<const Points>(flat.data(), static_cast<Eigen::Index>(flat.size() / 3), 3);
}

void AppendNumber(std::string* out, double value) {
  char buffer[32];
  const auto result = std::to_chars(buffer, buffer + sizeof(buffer), value);
  out->append(buffer, result.ptr);
}

double FiniteField(std::string_view field, const std::string& where) {
  double value;
  if (!ParseDouble(field, &value) || !std::isfinite(value)) {
    ThrowExpected(where, "a finite number", "'" + Quote(field) + "'");
  }
  return value;
}

}  // namespace

BndLandmarks ReadBnd(const std::string& path) {
  const std::string text = ReadFileBytes(path);
  BndLandmarks landmarks;
  std::vector<double> flat;
  ForEachFields(text, " \t\r,", true, [&](int line, const std::vector<std::string_view>& fields) {
    const std::string where = path + ":" + std::to_string(line);
    if (fields.size() != 3 && fields.size() != 4) {
      ThrowExpected(where, "'index x y z'", std::to_string(fields.size()) + " fields");
    }
    int id = static_cast<int>(landmarks.ids.size());
    if (fields.size() == 4) {
      long long value;
      if (!ParseInt(fields[0], &value) || value < std::numeric_limits<int>::min() ||
          value > std::numeric_limits<int>::max()) {
        ThrowExpected(where, "an integer landmark index", "'" + Quote(fields[0]) + "'");
      }
      id = static_cast<int>(value);
    }
    landmarks.ids.push_back(id);
    for (size_t k = fields.size() - 3; k < fields.size(); ++k)
      flat.push_back(FiniteField(fields[k], where));
  });
  if (landmarks.ids.empty()) ThrowExpected(path, "'index x y z' lines", "none (empty file)");
  landmarks.positions = ToPoints(flat);
  return landmarks;
}

Points ReadLandmarkCsv(const std::string& path) {
  const std::string text = ReadFileBytes(path);
  std::vector<double> flat;
  bool first = true;
  ForEachFields(text, " \t\r,;", false, [&](int line, const std::vector<std::string_view>& fields) {
    const std::string where = path + ":" + std::to_string(line);
    double ignored;
    const bool numeric = ParseDouble(fields[0], &ignored);
    if (first && !numeric) {  // A header such as "x,y,z".
      first = false;
      return;
    }
    first = false;
    if (fields.size() != 3)
      ThrowExpected(where, "'x,y,z'", std::to_string(fields.size()) + " fields");
    for (const std::string_view field : fields) flat.push_back(FiniteField(field, where));
  });
  if (flat.empty()) ThrowExpected(path, "'x,y,z' lines", "none (empty file)");
  return ToPoints(flat);
}

Points ReadLandmarkPositions(const std::string& path) {
  if (EndsWithNoCase(path, ".bnd")) return ReadBnd(path).positions;
  if (EndsWithNoCase(path, ".csv")) return ReadLandmarkCsv(path);
  ThrowExpected(path, "a landmark file ending in .bnd or .csv", "another extension");
}

void WriteLandmarkCsv(const std::string& path, const Points& positions) {
  std::string out;
  for (Eigen::Index i = 0; i < positions.rows(); ++i) {
    for (int k = 0; k < 3; ++k) {
      if (k > 0) out += ',';
      AppendNumber(&out, positions(i, k));
    }
    out += '\n';
  }
  WriteFileAtomically(path, out);
}

std::vector<int> ReadVertexIndexList(const std::string& path) {
  const std::string text = ReadFileBytes(path);
  std::vector<int> indices;
  ForEachFields(text, " \t\r,", true, [&](int line, const std::vector<std::string_view>& fields) {
    const std::string where = path + ":" + std::to_string(line);
    if (fields.size() != 1)
      ThrowExpected(where, "one vertex index", std::to_string(fields.size()) + " fields");
    long long value;
    if (!ParseInt(fields[0], &value) || value < 0 || value > std::numeric_limits<int>::max()) {
      ThrowExpected(where, "a vertex index >= 0", "'" + Quote(fields[0]) + "'");
    }
    indices.push_back(static_cast<int>(value));
  });
  if (indices.empty()) ThrowExpected(path, "vertex indices, one per line", "none (empty file)");
  return indices;
}

void WriteVertexIndexList(const std::string& path, const std::vector<int>& indices) {
  std::string out;
  for (int index : indices) out += std::to_string(index) + "\n";
  WriteFileAtomically(path, out);
}

void CheckIndicesInRange(const std::vector<int>& indices, int num_vertices,
                         const std::string& source) {
  for (size_t i = 0; i < indices.size(); ++i) {
    if (indices[i] < 0 || indices[i] >= num_vertices) {
      ThrowExpected(source + " (entry " + std::to_string(i) + ")",
                    "a vertex index in [0, " + std::to_string(num_vertices) + ")",
                    std::to_string(indices[i]));
    }
  }
}

}  // namespace facefit
