#pragma once
// Texture reconstruction (paper eq. 6, method.md section 3) and the shared texture atlas.
//
//   ReconstructTexture(fitted, pairs, scan, system, ...) -> TextureResult
//
// 1. Targets: every template vertex whose final pair the fit accepted takes the scan's colour at
//    its closest point (the image sampled at the point's interpolated UV, or the interpolated
//    vertex colours) and, where the scan has UVs, that UV and its chart.
// 2. Eq. 6: the same matrix as the last shell stage (its ks, kb, kc and the accepted pairs'
//    weights) with new right-hand sides: the fit's factor, updated in place for the few pairs
//    that changed since its last solve, when the fit solved its last stage exactly; one numeric
//    factorisation when it kept an older stage's factor (the default, ~0.15 s on the ICT
//    template; conjugate gradients on the kept factor need 16 steps to reach the colours to
//    1e-3, slower than that). Unknowns are the colours (3 columns) and, per UV chart of
//    the scan, the fields (1_c, u 1_c, v 1_c): chart c's targets alone, with its indicator.
//    Vertices without a target follow the shell's smooth extension (holes, outside the scan).
// 3. Seams: a UV solve never blends two charts. A chart is a connected set of scan triangles
//    whose shared corners share their UVs; a triangle whose UVs stretch beyond
//    seam_stretch_ratio times the median (a wrap-around triangle of per-vertex UVs) belongs to
//    none and gives colour targets only, interpolating its corners' colours rather than their
//    UVs. Each template triangle of textured.obj takes all three corner UVs from the one chart
//    with the largest indicator at its corners, as (u 1_c) / 1_c: a weighted mean of that
//    chart's targets alone (at a chart's edge, where that mean leans inward, a corner whose own
//    target lies on the chart keeps its target).
// 4. The atlas: the template's UV triangles are rasterised at atlas_size; closest points on the
//    scan are found on a lattice of atlas_sample_spacing texels inside each triangle (the fit's
//    rejection rules decide which are valid) and every texel samples the scan's image at the UV
//    interpolated in its lattice cell when the cell's three points lie on one chart, else the
//    interpolated colours. Texels whose cell has an invalid point take the eq.-6 colours; texels
//    outside every triangle take the colour of the nearest chart texel (dilation to the whole
//    image), so no texel is left black.

#include <Eigen/Core>
#include <string>
#include <vector>

#include "facefit/correspond/pairs.h"
#include "facefit/geometry/closest_point.h"
#include "facefit/io/image.h"
#include "facefit/mesh/mesh.h"
#include "solvers/closed_form/shell_system.h"

namespace facefit {

struct TextureOptions {
  // Side of the square atlas in texels, [64, 8192]. Default 1024.
  int atlas_size = 1024;
  // Spacing of the closest-point lattice inside each template UV triangle, in texels, [1, 64].
  // Default 8: one query per ~30 texels (a cell is affine in the scan's UVs to well under a
  // texel on a face); the scan's image is still sampled at every texel.
  double atlas_sample_spacing = 8.0;
  // UV charts of the scan solved for, the ones with the most targets first, [1, 256]; targets
  // on other charts give colours only. Default 32 (a range image is 1 chart, a photogrammetry
  // head a handful).
  int max_uv_charts = 32;
  // A scan triangle straddles a UV seam when its largest UV-to-3D edge-length ratio exceeds this
  // multiple of the scan's median ratio, > 1. Default 8.
  double seam_stretch_ratio = 8.0;
  // Throws InputError naming the field when a value is out of range.
  void Check() const;
};

// Which atlas samples count, in the fit's terms (ShellFitOptions' pair rules).
struct TextureSampleRules {
  // Scan units; 0 disables. Default 0.
  double max_distance = 0.0;
  // Degrees, (0, 180]; 180 disables. Default 60.
  double max_normal_angle_deg = 60.0;
  // Default true.
  bool reject_scan_boundary = true;
};

// What a scan offers to texture a fit: its image (through UVs) and/or its vertex colours, with
// the UV charts.
class ScanAppearance {
 public:
  // Reads the scan's texture image when it has UVs and a texture path. An image that is missing
  // or unreadable leaves a warning and the vertex colours; throws InputError naming `scan_path`
  // when the scan has neither vertex colours nor a usable image. `scan` must outlive this.
  ScanAppearance(const Mesh& scan, const std::string& scan_path, const TextureOptions& options);

  bool has_image() const { return !image_.empty(); }
  const Image& image() const { return image_; }
  const std::string& image_path() const { return image_path_; }
  const std::string& warning() const { return warning_; }
  // Charts of the UV layout (0 without an image).
  int num_charts() const { return num_charts_; }
  // Chart of each scan triangle, -1 for none (no image, or straddling a seam).
  const std::vector<int>& triangle_chart() const { return triangle_chart_; }
  int num_straddling_triangles() const { return num_straddling_; }

  // RGB in [0, 1] at barycentric `b` of scan triangle `t`.
  Eigen::Vector3d ColorAt(int t, const Eigen::Vector3d& b) const;
  // UV at barycentric `b` of triangle `t` (meaningful when triangle_chart()[t] >= 0).
  Eigen::Vector2d UvAt(int t, const Eigen::Vector3d& b) const;
  Eigen::Vector3d SampleImage(const Eigen::Vector2d& uv) const;

 private:
  const Mesh& scan_;
  Image image_;
  std::string image_path_;
  std::string warning_;
  std::vector<int> triangle_chart_;
  int num_charts_ = 0;
  int num_straddling_ = 0;
};

struct TextureResult {
  // Eq. 6 colours of every template vertex (#V by 3, [0, 1], template order) and their targets
  // (#V by 3; rows of vertices without a target are 0).
  Points colors;
  Points color_targets;
  Eigen::VectorXd weights;  // #V: 1 where a vertex has a target.
  int num_targets = 0;
  // The fitted mesh with per-corner UVs into the scan's image (texture_path: the scan's image)
  // when the scan has one, else with its per-vertex eq.-6 colours.
  Mesh textured;
  int num_charts_solved = 0;
  // The scan's texture baked into the template's UV layout; empty when the template has no UVs
  // (atlas_warning says so). Texels of the template's triangles: sampled from the scan, or from
  // the eq.-6 colours where the scan had nothing valid.
  Image atlas;
  std::string atlas_warning;
  double atlas_scan_fraction = 0.0;  // Of the triangles' texels, sampled from the scan.
  int atlas_samples = 0;             // Closest-point queries of the lattice.
  std::string warning;               // From ScanAppearance.
  // Wall times (seconds): targets and solves; the atlas; the whole step.
  double solve_seconds = 0.0;
  double atlas_seconds = 0.0;
  double seconds = 0.0;
};

// `fitted`: the fit (template topology, scan frame; per-vertex or per-corner UVs for the atlas).
// `status`: the fit's final pair status per template vertex (FitResult::status). `system`: the
// shell system of the fit, factorised or not; refactorised (or updated) with `ks`, `kb`, `kc`
// and the accepted pairs as weights. `scan_index` indexes the scan `appearance` describes.
TextureResult ReconstructTexture(const Mesh& fitted, const std::vector<PairStatus>& status,
                                 const SurfaceIndex& scan_index, const ScanAppearance& appearance,
                                 ShellSystem* system, double ks, double kb, double kc,
                                 const TextureSampleRules& rules, const TextureOptions& options);

// Writes into `dir` (created when missing), every file atomically: textured.obj (+ .mtl; the
// scan's image referenced where it is when PNG or JPEG, else converted to scan_texture.png),
// colors.ply (fitted mesh with the eq.-6 colours), and, with an atlas, atlas.png and atlas.obj
// (+ .mtl). Returns the paths written.
std::vector<std::string> WriteTextureOutputs(const std::string& dir, const Mesh& fitted,
                                             const TextureResult& result,
                                             const ScanAppearance& appearance);

// Row of mesh.uvs at each vertex's first triangle corner (a vertex on a UV seam has several),
// -1 for a vertex no triangle uses; with per-vertex UVs, the vertex itself.
std::vector<int> FirstCornerUvs(const Mesh& mesh);

// Mean absolute difference of two colour tables (#V by 3, [0, 1]) over R, G and B, in 8-bit
// steps (of 255), over the rows where `keep` (#V) is true; NaN when none is.
double MeanColorError(const Points& a, const Points& b, const std::vector<bool>& keep);

// PSNR (dB) of `image` against `reference` (same size, 8-bit RGB) over the texels where `mask`
// (width * height, row-major) is true; infinity when they are equal there.
double MaskedPsnr(const Image& image, const Image& reference, const std::vector<bool>& mask);

// Texels (atlas_size^2, row-major from the top row) covered by the UV triangles of `mesh`'s
// triangles for which `keep` (#F, empty: all) is true.
std::vector<bool> UvTriangleMask(const Mesh& mesh, int atlas_size, const std::vector<bool>& keep);

}  // namespace facefit
