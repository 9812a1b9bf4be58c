#pragma once
// A virtual range scanner: a pinhole depth camera that ray-casts a scene of triangle meshes
// exactly (first hits only), then degrades the result the way real structured-light and laser
// scanners do: dropout at grazing angles, random loss on some materials (hair), Gaussian depth
// noise along the ray, random holes, and optionally spikes (a few pixels, alone or in small
// clusters, whose depth is wrong by millimetres to centimetres: multipath and specular returns).
//
// Frame and units: the scene is given in the camera frame (FRGC's convention: the camera at the
// origin looking along -Z, X to the right, Y up; image rows go down, so Y shrinks with the row,
// X grows with the column), in millimetres. The range image comes out in the same frame and unit.
//
// Exactness: a pixel covers a triangle when its centre ray passes through it (edge functions of
// the projected triangle, evaluated with a canonical edge orientation so that triangles sharing
// an edge leave no crack); its depth is the exact ray-plane intersection with that triangle, and
// the nearest hit over all triangles wins. So with zero noise every valid point lies exactly (to
// rounding) on the scene surface, at the first intersection along its pixel's ray.

#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "facefit/io/frgc_abs.h"
#include "facefit/io/image.h"
#include "facefit/mesh/mesh.h"
#include "facefit/synth/random.h"

namespace facefit {

// A pinhole camera with square pixels and the principal point at the image centre.
struct RangeCamera {
  // Image size: FRGC's Minolta Vivid 910 range images are 480 rows by 640 columns.
  int rows = 480;
  int cols = 640;
  // Focal length in pixels (> 0). Default 1000/0.7: 0.7 mm pixels at 1 m.
  double focal_px = 1000.0 / 0.7;

  // Unit direction (camera frame) of the ray through the centre of pixel (row, col).
  Eigen::Vector3d RayDirection(int row, int col) const;
  // Continuous pixel coordinates (col, row) of a camera-frame point with z < 0; the centre of
  // pixel (r, c) is (c + 0.5, r + 0.5).
  Eigen::Vector2d Project(const Eigen::Vector3d& point) const;
};

// Colour of a surface point from its interpolated colour coordinates; RGB in [0, 1].
using ColorFunction = std::function<Eigen::Vector3d(const Eigen::Vector2d& coordinates)>;

// One object of a scene.
struct SceneSurface {
  // Positions (camera frame, mm) and triangles; other attributes are ignored except `colors`.
  Mesh mesh;
  // Carried to every pixel the surface is seen in (e.g. face, hair, neck); any value >= 0.
  int label = 0;
  // Optional colour: `color` evaluated at the barycentric interpolation of the per-vertex
  // `color_coordinates` (#V by 2) of the hit triangle. When absent, the per-vertex mesh.colors
  // are interpolated; when those are absent too, mid grey.
  TexCoords color_coordinates;
  ColorFunction color;
  // Depth noise on this surface is noise_sigma_mm times this factor (hair scatters light more
  // than skin). Default 1, >= 0.
  double noise_scale = 1.0;
  // Probability that a pixel seeing this surface returns no measurement (dark or fuzzy material:
  // hair, eyebrows). Default 0, in [0, 1].
  double dropout_probability = 0.0;
  // true: random holes may be centred on this surface (the face). Default false.
  bool receives_holes = false;
};

// The exact first hit of every pixel's ray, before any degradation.
struct RayHits {
  int rows = 0;
  int cols = 0;
  // Per pixel, row-major from the top row: distance along the unit ray (mm; +infinity for no
  // hit), the hit surface (index into the scene, -1 for no hit) and triangle of that surface,
  // barycentric coordinates of the hit in that triangle (rows*cols by 3), and the triangle's
  // unit geometric normal by the right-hand rule (rows*cols by 3, camera frame).
  std::vector<double> depth;
  std::vector<int> surface;
  std::vector<int> triangle;
  Points barycentric;
  Points normal;

  int num_pixels() const { return rows * cols; }
};

// Ray-casts `scene` exactly (see the file comment). Triangles with a vertex at z >= 0 (at or
// behind the camera plane) are skipped.
RayHits CastRays(const std::vector<SceneSurface>& scene, const RangeCamera& camera);

struct ScannerOptions {
  // Range image size. Defaults 480 rows by 640 columns (FRGC). Each in [8, 8192].
  int rows = 480;
  int cols = 640;
  // Size (mm) of a pixel's footprint on a fronto-parallel surface at the working distance: the
  // focal length is distance_mm / pixel_size_mm pixels. Default 0.7 (FRGC-like: a face covers
  // about 200 by 270 pixels, and a 480 by 640 image shows the head, neck and the top of the
  // shoulders). In (0, 100].
  double pixel_size_mm = 0.7;
  // Distance (mm) from the camera to the front of the face. Default 1000. In [50, 100000].
  double distance_mm = 1000.0;
  // A pixel is dropped when the angle between its ray (reversed) and the surface normal exceeds
  // this (degrees); back-facing hits are always dropped. Default 75. In (0, 90].
  double grazing_angle_deg = 75.0;
  // Standard deviation (mm) of the Gaussian depth noise, applied along the ray. Default 0.2.
  // In [0, 100].
  double noise_sigma_mm = 0.2;
  // Number of random circular holes (centred on surfaces that receive holes). Default 3. In
  // [0, 1000].
  int hole_count = 3;
  // Radius (mm, on the surface at the hole's centre) of each hole. Default 5. In [0, 1000].
  double hole_radius_mm = 5.0;
  // Fraction of the measured pixels (after dropout and holes) turned into spikes: their depth
  // along the ray is the exact one displaced by +-d, |d| log-uniform in [spike_min_mm,
  // spike_max_mm] (toward the camera or away, equally likely). Default 0 (no spikes, and no
  // random draws, so scans without spikes are unchanged). In [0, 0.2].
  double spike_fraction = 0.0;
  // Smallest and largest displacement (mm) of a spike. Defaults 3 and 60. min in (0, 1000],
  // max in [spike_min_mm, 1000].
  double spike_min_mm = 3.0;
  double spike_max_mm = 60.0;
  // Spikes come in clusters of 1 to this many neighbouring pixels (uniform), all displaced by
  // the same d (one bad reflection covers a small patch). Default 4. In [1, 25].
  int spike_cluster_pixels = 4;

  // Throws InputError naming the field when a value is out of range.
  void Check() const;
  RangeCamera Camera() const;
};

// A scan: the degraded range image and what each pixel saw.
struct RangeScan {
  // Positions (camera frame, mm) and validity; invalid pixels hold zeros.
  RangeImage image;
  // Per pixel: label of the surface its ray hit first (-1 for none), also for pixels later
  // dropped (grazing angle, dropout, holes). Size rows*cols.
  std::vector<int> labels;
  // Per pixel: exact distance (mm) along the ray to the first hit before noise (+infinity for
  // none). Size rows*cols.
  std::vector<double> exact_depth;
  // What a colour camera registered with the range camera sees: the surface colour at every hit
  // (black where the ray hits nothing, darkened on back faces seen through openings), unlit
  // albedo. cols by rows, RGB.
  Image photo;
  // Per pixel: 1 for a spike (a valid pixel whose depth is exact_depth +- its displacement, no
  // noise), else 0. Size rows*cols.
  std::vector<std::uint8_t> spikes;
  // Pixel counts, for reports.
  int hit_pixels = 0;
  int grazing_dropped = 0;
  int material_dropped = 0;
  int hole_dropped = 0;
  int spike_pixels = 0;
};

// Scans `scene` with the camera of `options`: exact hits, then grazing-angle dropout, material
// dropout, holes, noise and spikes, drawing from `random` in a fixed order (so one seed gives one scan).
RangeScan ScanScene(const std::vector<SceneSurface>& scene, const ScannerOptions& options,
                    Random* random);

// Grey Lambert shading (headlight) of a range image: normals from the cross product of the
// differences to the right and lower neighbours; white where a pixel or its neighbours are
// invalid. cols by rows, RGB. For looking at what was scanned.
Image ShadeRangeImage(const RangeImage& image);

}  // namespace facefit
