#include "facefit/synth/scanner.h"

#include <glog/logging.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>

#include "facefit/util/errors.h"

namespace facefit {
namespace {

constexpr double kInfinity = std::numeric_limits<double>::infinity();
// Brightness factor of back faces in the photo (seen through openings, they are in shadow).
constexpr double kInsideShade = 0.15;

// Twice the signed area of (a, b, p), computed from the edge's vertices in a canonical order
// (lower vertex id first) so that two triangles sharing the edge get exactly opposite values.
double EdgeFunction(const Eigen::Vector2d& a, int a_id, const Eigen::Vector2d& b, int b_id,
                    const Eigen::Vector2d& p) {
  if (a_id > b_id) return -EdgeFunction(b, b_id, a, a_id, p);
  return (b.x() - a.x()) * (p.y() - a.y()) - (b.y() - a.y()) * (p.x() - a.x());
}

void CheckRange(const std::string& field, double value, double low, double high,
                bool low_open = false) {
  const bool ok = (low_open ? value > low : value >= low) && value <= high;
  if (!ok) {
    ThrowExpected("ScannerOptions." + field,
                  std::string("a value in ") + (low_open ? "(" : "[") + std::to_string(low) + ", " +
                      std::to_string(high) + "]",
                  std::to_string(value));
  }
}

// Offsets of the pixels a spike cluster grows over, nearest first (ties in raster order), within
// a radius of 3 pixels: 29 offsets, more than ScannerOptions::spike_cluster_pixels allows.
const std::vector<Eigen::Vector2i>& ClusterOffsets() {
  static const std::vector<Eigen::Vector2i> offsets = [] {
    std::vector<Eigen::Vector2i> all;
    for (int dr = -3; dr <= 3; ++dr) {
      for (int dc = -3; dc <= 3; ++dc) {
        if (dr * dr + dc * dc <= 9) all.emplace_back(dr, dc);
      }
    }
    std::stable_sort(all.begin(), all.end(), [](const Eigen::Vector2i& a, const Eigen::Vector2i& b) {
      return a.squaredNorm() < b.squaredNorm();
    });
    return all;
  }();
  return offsets;
}

// Turns round(spike_fraction * valid pixels) valid pixels into spikes (ScannerOptions): cluster
// seeds uniform over the valid pixels, each cluster grown over its nearest valid, not yet spiked
// neighbours. Draws nothing when spike_fraction is 0.
void AddSpikes(const ScannerOptions& options, const RangeCamera& camera, const RayHits& hits,
               Random* random, RangeScan* scan) {
  const int num_pixels = hits.num_pixels();
  scan->spikes.assign(num_pixels, 0);
  if (options.spike_fraction <= 0.0) return;
  std::vector<int> valid;
  for (int pixel = 0; pixel < num_pixels; ++pixel) {
    if (scan->image.valid[pixel]) valid.push_back(pixel);
  }
  const int target = static_cast<int>(std::lround(options.spike_fraction * valid.size()));
  const double log_range = std::log(options.spike_max_mm / options.spike_min_mm);
  // spike_fraction <= 0.2 keeps at least 80% of the seeds drawn free, so this ends quickly.
  while (scan->spike_pixels < target) {
    const int seed = valid[random->UniformInt(static_cast<int>(valid.size()))];
    if (scan->spikes[seed]) continue;
    const int size = 1 + random->UniformInt(options.spike_cluster_pixels);
    const double magnitude = options.spike_min_mm * std::exp(log_range * random->Uniform());
    const double sign = random->Uniform() < 0.5 ? -1.0 : 1.0;
    const int sr = seed / camera.cols, sc = seed % camera.cols;
    int grown = 0;
    for (const Eigen::Vector2i& offset : ClusterOffsets()) {
      if (grown == size || scan->spike_pixels == target) break;
      const int r = sr + offset.x(), c = sc + offset.y();
      if (r < 0 || c < 0 || r >= camera.rows || c >= camera.cols) continue;
      const int pixel = r * camera.cols + c;
      if (!scan->image.valid[pixel] || scan->spikes[pixel]) continue;
      double t = hits.depth[pixel] + sign * magnitude;
      // A spike toward the camera cannot pass it: a very near surface gets the far one instead.
      if (t <= 0.0) t = hits.depth[pixel] + magnitude;
      scan->image.xyz.row(pixel) = (t * camera.RayDirection(r, c)).transpose();
      scan->spikes[pixel] = 1;
      ++scan->spike_pixels;
      ++grown;
    }
  }
}

}  // namespace

Eigen::Vector3d RangeCamera::RayDirection(int row, int col) const {
  return Eigen::Vector3d((col + 0.5 - 0.5 * cols) / focal_px, -(row + 0.5 - 0.5 * rows) / focal_px,
                         -1.0)
      .normalized();
}

Eigen::Vector2d RangeCamera::Project(const Eigen::Vector3d& point) const {
  return Eigen::Vector2d(0.5 * cols + focal_px * point.x() / -point.z(),
                         0.5 * rows - focal_px * point.y() / -point.z());
}

RayHits CastRays(const std::vector<SceneSurface>& scene, const RangeCamera& camera) {
  RayHits hits;
  hits.rows = camera.rows;
  hits.cols = camera.cols;
  const int num_pixels = camera.rows * camera.cols;
  hits.depth.assign(num_pixels, kInfinity);
  hits.surface.assign(num_pixels, -1);
  hits.triangle.assign(num_pixels, -1);
  hits.barycentric = Points::Zero(num_pixels, 3);
  hits.normal = Points::Zero(num_pixels, 3);
  std::vector<Eigen::Vector3d> rays(num_pixels);
  for (int r = 0; r < camera.rows; ++r) {
    for (int c = 0; c < camera.cols; ++c) rays[r * camera.cols + c] = camera.RayDirection(r, c);
  }
  for (int k = 0; k < static_cast<int>(scene.size()); ++k) {
    const Mesh& mesh = scene[k].mesh;
    const int n = mesh.num_vertices();
    std::vector<Eigen::Vector2d> projected(n);
    std::vector<bool> in_front(n);
    for (int i = 0; i < n; ++i) {
      const Eigen::Vector3d p = mesh.positions.row(i).transpose();
      in_front[i] = p.z() < 0.0;
      if (in_front[i]) projected[i] = camera.Project(p);
    }
    for (int f = 0; f < mesh.num_triangles(); ++f) {
      const int ia = mesh.triangles(f, 0), ib = mesh.triangles(f, 1), ic = mesh.triangles(f, 2);
      if (!in_front[ia] || !in_front[ib] || !in_front[ic]) continue;
      const Eigen::Vector2d& a = projected[ia];
      const Eigen::Vector2d& b = projected[ib];
      const Eigen::Vector2d& c = projected[ic];
      const double area = (b.x() - a.x()) * (c.y() - a.y()) - (b.y() - a.y()) * (c.x() - a.x());
      if (area == 0.0) continue;  // Seen exactly edge-on: no ray passes through its interior.
      const double orientation = area > 0.0 ? 1.0 : -1.0;
      const int c0 = std::max(0, static_cast<int>(std::floor(std::min({a.x(), b.x(), c.x()}) - 0.5)));
      const int c1 = std::min(camera.cols - 1,
                              static_cast<int>(std::ceil(std::max({a.x(), b.x(), c.x()}) - 0.5)));
      const int r0 = std::max(0, static_cast<int>(std::floor(std::min({a.y(), b.y(), c.y()}) - 0.5)));
      const int r1 = std::min(camera.rows - 1,
                              static_cast<int>(std::ceil(std::max({a.y(), b.y(), c.y()}) - 0.5)));
      if (c0 > c1 || r0 > r1) continue;
      const Eigen::Vector3d va = mesh.positions.row(ia).transpose();
      const Eigen::Vector3d vb = mesh.positions.row(ib).transpose();
      const Eigen::Vector3d vc = mesh.positions.row(ic).transpose();
      const Eigen::Vector3d normal = (vb - va).cross(vc - va);
      const double plane = normal.dot(va);
      for (int r = r0; r <= r1; ++r) {
        for (int col = c0; col <= c1; ++col) {
          const Eigen::Vector2d p(col + 0.5, r + 0.5);
          if (orientation * EdgeFunction(a, ia, b, ib, p) < 0.0) continue;
          if (orientation * EdgeFunction(b, ib, c, ic, p) < 0.0) continue;
          if (orientation * EdgeFunction(c, ic, a, ia, p) < 0.0) continue;
          const int pixel = r * camera.cols + col;
          const double along = normal.dot(rays[pixel]);
          if (along == 0.0) continue;
          const double t = plane / along;
          if (!(t > 0.0) || t >= hits.depth[pixel]) continue;
          hits.depth[pixel] = t;
          hits.surface[pixel] = k;
          hits.triangle[pixel] = f;
        }
      }
    }
  }
  for (int pixel = 0; pixel < num_pixels; ++pixel) {
    if (hits.surface[pixel] < 0) continue;
    const Mesh& mesh = scene[hits.surface[pixel]].mesh;
    const int f = hits.triangle[pixel];
    const Eigen::Vector3d va = mesh.positions.row(mesh.triangles(f, 0)).transpose();
    const Eigen::Vector3d vb = mesh.positions.row(mesh.triangles(f, 1)).transpose();
    const Eigen::Vector3d vc = mesh.positions.row(mesh.triangles(f, 2)).transpose();
    const Eigen::Vector3d normal = (vb - va).cross(vc - va);
    const Eigen::Vector3d x = hits.depth[pixel] * rays[pixel];
    const double squared = normal.squaredNorm();
    const double la = (vb - x).cross(vc - x).dot(normal) / squared;
    const double lb = (vc - x).cross(va - x).dot(normal) / squared;
    hits.barycentric.row(pixel) << la, lb, 1.0 - la - lb;
    hits.normal.row(pixel) = normal.normalized().transpose();
  }
  return hits;
}

void ScannerOptions::Check() const {
  CheckRange("rows", rows, 8, 8192);
  CheckRange("cols", cols, 8, 8192);
  CheckRange("pixel_size_mm", pixel_size_mm, 0.0, 100.0, /*low_open=*/true);
  CheckRange("distance_mm", distance_mm, 50.0, 100000.0);
  CheckRange("grazing_angle_deg", grazing_angle_deg, 0.0, 90.0, /*low_open=*/true);
  CheckRange("noise_sigma_mm", noise_sigma_mm, 0.0, 100.0);
  CheckRange("hole_count", hole_count, 0, 1000);
  CheckRange("hole_radius_mm", hole_radius_mm, 0.0, 1000.0);
  CheckRange("spike_fraction", spike_fraction, 0.0, 0.2);
  CheckRange("spike_min_mm", spike_min_mm, 0.0, 1000.0, /*low_open=*/true);
  CheckRange("spike_max_mm", spike_max_mm, spike_min_mm, 1000.0);
  CheckRange("spike_cluster_pixels", spike_cluster_pixels, 1, 25);
}

RangeCamera ScannerOptions::Camera() const {
  RangeCamera camera;
  camera.rows = rows;
  camera.cols = cols;
  camera.focal_px = distance_mm / pixel_size_mm;
  return camera;
}

RangeScan ScanScene(const std::vector<SceneSurface>& scene, const ScannerOptions& options,
                    Random* random) {
  options.Check();
  for (const SceneSurface& surface : scene) {
    surface.mesh.CheckConsistent();
    CHECK(surface.color_coordinates.rows() == 0 ||
          surface.color_coordinates.rows() == surface.mesh.num_vertices());
    CHECK(surface.dropout_probability >= 0.0 && surface.dropout_probability <= 1.0);
    CHECK_GE(surface.noise_scale, 0.0);
  }
  const RangeCamera camera = options.Camera();
  const RayHits hits = CastRays(scene, camera);
  const int num_pixels = hits.num_pixels();

  RangeScan scan;
  scan.image.rows = camera.rows;
  scan.image.cols = camera.cols;
  scan.image.valid.assign(num_pixels, 0);
  scan.image.xyz = Points::Zero(num_pixels, 3);
  scan.labels.assign(num_pixels, -1);
  scan.exact_depth = hits.depth;
  scan.photo = Image(camera.cols, camera.rows, 3, 0);

  // Exact hits, their labels and colours; grazing-angle and material dropout.
  const double min_cos = std::cos(options.grazing_angle_deg * M_PI / 180.0);
  for (int pixel = 0; pixel < num_pixels; ++pixel) {
    const int k = hits.surface[pixel];
    if (k < 0) continue;
    const SceneSurface& surface = scene[k];
    ++scan.hit_pixels;
    scan.labels[pixel] = surface.label;
    const int f = hits.triangle[pixel];
    const Eigen::Vector3d w = hits.barycentric.row(pixel).transpose();
    Eigen::Vector3d color(0.5, 0.5, 0.5);
    if (surface.color && surface.color_coordinates.rows() > 0) {
      Eigen::Vector2d coordinates = Eigen::Vector2d::Zero();
      for (int corner = 0; corner < 3; ++corner) {
        coordinates += w[corner] * surface.color_coordinates.row(surface.mesh.triangles(f, corner)).transpose();
      }
      color = surface.color(coordinates);
    } else if (surface.mesh.has_colors()) {
      color.setZero();
      for (int corner = 0; corner < 3; ++corner) {
        color += w[corner] * surface.mesh.colors.row(surface.mesh.triangles(f, corner)).transpose();
      }
    }
    const Eigen::Vector3d ray = camera.RayDirection(pixel / camera.cols, pixel % camera.cols);
    const double facing = -hits.normal.row(pixel).dot(ray.transpose());
    // A back face is the inside of something (an open mouth, an eye socket): in shadow.
    if (facing < 0.0) color *= kInsideShade;
    std::uint8_t* rgb = scan.photo.at(pixel % camera.cols, pixel / camera.cols);
    for (int channel = 0; channel < 3; ++channel) {
      rgb[channel] = static_cast<std::uint8_t>(std::lround(255.0 * std::clamp(color[channel], 0.0, 1.0)));
    }
    if (facing < min_cos) {
      ++scan.grazing_dropped;
      continue;
    }
    if (surface.dropout_probability > 0.0 && random->Uniform() < surface.dropout_probability) {
      ++scan.material_dropped;
      continue;
    }
    scan.image.valid[pixel] = 1;
  }

  // Holes: centres drawn among valid pixels of surfaces that receive holes; the radius in pixels
  // follows from the depth at the centre.
  std::vector<int> candidates;
  for (int pixel = 0; pixel < num_pixels; ++pixel) {
    if (scan.image.valid[pixel] && scene[hits.surface[pixel]].receives_holes) candidates.push_back(pixel);
  }
  if (!candidates.empty() && options.hole_radius_mm > 0.0) {
    for (int hole = 0; hole < options.hole_count; ++hole) {
      const int centre = candidates[random->UniformInt(static_cast<int>(candidates.size()))];
      const double radius_px = options.hole_radius_mm * camera.focal_px / hits.depth[centre];
      const int cr = centre / camera.cols, cc = centre % camera.cols;
      const int reach = static_cast<int>(std::ceil(radius_px));
      for (int r = std::max(0, cr - reach); r <= std::min(camera.rows - 1, cr + reach); ++r) {
        for (int c = std::max(0, cc - reach); c <= std::min(camera.cols - 1, cc + reach); ++c) {
          const int pixel = r * camera.cols + c;
          if (!scan.image.valid[pixel]) continue;
          if (std::hypot(r - cr, c - cc) > radius_px) continue;
          scan.image.valid[pixel] = 0;
          ++scan.hole_dropped;
        }
      }
    }
  }

  // Depth noise along each valid pixel's ray.
  for (int pixel = 0; pixel < num_pixels; ++pixel) {
    if (!scan.image.valid[pixel]) continue;
    const double sigma = options.noise_sigma_mm * scene[hits.surface[pixel]].noise_scale;
    const double t = hits.depth[pixel] + (sigma > 0.0 ? sigma * random->Normal() : 0.0);
    const Eigen::Vector3d ray = camera.RayDirection(pixel / camera.cols, pixel % camera.cols);
    scan.image.xyz.row(pixel) = (t * ray).transpose();
  }
  AddSpikes(options, camera, hits, random, &scan);
  return scan;
}

Image ShadeRangeImage(const RangeImage& image) {
  image.CheckConsistent();
  Image shaded(image.cols, image.rows, 3, 255);
  auto valid = [&](int r, int c) {
    return r >= 0 && c >= 0 && r < image.rows && c < image.cols && image.valid[r * image.cols + c];
  };
  for (int r = 0; r < image.rows; ++r) {
    for (int c = 0; c < image.cols; ++c) {
      if (!valid(r, c)) continue;
      // Central differences where possible, one-sided at the border of the valid region.
      const int cl = valid(r, c - 1) ? c - 1 : c, cr = valid(r, c + 1) ? c + 1 : c;
      const int ru = valid(r - 1, c) ? r - 1 : r, rd = valid(r + 1, c) ? r + 1 : r;
      if (cl == cr || ru == rd) continue;
      const Eigen::Vector3d dx = (image.xyz.row(r * image.cols + cr) - image.xyz.row(r * image.cols + cl)).transpose();
      const Eigen::Vector3d dy = (image.xyz.row(ru * image.cols + c) - image.xyz.row(rd * image.cols + c)).transpose();
      const Eigen::Vector3d normal = dx.cross(dy).normalized();
      const Eigen::Vector3d to_camera = -image.xyz.row(r * image.cols + c).transpose().normalized();
      const double lambert = std::max(0.0, normal.dot(to_camera));
      const auto grey = static_cast<std::uint8_t>(std::lround(255.0 * (0.12 + 0.88 * lambert)));
      std::uint8_t* rgb = shaded.at(c, r);
      rgb[0] = rgb[1] = rgb[2] = grey;
    }
  }
  return shaded;
}

}  // namespace facefit
