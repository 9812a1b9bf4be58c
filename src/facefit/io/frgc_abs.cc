#include "facefit/io/frgc_abs.h"

#include <glog/logging.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <sstream>

#include "facefit/io/file_bytes.h"
#include "facefit/io/image.h"
#include "facefit/util/atomic_file.h"
#include "facefit/util/errors.h"

namespace facefit {
namespace {

constexpr double kInvalidValue = -999999.0;
// FRGC scans are 640 x 480; this bound only stops a corrupt header from asking for a huge grid.
constexpr long long kMaxSide = 1 << 16;
// A 640 x 480 FRGC scan is ~10 MB of text; the cap stops a gzip bomb well before memory runs out.
constexpr size_t kMaxTextBytes = size_t{1} << 30;

// Reads "<number> <word>" (e.g. "480 rows") and returns the number.
long long ReadHeaderCount(TokenScanner* scanner, const char* word) {
  const long long count = scanner->NextInt((std::string("the number of ") + word).c_str());
  std::string_view token;
  if (!scanner->Next(&token) || token != word) {
    ThrowExpected(scanner->Where(), std::string("'") + word + "' after the count",
                  "'" + Quote(token) + "'");
  }
  if (count < 1 || count > kMaxSide) {
    ThrowExpected(scanner->Where(), std::string("a number of ") + word + " in [1, " +
                                        std::to_string(kMaxSide) + "]",
                  std::to_string(count));
  }
  return count;
}

// true when `a` and `b` have the same length and differ in exactly one character, a digit in both.
bool DifferByOneDigit(const std::string& a, const std::string& b) {
  if (a.size() != b.size()) return false;
  int differences = 0;
  for (size_t i = 0; i < a.size(); ++i) {
    if (a[i] == b[i]) continue;
    if (!std::isdigit(static_cast<unsigned char>(a[i])) ||
        !std::isdigit(static_cast<unsigned char>(b[i]))) {
      return false;
    }
    ++differences;
  }
  return differences == 1;
}

std::string AbsStem(const std::string& filename) {
  for (const char* suffix : {".abs.gz", ".abs"}) {
    if (EndsWithNoCase(filename, suffix)) {
      return filename.substr(0, filename.size() - std::string(suffix).size());
    }
  }
  return std::filesystem::path(filename).stem().string();
}

}  // namespace

void RangeImage::CheckConsistent() const {
  CHECK_GE(rows, 0);
  CHECK_GE(cols, 0);
  CHECK_EQ(valid.size(), static_cast<size_t>(rows) * cols);
  CHECK_EQ(xyz.rows(), static_cast<Eigen::Index>(rows) * cols);
}

void RangeTriangulationOptions::Check() const {
  if (!(max_edge_factor > 1.5)) {
    ThrowExpected("RangeTriangulationOptions.max_edge_factor", "a value > 1.5",
                  std::to_string(max_edge_factor));
  }
}

RangeImage ReadFrgcAbs(const std::string& path) {
  const std::string text = ReadFileMaybeGzip(path, kMaxTextBytes);
  TokenScanner scanner(text, path);
  if (scanner.AtEnd()) ThrowExpected(path + ":1", "an FRGC .abs header ('R rows')", "an empty file");
  RangeImage image;
  image.rows = static_cast<int>(ReadHeaderCount(&scanner, "rows"));
  image.cols = static_cast<int>(ReadHeaderCount(&scanner, "columns"));
  // Third header line: "pixels (flag X Y Z):"; accept any spelling up to the end of that line.
  std::string_view token;
  if (!scanner.Next(&token) || token != "pixels") {
    ThrowExpected(scanner.Where(), "'pixels (flag X Y Z):'", "'" + Quote(token) + "'");
  }
  scanner.SkipLine();
  const size_t n = static_cast<size_t>(image.rows) * image.cols;
  // Every value takes at least two bytes ("0 "); a header promising more cannot be satisfied.
  if (n * 4 * 2 > text.size() + 8) {
    ThrowExpected(path, std::to_string(4 * n) + " values for " + std::to_string(image.rows) +
                            " x " + std::to_string(image.cols) + " pixels (the header's counts)",
                  "a file of only " + std::to_string(text.size()) + " bytes");
  }
  image.valid.resize(n);
  image.xyz.resize(static_cast<Eigen::Index>(n), 3);
  size_t read = 0;
  auto count_error = [&](const char* block) {
    ThrowExpected(scanner.Where(),
                  std::to_string(n) + " " + block + " values (rows*columns from the header)",
                  "only " + std::to_string(read) + " before the end of the file");
  };
  for (read = 0; read < n; ++read) {
    if (scanner.AtEnd()) count_error("flag");
    const long long flag = scanner.NextInt("a pixel flag");
    if (flag != 0 && flag != 1) {
      ThrowExpected(scanner.Where(), "a pixel flag 0 or 1", std::to_string(flag));
    }
    image.valid[read] = static_cast<std::uint8_t>(flag);
  }
  const char* blocks[3] = {"X", "Y", "Z"};
  for (int axis = 0; axis < 3; ++axis) {
    for (read = 0; read < n; ++read) {
      if (scanner.AtEnd()) count_error(blocks[axis]);
      image.xyz(static_cast<Eigen::Index>(read), axis) =
          scanner.NextDouble((std::string("an ") + blocks[axis] + " value").c_str());
    }
  }
  if (!scanner.AtEnd()) {
    scanner.Next(&token);
    ThrowExpected(scanner.Where(),
                  "the end of the file after 4 x " + std::to_string(n) +
                      " values (rows*columns from the header)",
                  "more: '" + Quote(token) + "'");
  }
  for (size_t i = 0; i < n; ++i) {
    // Some writers flag a pixel valid but store the invalid marker; treat it as invalid.
    if (image.valid[i] && image.xyz(static_cast<Eigen::Index>(i), 2) == kInvalidValue) {
      image.valid[i] = 0;
    }
  }
  return image;
}

void WriteFrgcAbs(const std::string& path, const RangeImage& image) {
  image.CheckConsistent();
  std::string text;
  text += std::to_string(image.rows) + " rows\n" + std::to_string(image.cols) +
          " columns\npixels (flag X Y Z):\n";
  const size_t n = image.valid.size();
  for (size_t i = 0; i < n; ++i) {
    text += image.valid[i] ? '1' : '0';
    text += (i + 1 == n) ? '\n' : ' ';
  }
  char buffer[32];
  for (int axis = 0; axis < 3; ++axis) {
    for (size_t i = 0; i < n; ++i) {
      const double value = image.valid[i] ? image.xyz(static_cast<Eigen::Index>(i), axis)
                                          : kInvalidValue;
      std::snprintf(buffer, sizeof(buffer), "%.17g", value);
      text += buffer;
      text += (i + 1 == n) ? '\n' : ' ';
    }
  }
  if (EndsWithNoCase(path, ".gz")) {
    WriteFileAtomically(path, GzipCompress(text), /*binary=*/true);
  } else {
    WriteFileAtomically(path, text, /*binary=*/true);
  }
}

Mesh RangeImageToMesh(const RangeImage& image, const RangeTriangulationOptions& options) {
  image.CheckConsistent();
  options.Check();
  const int rows = image.rows;
  const int cols = image.cols;
  std::vector<int> vertex_of_pixel(image.valid.size(), -1);
  Mesh mesh;
  int num_vertices = 0;
  for (size_t i = 0; i < image.valid.size(); ++i) {
    if (image.valid[i]) vertex_of_pixel[i] = num_vertices++;
  }
  mesh.positions.resize(num_vertices, 3);
  mesh.pixels.resize(num_vertices, 2);
  for (int r = 0; r < rows; ++r) {
    for (int c = 0; c < cols; ++c) {
      const int v = vertex_of_pixel[static_cast<size_t>(r) * cols + c];
      if (v < 0) continue;
      mesh.positions.row(v) = image.xyz.row(static_cast<Eigen::Index>(r) * cols + c);
      mesh.pixels.row(v) << r, c;
    }
  }
  auto distance = [&](int a, int b) {
    return (mesh.positions.row(a) - mesh.positions.row(b)).norm();
  };
  // Median spacing between 4-neighbour valid pixels.
  std::vector<double> spacings;
  for (int r = 0; r < rows; ++r) {
    for (int c = 0; c < cols; ++c) {
      const int v = vertex_of_pixel[static_cast<size_t>(r) * cols + c];
      if (v < 0) continue;
      if (c + 1 < cols) {
        const int right = vertex_of_pixel[static_cast<size_t>(r) * cols + c + 1];
        if (right >= 0) spacings.push_back(distance(v, right));
      }
      if (r + 1 < rows) {
        const int down = vertex_of_pixel[static_cast<size_t>(r + 1) * cols + c];
        if (down >= 0) spacings.push_back(distance(v, down));
      }
    }
  }
  std::vector<Eigen::Vector3i> triangles;
  if (!spacings.empty()) {
    std::nth_element(spacings.begin(), spacings.begin() + spacings.size() / 2, spacings.end());
    const double max_edge = options.max_edge_factor * spacings[spacings.size() / 2];
    auto add = [&](int a, int b, int c) {
      if (distance(a, b) > max_edge || distance(b, c) > max_edge || distance(c, a) > max_edge) {
        return;
      }
      triangles.emplace_back(a, b, c);
    };
    for (int r = 0; r + 1 < rows; ++r) {
      for (int c = 0; c + 1 < cols; ++c) {
        const int a = vertex_of_pixel[static_cast<size_t>(r) * cols + c];
        const int b = vertex_of_pixel[static_cast<size_t>(r) * cols + c + 1];
        const int e = vertex_of_pixel[static_cast<size_t>(r + 1) * cols + c];
        const int d = vertex_of_pixel[static_cast<size_t>(r + 1) * cols + c + 1];
        const int valid_count = (a >= 0) + (b >= 0) + (e >= 0) + (d >= 0);
        if (valid_count == 4) {
          add(a, e, b);
          add(b, e, d);
        } else if (valid_count == 3) {
          // Cyclic order a, e, d, b with the missing corner left out.
          int corners[4] = {a, e, d, b};
          int kept[3];
          int k = 0;
          for (int corner : corners) {
            if (corner >= 0) kept[k++] = corner;
          }
          add(kept[0], kept[1], kept[2]);
        }
      }
    }
  }
  mesh.triangles.resize(static_cast<Eigen::Index>(triangles.size()), 3);
  for (size_t f = 0; f < triangles.size(); ++f) {
    mesh.triangles.row(static_cast<Eigen::Index>(f)) = triangles[f].transpose();
  }
  return mesh;
}

std::string FindFrgcCompanionImage(const std::string& abs_path) {
  namespace fs = std::filesystem;
  const fs::path path(abs_path);
  const fs::path folder = path.has_parent_path() ? path.parent_path() : fs::path(".");
  const std::string stem = AbsStem(path.filename().string());
  std::error_code error;
  for (const char* extension : {".ppm", ".PPM"}) {
    const fs::path same = folder / (stem + extension);
    if (fs::is_regular_file(same, error)) return same.string();
  }
  std::vector<std::string> candidates;
  for (fs::directory_iterator it(folder, error), end; !error && it != end; it.increment(error)) {
    const fs::path& candidate = it->path();
    if (!EndsWithNoCase(candidate.filename().string(), ".ppm")) continue;
    if (DifferByOneDigit(candidate.stem().string(), stem)) candidates.push_back(candidate.string());
  }
  if (candidates.empty()) return "";
  std::sort(candidates.begin(), candidates.end());  // Deterministic choice among several.
  if (candidates.size() > 1) {
    LOG(WARNING) << abs_path << ": several colour photos differ by one digit; using "
                 << candidates.front();
  }
  return candidates.front();
}

Mesh ReadFrgcAbsMesh(const std::string& path, const RangeTriangulationOptions& options) {
  const RangeImage image = ReadFrgcAbs(path);
  Mesh mesh = RangeImageToMesh(image, options);
  const std::string photo_path = FindFrgcCompanionImage(path);
  if (photo_path.empty()) return mesh;
  Image photo;
  try {
    photo = ReadImage(photo_path);
  } catch (const InputError& error) {
    LOG(WARNING) << path << ": colour photo not usable, loading without colours: " << error.what();
    return mesh;
  }
  mesh.texture_path = photo_path;
  const int n = mesh.num_vertices();
  mesh.colors.resize(n, 3);
  mesh.uvs.resize(n, 2);
  for (int v = 0; v < n; ++v) {
    // Pixel centres map onto pixel centres when the photo has another resolution.
    const double u = (mesh.pixels(v, 1) + 0.5) / image.cols;
    const double t = (mesh.pixels(v, 0) + 0.5) / image.rows;
    mesh.uvs.row(v) << u, 1.0 - t;
    const int x = std::clamp(static_cast<int>(u * photo.width), 0, photo.width - 1);
    const int y = std::clamp(static_cast<int>(t * photo.height), 0, photo.height - 1);
    const std::uint8_t* pixel = photo.at(x, y);
    for (int k = 0; k < 3; ++k) {
      mesh.colors(v, k) = pixel[photo.channels >= 3 ? k : 0] / 255.0;
    }
  }
  return mesh;
}

}  // namespace facefit
