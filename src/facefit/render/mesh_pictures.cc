#include "facefit/render/mesh_pictures.h"

#include <glog/logging.h>

#include "facefit/render/canvas.h"
#include "facefit/util/errors.h"

namespace facefit {

void PictureOptions::Check() const {
  if (width < 16 || width > 8192) ThrowExpected("PictureOptions.width", "16..8192", std::to_string(width));
  if (height < 16 || height > 8192) {
    ThrowExpected("PictureOptions.height", "16..8192", std::to_string(height));
  }
  if (supersample < 1 || supersample > 8) {
    ThrowExpected("PictureOptions.supersample", "1..8", std::to_string(supersample));
  }
  if (!(margin >= 0.0 && margin <= 0.45)) {
    ThrowExpected("PictureOptions.margin", "[0, 0.45]", std::to_string(margin));
  }
  if (!(overlay_template_opacity > 0.0 && overlay_template_opacity <= 1.0)) {
    ThrowExpected("PictureOptions.overlay_template_opacity", "(0, 1]", std::to_string(overlay_template_opacity));
  }
}

RenderOptions PictureOptions::Render() const {
  Check();
  RenderOptions render;
  render.width = width;
  render.height = height;
  render.supersample = supersample;
  return render;
}

namespace {

Camera CameraFor(const Points& framed, const ViewFrame& frame, View view,
                 const PictureOptions& options) {
  return FrameView(framed, frame, ViewYawDeg(view), static_cast<double>(options.width) / options.height,
                   options.projection, options.margin);
}

}  // namespace

Image ShadedPicture(const Mesh& mesh, const ViewFrame& frame, View view,
                    const PictureOptions& options, bool use_vertex_colors) {
  Material material;
  material.color = options.mesh_color;
  if (use_vertex_colors && mesh.has_colors()) material.source = Material::Source::kVertexColors;
  return RenderMesh(mesh, material, CameraFor(mesh.positions, frame, view, options), options.Render());
}

Image TexturedPicture(const Mesh& mesh, const Image& texture, const ViewFrame& frame, View view,
                      const PictureOptions& options) {
  if (!mesh.has_uvs()) ThrowExpected("textured picture", "a mesh with texture coordinates", "none");
  Material material;
  material.source = Material::Source::kTexture;
  material.texture = &texture;
  return RenderMesh(mesh, material, CameraFor(mesh.positions, frame, view, options), options.Render());
}

Image OverlayPicture(const Mesh& scan, const Mesh& model, const ViewFrame& frame, View view,
                     const PictureOptions& options) {
  Material scan_material, model_material;
  scan_material.color = options.scan_color;
  model_material.color = options.template_color;
  model_material.opacity = options.overlay_template_opacity;
  return Render({{&scan, scan_material}, {&model, model_material}},
                CameraFor(model.positions, frame, view, options), options.Render());
}

Image ScalarPicture(const Mesh& mesh, const Eigen::VectorXd& values, double lo, double hi,
                    Colormap colormap, const ViewFrame& frame, View view,
                    const PictureOptions& options) {
  CHECK_EQ(values.size(), mesh.num_vertices());
  Material material;
  material.source = Material::Source::kVertexColors;
  material.vertex_colors = MapValues(values, lo, hi, colormap);
  return RenderMesh(mesh, material, CameraFor(mesh.positions, frame, view, options), options.Render());
}

Image CheckerPicture(const Mesh& mesh, int squares, const ViewFrame& frame, View view,
                     const PictureOptions& options) {
  const Image checker = MakeCheckerboard(32 * squares, squares, Rgb(0.95, 0.95, 0.92),
                                         Rgb(0.15, 0.25, 0.55));
  return TexturedPicture(mesh, checker, frame, view, options);
}

Eigen::VectorXd DistancesToSurface(const Points& points, const SurfaceIndex& surface) {
  const std::vector<SurfacePoint> closest = surface.ClosestAll(points);
  Eigen::VectorXd distances(points.rows());
  for (Eigen::Index i = 0; i < points.rows(); ++i) distances[i] = closest[i].distance;
  return distances;
}

}  // namespace facefit
