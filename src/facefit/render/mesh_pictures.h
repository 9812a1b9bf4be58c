#pragma once
// The standard pictures of a fit, from in-memory meshes: shaded and textured views, the overlay
// of a template on a scan in two colours (Figure 5), per-vertex scalar maps such as distances to
// the scan (Figure 2), a checkerboard through the UVs (Figure 3). Every function frames its
// camera from the meshes (render/rasterizer.h FrameView) in the face's ViewFrame, so the same
// call gives front, three-quarter and profile views of any mesh in any unit.

#include <Eigen/Core>
#include <vector>

#include "facefit/geometry/closest_point.h"
#include "facefit/io/image.h"
#include "facefit/mesh/mesh.h"
#include "facefit/render/colormap.h"
#include "facefit/render/rasterizer.h"

namespace facefit {

struct PictureOptions {
  // Pixels, 16..8192. Defaults 640 by 480.
  int width = 640;
  int height = 480;
  // Samples per pixel along each axis, 1..8. Default 2.
  int supersample = 2;
  // Default perspective (a 25-degree lens, like a photograph from ~1 m of a face).
  Camera::Projection projection = Camera::Projection::kPerspective;
  // Free border on each side, fraction of the image, [0, 0.45]. Default 0.04.
  double margin = 0.04;
  // Scan colour and template colour of overlays (the paper's grey and blue).
  Rgb scan_color = Rgb(0.80, 0.80, 0.80);
  Rgb template_color = Rgb(0.30, 0.50, 0.95);
  // Colour of meshes drawn alone. Default light grey.
  Rgb mesh_color = Rgb(0.80, 0.80, 0.80);
  // Opacity of the template in overlays, (0, 1]: 1 puts both in one z-buffer (the paper's
  // mottle); below 1 the template is a translucent layer over the scan. Default 1.
  double overlay_template_opacity = 1.0;

  void Check() const;
  RenderOptions Render() const;
};

// `mesh` in a uniform colour (or its own vertex colours when `use_vertex_colors` and it has
// them), from `view`.
Image ShadedPicture(const Mesh& mesh, const ViewFrame& frame, View view,
                    const PictureOptions& options, bool use_vertex_colors = false);

// `mesh` textured with `texture` through its UVs (throws InputError when it has none), lit.
Image TexturedPicture(const Mesh& mesh, const Image& texture, const ViewFrame& frame, View view,
                      const PictureOptions& options);

// `model` (template colour) and `scan` (scan colour) in one z-buffer: where the template lies in
// front of the scan it shows blue, behind it grey, so a good fit is a fine blue-grey mottle (or,
// with options.overlay_template_opacity < 1, the template as a translucent layer).
// Framed on `model` (the face), so the scan's extra neck or shoulders do not shrink the face.
Image OverlayPicture(const Mesh& scan, const Mesh& model, const ViewFrame& frame, View view,
                     const PictureOptions& options);

// `mesh` coloured by per-vertex `values` (size #V) mapped from [lo, hi]; non-finite values grey.
Image ScalarPicture(const Mesh& mesh, const Eigen::VectorXd& values, double lo, double hi,
                    Colormap colormap, const ViewFrame& frame, View view,
                    const PictureOptions& options);

// `mesh` with a `squares` by `squares` checkerboard over its UV square [0, 1]^2.
Image CheckerPicture(const Mesh& mesh, int squares, const ViewFrame& frame, View view,
                     const PictureOptions& options);

// Distance from every row of `points` to the surface indexed by `surface` (same frame and units).
Eigen::VectorXd DistancesToSurface(const Points& points, const SurfaceIndex& surface);

}  // namespace facefit
