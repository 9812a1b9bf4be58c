#include "facefit/io/vrml.h"

#include <glog/logging.h>

#include <charconv>
#include <cmath>
#include <map>
#include <vector>

#include "facefit/io/corner_attributes.h"
#include "facefit/io/file_bytes.h"
#include "facefit/util/atomic_file.h"
#include "facefit/util/errors.h"

namespace facefit {
namespace {

// Deeper nesting than any real scene; bounds the bracket stack of a hostile file.
constexpr size_t kMaxDepth = 1000;

enum class TokenKind { kWord, kString, kOpen, kClose, kEnd };

struct Token {
  TokenKind kind = TokenKind::kEnd;
  std::string_view text;  // Word, string contents (still escaped) or bracket.
  int line = 0;
};

// VRML lexer: whitespace and commas separate; '#' starts a comment to the end of the line.
class VrmlLexer {
 public:
  VrmlLexer(std::string_view text, const std::string& name) : text_(text), name_(name) {}

  Token Next() {
    while (pos_ < text_.size()) {
      const char c = text_[pos_];
      if (c == '\n') {
        ++line_;
        ++pos_;
      } else if (c == ' ' || c == '\t' || c == '\r' || c == ',' || c == '\f') {
        ++pos_;
      } else if (c == '#') {
        while (pos_ < text_.size() && text_[pos_] != '\n') ++pos_;
      } else {
        break;
      }
    }
    Token token;
    token.line = line_;
    if (pos_ >= text_.size()) return token;
    const char c = text_[pos_];
    if (c == '{' || c == '[' || c == '}' || c == ']') {
      token.kind = (c == '{' || c == '[') ? TokenKind::kOpen : TokenKind::kClose;
      token.text = text_.substr(pos_++, 1);
      return token;
    }
    if (c == '"') {
      const size_t start = ++pos_;
      while (pos_ < text_.size() && text_[pos_] != '"') {
        if (text_[pos_] == '\\' && pos_ + 1 < text_.size()) ++pos_;
        if (text_[pos_] == '\n') ++line_;
        ++pos_;
      }
      if (pos_ >= text_.size()) {
        ThrowExpected(name_ + ":" + std::to_string(token.line), "a closing '\"' for this string",
                      "end of file");
      }
      token.kind = TokenKind::kString;
      token.text = text_.substr(start, pos_ - start);
      ++pos_;
      return token;
    }
    const size_t start = pos_;
    while (pos_ < text_.size()) {
      const char d = text_[pos_];
      if (d == ' ' || d == '\t' || d == '\r' || d == '\n' || d == ',' || d == '#' || d == '{' ||
          d == '}' || d == '[' || d == ']' || d == '"' || d == '\f') {
        break;
      }
      ++pos_;
    }
    token.kind = TokenKind::kWord;
    token.text = text_.substr(start, pos_ - start);
    return token;
  }

 private:
  std::string_view text_;
  const std::string& name_;
  size_t pos_ = 0;
  int line_ = 1;
};

struct FaceSet {
  int line = 0;
  std::vector<double> points;     // Flattened x y z.
  std::vector<double> texpoints;  // Flattened u v.
  std::vector<double> colors;     // Flattened r g b.
  std::vector<long long> coord_index;
  std::vector<long long> tex_index;
  int points_line = 0;
};

// What the numbers inside the current '[' are.
enum class ArrayRole { kIgnore, kPoints, kTexPoints, kColors, kCoordIndex, kTexIndex };

struct Frame {
  char open;
  int line;
  std::string name;      // The word before the bracket (node type or field name).
  int face_set;          // Index of the enclosing IndexedFaceSet, -1 outside one.
  std::string def_name;  // DEF name of this node, if any.
  ArrayRole role = ArrayRole::kIgnore;
};

std::string NumberWhere(const std::string& name, int line) {
  return name + ":" + std::to_string(line);
}

void AppendNumber(std::string* out, double value) {
  char buffer[32];
  const auto result = std::to_chars(buffer, buffer + sizeof(buffer), value);
  out->append(buffer, result.ptr);
}

}  // namespace

Mesh ParseVrml(const std::string& text, const std::string& name) {
  if (text.empty()) ThrowExpected(name + ":1", "a '#VRML V2.0 utf8' header", "an empty file");
  if (text.compare(0, 10, "#VRML V2.0") != 0) {
    const std::string first_line = text.substr(0, std::min(text.find('\n'), size_t{40}));
    ThrowExpected(name + ":1", "a '#VRML V2.0 utf8' header (VRML 2.0 / VRML97)",
                  "'" + Quote(first_line) + "'");
  }
  VrmlLexer lexer(text, name);
  std::vector<Frame> stack;
  std::vector<FaceSet> face_sets;
  std::map<std::string, std::vector<double>> defined_points;  // DEF name -> point list.
  std::string texture_url;
  std::string previous_word, word_before_previous, pending_def;
  bool url_pending = false;
  for (Token token = lexer.Next(); token.kind != TokenKind::kEnd; token = lexer.Next()) {
    switch (token.kind) {
      case TokenKind::kOpen: {
        if (stack.size() >= kMaxDepth) {
          ThrowExpected(NumberWhere(name, token.line),
                        "brackets nested at most " + std::to_string(kMaxDepth) + " deep", "deeper");
        }
        Frame frame{token.text[0], token.line, previous_word,
                    stack.empty() ? -1 : stack.back().face_set, pending_def};
        pending_def.clear();
        if (frame.open == '{' && frame.name == "IndexedFaceSet") {
          frame.face_set = static_cast<int>(face_sets.size());
          face_sets.push_back(FaceSet{});
          face_sets.back().line = token.line;
        }
        if (frame.open == '[' && frame.face_set >= 0 && !stack.empty()) {
          const std::string& node = stack.back().name;
          if (frame.name == "point" && node == "Coordinate") frame.role = ArrayRole::kPoints;
          if (frame.name == "point" && node == "TextureCoordinate") frame.role = ArrayRole::kTexPoints;
          if (frame.name == "color" && node == "Color") frame.role = ArrayRole::kColors;
          if (frame.name == "coordIndex" && node == "IndexedFaceSet") frame.role = ArrayRole::kCoordIndex;
          if (frame.name == "texCoordIndex" && node == "IndexedFaceSet") frame.role = ArrayRole::kTexIndex;
          if (frame.role == ArrayRole::kPoints) face_sets[frame.face_set].points_line = token.line;
        }
        url_pending = url_pending && frame.open == '[';
        stack.push_back(frame);
        break;
      }
      case TokenKind::kClose: {
        const char expected = token.text[0] == '}' ? '{' : '[';
        if (stack.empty()) {
          ThrowExpected(NumberWhere(name, token.line), "balanced brackets",
                        "a '" + std::string(token.text) + "' closing nothing");
        }
        if (stack.back().open != expected) {
          ThrowExpected(NumberWhere(name, token.line),
                        std::string("'") + (stack.back().open == '{' ? '}' : ']') +
                            "' to close the '" + stack.back().open + "' of line " +
                            std::to_string(stack.back().line) + " (unbalanced brackets)",
                        "'" + std::string(token.text) + "'");
        }
        const Frame frame = stack.back();
        stack.pop_back();
        // A DEF'd Coordinate / TextureCoordinate node is remembered for later USE.
        if (!frame.def_name.empty() && frame.face_set >= 0 &&
            (frame.name == "Coordinate" || frame.name == "TextureCoordinate")) {
          const FaceSet& set = face_sets[frame.face_set];
          defined_points[frame.def_name] = frame.name == "Coordinate" ? set.points : set.texpoints;
        }
        url_pending = false;
        break;
      }
      case TokenKind::kString:
        if (url_pending && texture_url.empty()) {
          for (size_t i = 0; i < token.text.size(); ++i) {  // Undo \" and \\ escapes.
            if (token.text[i] == '\\' && i + 1 < token.text.size()) ++i;
            texture_url += token.text[i];
          }
        }
        url_pending = url_pending && !stack.empty() && stack.back().open == '[' &&
                      stack.back().name == "url";
        break;
      case TokenKind::kWord: {
        const ArrayRole role = stack.empty() ? ArrayRole::kIgnore : stack.back().role;
        if (role != ArrayRole::kIgnore) {
          FaceSet& set = face_sets[stack.back().face_set];
          if (role == ArrayRole::kCoordIndex || role == ArrayRole::kTexIndex) {
            long long value;
            if (!ParseInt(token.text, &value)) {
              ThrowExpected(NumberWhere(name, token.line), "an integer index",
                            "'" + Quote(token.text) + "'");
            }
            (role == ArrayRole::kCoordIndex ? set.coord_index : set.tex_index).push_back(value);
          } else {
            double value;
            if (!ParseDouble(token.text, &value) || !std::isfinite(value)) {
              ThrowExpected(NumberWhere(name, token.line), "a finite number",
                            "'" + Quote(token.text) + "'");
            }
            (role == ArrayRole::kPoints ? set.points
                                        : role == ArrayRole::kTexPoints ? set.texpoints : set.colors)
                .push_back(value);
          }
          break;
        }
        if (previous_word == "DEF") pending_def = std::string(token.text);
        if (previous_word == "USE" && !stack.empty() && stack.back().face_set >= 0) {
          const auto found = defined_points.find(std::string(token.text));
          if (found == defined_points.end()) {
            ThrowExpected(NumberWhere(name, token.line), "a USE of an earlier DEF'd node",
                          "unknown name '" + Quote(token.text) + "'");
          }
          FaceSet& set = face_sets[stack.back().face_set];
          if (word_before_previous == "coord") set.points = found->second;
          if (word_before_previous == "texCoord") set.texpoints = found->second;
        }
        url_pending = token.text == "url";
        word_before_previous = previous_word;
        previous_word = std::string(token.text);
        break;
      }
      case TokenKind::kEnd:
        break;
    }
  }
  if (!stack.empty()) {
    ThrowExpected(NumberWhere(name, stack.back().line),
                  std::string("a '") + (stack.back().open == '{' ? '}' : ']') +
                      "' closing the '" + stack.back().open + "' opened here (unbalanced brackets)",
                  "end of file");
  }
  if (face_sets.empty()) ThrowExpected(name, "an IndexedFaceSet", "none");

  // Assemble: vertices concatenated, triangles fanned, UV corners gathered.
  std::vector<double> positions, colors;
  std::vector<int> corner_vertex;
  std::vector<double> uv_table;
  std::vector<int> corner_uv;
  bool every_set_textured = true, any_set_textured = false, every_set_colored = true;
  int skipped_small = 0;
  for (const FaceSet& set : face_sets) {
    const std::string where = NumberWhere(name, set.line) + " (IndexedFaceSet)";
    if (set.points.size() % 3 != 0) {
      ThrowExpected(NumberWhere(name, set.points_line), "Coordinate points as x y z triples",
                    std::to_string(set.points.size()) + " numbers");
    }
    if (set.texpoints.size() % 2 != 0) {
      ThrowExpected(where, "TextureCoordinate points as u v pairs",
                    std::to_string(set.texpoints.size()) + " numbers");
    }
    const long long num_points = static_cast<long long>(set.points.size() / 3);
    const long long num_texpoints = static_cast<long long>(set.texpoints.size() / 2);
    const int vertex_offset = static_cast<int>(positions.size() / 3);
    const int uv_offset = static_cast<int>(uv_table.size() / 2);
    const bool textured = num_texpoints > 0;
    const bool indexed_uvs = !set.tex_index.empty();
    if (textured && !indexed_uvs && num_texpoints != num_points) {
      ThrowExpected(where, "a texCoordIndex, or one texture point per coordinate (" +
                               std::to_string(num_points) + ")",
                    std::to_string(num_texpoints) + " texture points and no texCoordIndex");
    }
    if (indexed_uvs && set.tex_index.size() != set.coord_index.size()) {
      ThrowExpected(where, "a texCoordIndex as long as coordIndex (" +
                               std::to_string(set.coord_index.size()) + " entries)",
                    std::to_string(set.tex_index.size()));
    }
    const bool colored = !set.colors.empty();
    if (colored && set.colors.size() != set.points.size()) {
      ThrowExpected(where, "one colour per coordinate (" + std::to_string(num_points) + ")",
                    std::to_string(set.colors.size() / 3));
    }
    if (num_points + vertex_offset > std::numeric_limits<int>::max()) {
      ThrowExpected(where, "fewer than 2^31 vertices in total", "more");
    }
    every_set_textured &= textured;
    any_set_textured |= textured;
    every_set_colored &= colored;
    positions.insert(positions.end(), set.points.begin(), set.points.end());
    colors.insert(colors.end(), set.colors.begin(), set.colors.end());
    uv_table.insert(uv_table.end(), set.texpoints.begin(), set.texpoints.end());
    size_t start = 0;
    const size_t n = set.coord_index.size();
    while (start < n) {
      size_t end = start;
      while (end < n && set.coord_index[end] != -1) ++end;
      for (size_t k = start; k < end; ++k) {
        if (set.coord_index[k] < 0 || set.coord_index[k] >= num_points) {
          ThrowExpected(where, "coordIndex entries in [0, " + std::to_string(num_points) + ") or -1",
                        std::to_string(set.coord_index[k]) + " (entry " + std::to_string(k) + ")");
        }
        if (indexed_uvs) {
          if (set.tex_index[k] < 0 || set.tex_index[k] >= num_texpoints) {
            ThrowExpected(where, "texCoordIndex entries in [0, " + std::to_string(num_texpoints) +
                                     ") matching coordIndex",
                          std::to_string(set.tex_index[k]) + " (entry " + std::to_string(k) + ")");
          }
        }
      }
      if (indexed_uvs && end < n && set.tex_index[end] != -1) {
        ThrowExpected(where, "texCoordIndex polygons ending where coordIndex ones do (-1 at entry " +
                                 std::to_string(end) + ")",
                      std::to_string(set.tex_index[end]));
      }
      if (end - start < 3) {
        if (end > start) ++skipped_small;
      } else {
        for (size_t k = start + 1; k + 1 < end; ++k) {
          for (size_t c : {start, k, k + 1}) {
            corner_vertex.push_back(vertex_offset + static_cast<int>(set.coord_index[c]));
            const long long uv = indexed_uvs ? set.tex_index[c] : set.coord_index[c];
            corner_uv.push_back(textured ? uv_offset + static_cast<int>(uv) : -1);
          }
        }
      }
      start = end + 1;
    }
  }
  if (skipped_small > 0) {
    LOG(WARNING) << name << ": skipped " << skipped_small << " polygons with fewer than 3 corners";
  }
  Mesh mesh;
  const int num_vertices = static_cast<int>(positions.size() / 3);
  if (num_vertices == 0) ThrowExpected(name, "Coordinate points", "none");
  mesh.positions = Eigen::Map<const Points>(positions.data(), num_vertices, 3);
  const Eigen::Index num_triangles = static_cast<Eigen::Index>(corner_vertex.size() / 3);
  mesh.triangles = Eigen::Map<const Triangles>(corner_vertex.data(), num_triangles, 3);
  if (every_set_colored) mesh.colors = Eigen::Map<const Points>(colors.data(), num_vertices, 3);
  if (any_set_textured && !every_set_textured) {
    LOG(WARNING) << name << ": only some IndexedFaceSets have texture coordinates; UVs dropped";
  } else if (any_set_textured) {
    const TexCoords table =
        Eigen::Map<const TexCoords>(uv_table.data(), static_cast<Eigen::Index>(uv_table.size() / 2), 2);
    if (!PerVertexFromCorners(corner_vertex, corner_uv, table, num_vertices, &mesh.uvs)) {
      mesh.uvs = table;
      mesh.uv_triangles = Eigen::Map<const Triangles>(corner_uv.data(), num_triangles, 3);
    }
  }
  if (!texture_url.empty()) {
    if (texture_url.rfind("file://", 0) == 0) texture_url = texture_url.substr(7);
    mesh.texture_path = ResolveBeside(name, texture_url);
  }
  return mesh;
}

Mesh ReadVrml(const std::string& path) { return ParseVrml(ReadFileBytes(path), path); }

void WriteVrml(const std::string& path, const Mesh& mesh) {
  mesh.CheckConsistent();
  std::string out = "#VRML V2.0 utf8\n# written by facefit\nShape {\n";
  if (!mesh.texture_path.empty()) {
    std::string url = RelativeToFolderOf(path, mesh.texture_path);
    std::string escaped;
    for (char c : url) {
      if (c == '"' || c == '\\') escaped += '\\';
      escaped += c;
    }
    out += "  appearance Appearance {\n    texture ImageTexture { url \"" + escaped + "\" }\n  }\n";
  }
  out += "  geometry IndexedFaceSet {\n    solid FALSE\n    coord Coordinate {\n      point [\n";
  auto write_rows = [&out](const auto& matrix) {
    for (Eigen::Index i = 0; i < matrix.rows(); ++i) {
      out += "        ";
      for (Eigen::Index k = 0; k < matrix.cols(); ++k) {
        if (k > 0) out += ' ';
        AppendNumber(&out, matrix(i, k));
      }
      out += i + 1 < matrix.rows() ? ",\n" : "\n";
    }
  };
  auto write_index = [&out](const Triangles& triangles) {
    for (Eigen::Index f = 0; f < triangles.rows(); ++f) {
      out += "      " + std::to_string(triangles(f, 0)) + " " + std::to_string(triangles(f, 1)) +
             " " + std::to_string(triangles(f, 2)) + " -1" + (f + 1 < triangles.rows() ? ",\n" : "\n");
    }
  };
  write_rows(mesh.positions);
  out += "      ]\n    }\n    coordIndex [\n";
  write_index(mesh.triangles);
  out += "    ]\n";
  if (mesh.has_uvs()) {
    out += "    texCoord TextureCoordinate {\n      point [\n";
    write_rows(mesh.uvs);
    out += "      ]\n    }\n";
    if (mesh.has_per_corner_uvs()) {
      out += "    texCoordIndex [\n";
      write_index(mesh.uv_triangles);
      out += "    ]\n";
    }
  }
  if (mesh.has_colors()) {
    out += "    colorPerVertex TRUE\n    color Color {\n      color [\n";
    write_rows(mesh.colors);
    out += "      ]\n    }\n";
  }
  out += "  }\n}\n";
  WriteFileAtomically(path, out);
}

}  // namespace facefit
