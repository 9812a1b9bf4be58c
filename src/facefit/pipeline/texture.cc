#include "facefit/pipeline/texture.h"

#include <glog/logging.h>

#include <algorithm>
#include <cmath>
#include <deque>
#include <filesystem>
#include <limits>
#include <numeric>

#include "facefit/io/read_mesh.h"
#include "facefit/mesh/normals.h"
#include "facefit/render/rasterizer.h"
#include "facefit/util/atomic_file.h"
#include "facefit/util/errors.h"
#include "facefit/util/parallel.h"
#include "facefit/util/stopwatch.h"

namespace facefit {
namespace {

namespace fs = std::filesystem;

// Disjoint sets over scan triangles (charts).
class UnionFind {
 public:
  explicit UnionFind(int n) : parent_(n) { std::iota(parent_.begin(), parent_.end(), 0); }
  int Find(int a) {
    while (parent_[a] != a) a = parent_[a] = parent_[parent_[a]];
    return a;
  }
  void Union(int a, int b) { parent_[Find(a)] = Find(b); }

 private:
  std::vector<int> parent_;
};

// Row of mesh.uvs at corner k of triangle t.
int UvIndex(const Mesh& mesh, int t, int k) {
  return mesh.has_per_corner_uvs() ? mesh.uv_triangles(t, k) : mesh.triangles(t, k);
}

// Largest |delta uv| / |delta x| over the triangle's edges; infinity for non-finite UVs.
double UvStretch(const Mesh& mesh, int t) {
  double stretch = 0.0;
  for (int k = 0; k < 3; ++k) {
    const int a = mesh.triangles(t, k), b = mesh.triangles(t, (k + 1) % 3);
    const double duv =
        (mesh.uvs.row(UvIndex(mesh, t, k)) - mesh.uvs.row(UvIndex(mesh, t, (k + 1) % 3))).norm();
    const double dx = (mesh.positions.row(a) - mesh.positions.row(b)).norm();
    if (!std::isfinite(duv)) return std::numeric_limits<double>::infinity();
    if (dx > 0.0) stretch = std::max(stretch, duv / dx);
  }
  return stretch;
}

Eigen::Vector3d Clamp01(const Eigen::Vector3d& c) { return c.cwiseMax(0.0).cwiseMin(1.0); }

std::uint8_t ToByte(double c) {
  return static_cast<std::uint8_t>(std::lround(std::clamp(c, 0.0, 1.0) * 255.0));
}

// One closest-point sample of the atlas lattice.
struct LatticeSample {
  bool valid = false;
  int chart = -1;
  Eigen::Vector2d uv = Eigen::Vector2d::Zero();
  Eigen::Vector3d color = Eigen::Vector3d::Zero();
};

// Fills every texel with filled[texel] false from its nearest filled texel (breadth first over
// 4-neighbours), so the charts' edge colours run on over the whole image.
void Dilate(Image* image, std::vector<bool> filled) {
  const int w = image->width, h = image->height;
  std::deque<int> queue;
  for (int i = 0; i < w * h; ++i) {
    if (filled[i]) queue.push_back(i);
  }
  if (queue.empty()) return;
  while (!queue.empty()) {
    const int i = queue.front();
    queue.pop_front();
    const int x = i % w, y = i / w;
    const int neighbours[4][2] = {{x - 1, y}, {x + 1, y}, {x, y - 1}, {x, y + 1}};
    for (const auto& n : neighbours) {
      if (n[0] < 0 || n[0] >= w || n[1] < 0 || n[1] >= h) continue;
      const int j = n[1] * w + n[0];
      if (filled[j]) continue;
      filled[j] = true;
      std::copy_n(image->pixels.data() + 3 * static_cast<size_t>(i), 3,
                  image->pixels.data() + 3 * static_cast<size_t>(j));
      queue.push_back(j);
    }
  }
}

// Texel-space corners of triangle f's UVs: x = u S - 0.5, y = (1 - v) S - 0.5 (texel centres at
// integers, v up).
Eigen::Matrix<double, 3, 2> TexelCorners(const Mesh& mesh, int f, int size) {
  Eigen::Matrix<double, 3, 2> corners;
  for (int k = 0; k < 3; ++k) {
    const Eigen::Vector2d uv = mesh.uvs.row(UvIndex(mesh, f, k)).transpose();
    corners.row(k) << uv.x() * size - 0.5, (1.0 - uv.y()) * size - 0.5;
  }
  return corners;
}

// Calls visit(x, y, b) for every texel centre inside the triangle in rows [row_begin, row_end),
// b its barycentric weights.
template <typename Visit>
void RasterizeTriangle(const Eigen::Matrix<double, 3, 2>& c, int size, int row_begin, int row_end,
                       const Visit& visit) {
  const double area =
      (c(1, 0) - c(0, 0)) * (c(2, 1) - c(0, 1)) - (c(2, 0) - c(0, 0)) * (c(1, 1) - c(0, 1));
  if (!(std::abs(area) > 1e-12)) return;
  const int x0 = std::max(0, static_cast<int>(std::ceil(c.col(0).minCoeff())));
  const int x1 = std::min(size - 1, static_cast<int>(std::floor(c.col(0).maxCoeff())));
  const int y0 = std::max(row_begin, static_cast<int>(std::ceil(c.col(1).minCoeff())));
  const int y1 = std::min(row_end - 1, static_cast<int>(std::floor(c.col(1).maxCoeff())));
  constexpr double kEdgeSlack = 1e-9;  // Texel centres on a shared edge belong to both.
  for (int y = y0; y <= y1; ++y) {
    for (int x = x0; x <= x1; ++x) {
      Eigen::Vector3d b;
      for (int k = 0; k < 3; ++k) {
        const int i = (k + 1) % 3, j = (k + 2) % 3;
        b[k] = ((c(j, 0) - c(i, 0)) * (y - c(i, 1)) - (x - c(i, 0)) * (c(j, 1) - c(i, 1))) / area;
      }
      if (b.minCoeff() < -kEdgeSlack) continue;
      visit(x, y, b);
    }
  }
}

// Whether a closest point counts (the fit's rules), and what the scan shows there.
LatticeSample SampleAt(const SurfacePoint& p, const Eigen::Vector3d& normal,
                       const ScanAppearance& appearance, const TextureSampleRules& rules) {
  const double cos_max = std::cos(rules.max_normal_angle_deg * M_PI / 180.0);
  const double normal_norm = normal.norm();
  LatticeSample sample;
  sample.valid = (rules.max_distance <= 0.0 || p.distance <= rules.max_distance) &&
                 !(rules.reject_scan_boundary && p.on_boundary) &&
                 (rules.max_normal_angle_deg >= 180.0 || normal_norm == 0.0 ||
                  normal.dot(p.normal) >= cos_max * normal_norm);
  if (!sample.valid) return sample;
  sample.chart = appearance.has_image() ? appearance.triangle_chart()[p.triangle] : -1;
  if (sample.chart >= 0) sample.uv = appearance.UvAt(p.triangle, p.barycentric);
  sample.color = appearance.ColorAt(p.triangle, p.barycentric);
  return sample;
}

// Step 4 of the file comment. `closest`: the fitted vertices' closest points (the lattice's
// corners); `colors`: the eq.-6 colours. Sets atlas, atlas_scan_fraction and atlas_samples.
void BakeAtlas(const Mesh& fitted, const std::vector<SurfacePoint>& closest,
               const SurfaceIndex& scan_index, const ScanAppearance& appearance,
               const Points& colors, const TextureSampleRules& rules, const TextureOptions& options,
               TextureResult* result) {
  const int size = options.atlas_size;
  const int num_triangles = fitted.num_triangles();
  const Points normals =
      fitted.has_normals() ? fitted.normals : VertexNormals(fitted.positions, fitted.triangles);
  std::vector<LatticeSample> corner_samples(fitted.num_vertices());
  for (int v = 0; v < fitted.num_vertices(); ++v) {
    corner_samples[v] = SampleAt(closest[v], normals.row(v).transpose(), appearance, rules);
  }
  // Lattice (i, j), i + j <= n, of triangle f at barycentric (1 - (i + j) / n, i / n, j / n);
  // row i starts at offset[f] + i (n + 1) - i (i - 1) / 2. Its corners are the vertices' samples.
  std::vector<int> segments(num_triangles), offset(num_triangles + 1, 0);
  for (int f = 0; f < num_triangles; ++f) {
    const Eigen::Matrix<double, 3, 2> c = TexelCorners(fitted, f, size);
    double longest = 0.0;
    for (int k = 0; k < 3; ++k) longest = std::max(longest, (c.row(k) - c.row((k + 1) % 3)).norm());
    segments[f] = std::max(1, static_cast<int>(std::ceil(longest / options.atlas_sample_spacing)));
    offset[f + 1] = offset[f] + (segments[f] + 1) * (segments[f] + 2) / 2;
  }
  std::vector<LatticeSample> samples(offset[num_triangles]);
  std::vector<int> queries(num_triangles, 0);
  ParallelChunks(num_triangles, 64, [&](int begin, int end) {
    for (int f = begin; f < end; ++f) {
      const int n = segments[f];
      int index = offset[f];
      // A triangle with no valid corner lies beyond the scan's outline or in a hole: its
      // lattice stays invalid (eq.-6 colours) without queries, ~40% of them on a face scan.
      bool any_valid = false;
      for (int k = 0; k < 3; ++k)
        any_valid = any_valid || corner_samples[fitted.triangles(f, k)].valid;
      if (!any_valid) continue;
      for (int i = 0; i <= n; ++i) {
        for (int j = 0; j <= n - i; ++j, ++index) {
          const int corner = i == n ? 1 : j == n ? 2 : (i == 0 && j == 0) ? 0 : -1;
          if (corner >= 0) {
            samples[index] = corner_samples[fitted.triangles(f, corner)];
            continue;
          }
          const Eigen::Vector3d b(1.0 - double(i + j) / n, double(i) / n, double(j) / n);
          Eigen::Vector3d q = Eigen::Vector3d::Zero(), normal = Eigen::Vector3d::Zero();
          for (int k = 0; k < 3; ++k) {
            q += b[k] * fitted.positions.row(fitted.triangles(f, k)).transpose();
            normal += b[k] * normals.row(fitted.triangles(f, k)).transpose();
          }
          samples[index] = SampleAt(scan_index.Closest(q), normal, appearance, rules);
          ++queries[f];
        }
      }
    }
  });
  result->atlas_samples =
      std::accumulate(queries.begin(), queries.end(), 0) + fitted.num_vertices();

  // Rasterised in bands of rows, one per thread, so no texel is written by two threads.
  Image atlas(size, size, 3, 0);
  enum Source : std::uint8_t { kNone, kSolution, kScan };
  std::vector<std::uint8_t> source(static_cast<size_t>(size) * size, kNone);
  ParallelChunks(size, 64, [&](int row_begin, int row_end) {
    for (int f = 0; f < num_triangles; ++f) {
      const int n = segments[f];
      const auto at = [&](int i, int j) -> const LatticeSample& {
        return samples[offset[f] + i * (n + 1) - i * (i - 1) / 2 + j];
      };
      RasterizeTriangle(
          TexelCorners(fitted, f, size), size, row_begin, row_end,
          [&](int x, int y, const Eigen::Vector3d& b) {
            const double s = b[1] * n, t = b[2] * n;
            const int i = std::clamp(static_cast<int>(std::floor(s)), 0, n - 1);
            const int j = std::clamp(static_cast<int>(std::floor(t)), 0, n - 1 - i);
            const double fs = s - i, ft = t - j;
            const LatticeSample* cell[3];
            Eigen::Vector3d w;
            if (fs + ft > 1.0 && i + j + 2 <= n) {
              cell[0] = &at(i + 1, j + 1), cell[1] = &at(i, j + 1), cell[2] = &at(i + 1, j);
              w << fs + ft - 1.0, 1.0 - fs, 1.0 - ft;
            } else {
              cell[0] = &at(i, j), cell[1] = &at(i + 1, j), cell[2] = &at(i, j + 1);
              w << 1.0 - fs - ft, fs, ft;
            }
            Eigen::Vector3d color;
            const size_t texel = static_cast<size_t>(y) * size + x;
            if (cell[0]->valid && cell[1]->valid && cell[2]->valid) {
              if (cell[0]->chart >= 0 && cell[0]->chart == cell[1]->chart &&
                  cell[0]->chart == cell[2]->chart) {
                color = appearance.SampleImage(w[0] * cell[0]->uv + w[1] * cell[1]->uv +
                                               w[2] * cell[2]->uv);
              } else {
                color = w[0] * cell[0]->color + w[1] * cell[1]->color + w[2] * cell[2]->color;
              }
              source[texel] = kScan;
            } else {
              color.setZero();
              for (int k = 0; k < 3; ++k)
                color += b[k] * colors.row(fitted.triangles(f, k)).transpose();
              source[texel] = kSolution;
            }
            std::uint8_t* pixel = atlas.at(x, y);
            for (int k = 0; k < 3; ++k) pixel[k] = ToByte(color[k]);
          });
    }
  });
  long long covered = 0, from_scan = 0;
  std::vector<bool> filled(source.size());
  for (size_t texel = 0; texel < source.size(); ++texel) {
    filled[texel] = source[texel] != kNone;
    covered += filled[texel];
    from_scan += source[texel] == kScan;
  }
  result->atlas_scan_fraction = covered > 0 ? double(from_scan) / covered : 0.0;
  if (covered == 0) {
    // No UV triangle covers a texel centre (UVs outside [0, 1], or all degenerate): the face's
    // mean colour rather than black.
    const Eigen::Vector3d mean = colors.colwise().mean().transpose();
    for (size_t texel = 0; texel < source.size(); ++texel) {
      for (int k = 0; k < 3; ++k) atlas.pixels[3 * texel + k] = ToByte(mean[k]);
    }
  }
  Dilate(&atlas, std::move(filled));
  result->atlas = std::move(atlas);
}

}  // namespace

void TextureOptions::Check() const {
  if (atlas_size < 64 || atlas_size > 8192) {
    ThrowExpected("atlas_size", "a side in [64, 8192] texels", std::to_string(atlas_size));
  }
  if (!(atlas_sample_spacing >= 1.0 && atlas_sample_spacing <= 64.0)) {
    ThrowExpected("atlas_sample_spacing", "texels in [1, 64]",
                  std::to_string(atlas_sample_spacing));
  }
  if (max_uv_charts < 1 || max_uv_charts > 256) {
    ThrowExpected("max_uv_charts", "a count in [1, 256]", std::to_string(max_uv_charts));
  }
  if (!(seam_stretch_ratio > 1.0)) {
    ThrowExpected("seam_stretch_ratio", "a ratio > 1", std::to_string(seam_stretch_ratio));
  }
}

ScanAppearance::ScanAppearance(const Mesh& scan, const std::string& scan_path,
                               const TextureOptions& options)
    : scan_(scan) {
  options.Check();
  std::string image_problem;
  if (scan.has_uvs() && !scan.texture_path.empty()) {
    try {
      image_ = ReadImage(scan.texture_path);
      image_path_ = scan.texture_path;
    } catch (const InputError& error) {
      image_problem = error.what();
    }
  } else if (scan.has_uvs()) {
    image_problem = "it has texture coordinates but names no texture image";
  }
  if (image_.empty() && !scan.has_colors()) {
    ThrowExpected(scan_path,
                  "a scan with vertex colours or a readable texture image (UVs and an image file)",
                  image_problem.empty() ? "neither" : "no vertex colours, and " + image_problem);
  }
  if (!image_problem.empty()) {
    warning_ = scan_path + ": " + image_problem + "; textured from its vertex colours only";
  }
  const int num_triangles = scan.num_triangles();
  triangle_chart_.assign(num_triangles, -1);
  if (image_.empty()) return;

  std::vector<double> stretch(num_triangles);
  for (int t = 0; t < num_triangles; ++t) stretch[t] = UvStretch(scan, t);
  std::vector<double> finite;
  for (double s : stretch) {
    if (std::isfinite(s) && s > 0.0) finite.push_back(s);
  }
  double median = 0.0;
  if (!finite.empty()) {
    std::nth_element(finite.begin(), finite.begin() + finite.size() / 2, finite.end());
    median = finite[finite.size() / 2];
  }
  std::vector<bool> straddles(num_triangles);
  for (int t = 0; t < num_triangles; ++t) {
    straddles[t] = !(stretch[t] <= options.seam_stretch_ratio * median);
    num_straddling_ += straddles[t];
  }
  // Triangles sharing an edge join one chart when neither straddles a seam and the edge's two
  // corners carry the same UVs on both sides.
  struct EdgeSide {
    long long key;
    int triangle, uv_low, uv_high;
  };
  std::vector<EdgeSide> sides;
  sides.reserve(3 * static_cast<size_t>(num_triangles));
  const long long n = scan.num_vertices();
  for (int t = 0; t < num_triangles; ++t) {
    if (straddles[t]) continue;
    for (int k = 0; k < 3; ++k) {
      int a = scan.triangles(t, k), b = scan.triangles(t, (k + 1) % 3);
      int ua = UvIndex(scan, t, k), ub = UvIndex(scan, t, (k + 1) % 3);
      if (a > b) {
        std::swap(a, b);
        std::swap(ua, ub);
      }
      sides.push_back({a * n + b, t, ua, ub});
    }
  }
  std::sort(sides.begin(), sides.end(),
            [](const EdgeSide& x, const EdgeSide& y) { return x.key < y.key; });
  UnionFind sets(num_triangles);
  for (size_t i = 0; i < sides.size();) {
    size_t j = i + 1;
    while (j < sides.size() && sides[j].key == sides[i].key) ++j;
    for (size_t k = i + 1; k < j; ++k) {
      // Equal values, not indices: writers may repeat a UV per corner.
      if (scan.uvs.row(sides[k].uv_low) == scan.uvs.row(sides[i].uv_low) &&
          scan.uvs.row(sides[k].uv_high) == scan.uvs.row(sides[i].uv_high)) {
        sets.Union(sides[i].triangle, sides[k].triangle);
      }
    }
    i = j;
  }
  std::vector<int> label(num_triangles, -1);
  for (int t = 0; t < num_triangles; ++t) {
    if (straddles[t]) continue;
    int& root_label = label[sets.Find(t)];
    if (root_label < 0) root_label = num_charts_++;
    triangle_chart_[t] = root_label;
  }
}

Eigen::Vector2d ScanAppearance::UvAt(int t, const Eigen::Vector3d& b) const {
  Eigen::Vector2d uv = Eigen::Vector2d::Zero();
  for (int k = 0; k < 3; ++k) uv += b[k] * scan_.uvs.row(UvIndex(scan_, t, k)).transpose();
  return uv;
}

Eigen::Vector3d ScanAppearance::SampleImage(const Eigen::Vector2d& uv) const {
  return SampleTexture(image_, uv.x(), uv.y(), /*repeat=*/false);
}

Eigen::Vector3d ScanAppearance::ColorAt(int t, const Eigen::Vector3d& b) const {
  if (!image_.empty()) {
    if (triangle_chart_[t] >= 0) return SampleImage(UvAt(t, b));
    // Across a seam the corners' UVs do not interpolate; their colours do.
    Eigen::Vector3d color = Eigen::Vector3d::Zero();
    for (int k = 0; k < 3; ++k) {
      color += b[k] * SampleImage(scan_.uvs.row(UvIndex(scan_, t, k)).transpose());
    }
    return color;
  }
  Eigen::Vector3d color = Eigen::Vector3d::Zero();
  for (int k = 0; k < 3; ++k) color += b[k] * scan_.colors.row(scan_.triangles(t, k)).transpose();
  return color;
}

TextureResult ReconstructTexture(const Mesh& fitted, const std::vector<PairStatus>& status,
                                 const SurfaceIndex& scan_index, const ScanAppearance& appearance,
                                 ShellSystem* system, double ks, double kb, double kc,
                                 const TextureSampleRules& rules, const TextureOptions& options) {
  options.Check();
  CHECK(system != nullptr);
  const int num_vertices = fitted.num_vertices();
  CHECK_EQ(static_cast<int>(status.size()), num_vertices);
  CHECK_EQ(system->num_vertices(), num_vertices);
  const Stopwatch stopwatch;
  TextureResult result;
  result.warning = appearance.warning();

  // 1. Targets at the fitted vertices' closest points.
  const std::vector<SurfacePoint> closest = scan_index.ClosestAll(fitted.positions);
  result.weights = Eigen::VectorXd::Zero(num_vertices);
  result.color_targets = Points::Zero(num_vertices, 3);
  std::vector<int> vertex_chart(num_vertices, -1);
  std::vector<int> chart_targets(appearance.num_charts(), 0);
  for (int i = 0; i < num_vertices; ++i) {
    if (status[i] != PairStatus::kAccepted) continue;
    const SurfacePoint& p = closest[i];
    result.weights[i] = 1.0;
    result.color_targets.row(i) = appearance.ColorAt(p.triangle, p.barycentric).transpose();
    if (appearance.has_image()) vertex_chart[i] = appearance.triangle_chart()[p.triangle];
    if (vertex_chart[i] >= 0) ++chart_targets[vertex_chart[i]];
  }
  result.num_targets = static_cast<int>(result.weights.sum());
  if (result.num_targets == 0) {
    throw InputError(
        "texture: no template vertex has an accepted pair on the scan to take a colour from");
  }

  // 2. Eq. 6: colours, and per chart (most targets first) its indicator and UV fields.
  std::vector<int> charts;
  for (int c = 0; c < appearance.num_charts(); ++c) {
    if (chart_targets[c] > 0) charts.push_back(c);
  }
  std::stable_sort(charts.begin(), charts.end(),
                   [&](int a, int b) { return chart_targets[a] > chart_targets[b]; });
  if (static_cast<int>(charts.size()) > options.max_uv_charts) charts.resize(options.max_uv_charts);
  result.num_charts_solved = static_cast<int>(charts.size());
  std::vector<int> slot(appearance.num_charts(), -1);
  for (size_t s = 0; s < charts.size(); ++s) slot[charts[s]] = static_cast<int>(s);
  Eigen::MatrixXd rhs = Eigen::MatrixXd::Zero(num_vertices, 3 + 3 * charts.size());
  rhs.leftCols(3) = result.color_targets;
  for (int i = 0; i < num_vertices; ++i) {
    if (vertex_chart[i] < 0 || slot[vertex_chart[i]] < 0) continue;
    const int col = 3 + 3 * slot[vertex_chart[i]];
    const SurfacePoint& p = closest[i];
    rhs(i, col) = 1.0;
    rhs.block<1, 2>(i, col + 1) = appearance.UvAt(p.triangle, p.barycentric).transpose();
  }
  system->Factorize(ks, kb, kc, result.weights);
  const Eigen::MatrixXd solution = system->Solve(rhs);
  result.colors.resize(num_vertices, 3);
  for (int i = 0; i < num_vertices; ++i) {
    result.colors.row(i) = Clamp01(solution.block<1, 3>(i, 0).transpose()).transpose();
  }

  // textured: each triangle's corners from the chart with the largest indicator there.
  result.textured = fitted;
  result.textured.colors = result.colors;
  result.textured.uvs.resize(0, 2);
  result.textured.uv_triangles.resize(0, 3);
  result.textured.texture_path.clear();
  if (!charts.empty()) {
    const int num_triangles = fitted.num_triangles();
    result.textured.uvs.resize(3 * num_triangles, 2);
    result.textured.uv_triangles.resize(num_triangles, 3);
    for (int f = 0; f < num_triangles; ++f) {
      int best = 0;
      double best_share = -std::numeric_limits<double>::infinity();
      for (size_t s = 0; s < charts.size(); ++s) {
        double share = 0.0;
        for (int k = 0; k < 3; ++k) share += solution(fitted.triangles(f, k), 3 + 3 * s);
        if (share > best_share) best_share = share, best = static_cast<int>(s);
      }
      // (u 1_c) / 1_c is a mean of chart c's targets around a corner; where the chart's share is
      // partial (its edge, a seam) that mean leans toward the chart's inside, so a corner whose
      // own target lies on the chart takes that instead. A corner with (almost) no share takes
      // the mean of the others: its ratio would divide by rounding.
      constexpr double kWholeShare = 0.99, kMinShare = 1e-3;
      Eigen::Vector2d corner_uv[3];
      bool has_share[3];
      Eigen::Vector2d mean = Eigen::Vector2d::Zero();
      int shared = 0;
      for (int k = 0; k < 3; ++k) {
        const int i = fitted.triangles(f, k);
        const double share = solution(i, 3 + 3 * best);
        has_share[k] = share > kMinShare || vertex_chart[i] == charts[best];
        if (!has_share[k]) continue;
        if (share < kWholeShare && vertex_chart[i] == charts[best]) {
          corner_uv[k] = rhs.block<1, 2>(i, 4 + 3 * best).transpose();
        } else {
          corner_uv[k] = solution.block<1, 2>(i, 4 + 3 * best).transpose() / share;
        }
        mean += corner_uv[k];
        ++shared;
      }
      if (shared > 0) mean /= shared;
      for (int k = 0; k < 3; ++k) {
        result.textured.uvs.row(3 * f + k) = (has_share[k] ? corner_uv[k] : mean).transpose();
        result.textured.uv_triangles(f, k) = 3 * f + k;
      }
    }
    result.textured.texture_path = appearance.image_path();
  }
  result.solve_seconds = stopwatch.Seconds();

  // 3. The atlas in the template's UV layout.
  const Stopwatch atlas_stopwatch;
  if (!fitted.has_uvs()) {
    result.atlas_warning =
        "the template has no texture coordinates, so there is no UV layout to bake an atlas into";
  } else {
    BakeAtlas(fitted, closest, scan_index, appearance, result.colors, rules, options, &result);
  }
  result.atlas_seconds = atlas_stopwatch.Seconds();
  result.seconds = stopwatch.Seconds();
  return result;
}

std::vector<std::string> WriteTextureOutputs(const std::string& dir, const Mesh& fitted,
                                             const TextureResult& result,
                                             const ScanAppearance& appearance) {
  MakeDirectories(dir);
  std::vector<std::string> written;
  const auto path = [&](const std::string& name) { return (fs::path(dir) / name).string(); };
  Mesh textured = result.textured;
  if (!textured.texture_path.empty()) {
    std::string extension = fs::path(textured.texture_path).extension().string();
    std::transform(extension.begin(), extension.end(), extension.begin(), ::tolower);
    // MeshLab and Blender open PNG and JPEG; a PPM (FRGC), TGA or BMP photo is converted.
    if (extension != ".png" && extension != ".jpg" && extension != ".jpeg") {
      WritePng(path("scan_texture.png"), appearance.image());
      written.push_back(path("scan_texture.png"));
      textured.texture_path = path("scan_texture.png");
    }
  }
  WriteMesh(path("textured.obj"), textured);
  written.push_back(path("textured.obj"));
  Mesh colored = fitted;
  colored.colors = result.colors;
  WriteMesh(path("colors.ply"), colored);
  written.push_back(path("colors.ply"));
  if (!result.atlas.empty()) {
    WritePng(path("atlas.png"), result.atlas);
    Mesh atlas_mesh = fitted;
    atlas_mesh.colors.resize(0, 3);
    atlas_mesh.texture_path = path("atlas.png");
    WriteMesh(path("atlas.obj"), atlas_mesh);
    written.push_back(path("atlas.png"));
    written.push_back(path("atlas.obj"));
  }
  return written;
}

std::vector<int> FirstCornerUvs(const Mesh& mesh) {
  std::vector<int> uvs(mesh.num_vertices(), -1);
  for (int f = 0; f < mesh.num_triangles(); ++f) {
    for (int k = 0; k < 3; ++k) {
      int& uv = uvs[mesh.triangles(f, k)];
      if (uv < 0) uv = UvIndex(mesh, f, k);
    }
  }
  return uvs;
}

double MeanColorError(const Points& a, const Points& b, const std::vector<bool>& keep) {
  CHECK(a.rows() == b.rows() && static_cast<Eigen::Index>(keep.size()) == a.rows());
  double sum = 0.0;
  int count = 0;
  for (int i = 0; i < a.rows(); ++i) {
    if (!keep[i]) continue;
    sum += (a.row(i) - b.row(i)).cwiseAbs().sum() / 3.0;
    ++count;
  }
  return count > 0 ? 255.0 * sum / count : std::numeric_limits<double>::quiet_NaN();
}

double MaskedPsnr(const Image& image, const Image& reference, const std::vector<bool>& mask) {
  CHECK(image.width == reference.width && image.height == reference.height);
  CHECK(image.channels >= 3 && reference.channels >= 3);
  double squared = 0.0;
  long long count = 0;
  for (int y = 0; y < image.height; ++y) {
    for (int x = 0; x < image.width; ++x) {
      if (!mask[static_cast<size_t>(y) * image.width + x]) continue;
      for (int k = 0; k < 3; ++k) {
        const double d = double(image.at(x, y)[k]) - double(reference.at(x, y)[k]);
        squared += d * d;
      }
      count += 3;
    }
  }
  if (count == 0 || squared == 0.0) return std::numeric_limits<double>::infinity();
  return 10.0 * std::log10(255.0 * 255.0 / (squared / count));
}

std::vector<bool> UvTriangleMask(const Mesh& mesh, int atlas_size, const std::vector<bool>& keep) {
  std::vector<bool> mask(static_cast<size_t>(atlas_size) * atlas_size, false);
  if (!mesh.has_uvs()) return mask;
  for (int f = 0; f < mesh.num_triangles(); ++f) {
    if (!keep.empty() && !keep[f]) continue;
    RasterizeTriangle(TexelCorners(mesh, f, atlas_size), atlas_size, 0, atlas_size,
                      [&](int x, int y, const Eigen::Vector3d&) {
                        mask[static_cast<size_t>(y) * atlas_size + x] = true;
                      });
  }
  return mask;
}

}  // namespace facefit
