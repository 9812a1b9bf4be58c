#pragma once
// A headless CPU rasterizer for looking at fits: z-buffer, perspective or orthographic cameras,
// Lambert shading (headlight or a chosen light), uniform / per-vertex / textured colour, opaque or
// translucent meshes, supersampled anti-aliasing. No display and no GPU needed.
//
// Conventions: world positions in any unit (the camera is framed from them). The camera looks
// along its -z axis with +y up (OpenGL style). Colours are RGB in [0, 1]. Images come out as
// 8-bit RGB, row-major from the top row (facefit/io/image.h).

#include <Eigen/Core>
#include <string>
#include <vector>

#include "facefit/io/image.h"
#include "facefit/mesh/mesh.h"

namespace facefit {

using Rgb = Eigen::Vector3d;  // Red, green, blue in [0, 1].

// The face's own directions in world coordinates, used to place named views.
struct ViewFrame {
  // Unit vector from chin to forehead. Default +y (the convention of our templates).
  Eigen::Vector3d up = Eigen::Vector3d::UnitY();
  // Unit vector out of the face, towards a frontal viewer. Default +z.
  Eigen::Vector3d forward = Eigen::Vector3d::UnitZ();

  // The same frame after rotating the face by `rotation` (e.g. scan_from_template.rotation to
  // view a scan in the template's frame convention).
  ViewFrame Rotated(const Eigen::Matrix3d& rotation) const;
};

// Named views: the viewer turned about the face's up axis by the view's yaw.
enum class View { kFront, kThreeQuarter, kProfile };
double ViewYawDeg(View view);         // 0, 45, 90 degrees.
std::string ViewName(View view);      // "front", "three_quarter", "profile".
std::vector<View> AllViews();         // Front, three-quarter, profile.

struct Camera {
  enum class Projection { kPerspective, kOrthographic };
  Projection projection = Projection::kPerspective;
  // Eye position in world coordinates.
  Eigen::Vector3d eye = Eigen::Vector3d(0, 0, 1);
  // Rows are the camera's right, up and backward axes in world coordinates (orthonormal).
  Eigen::Matrix3d camera_from_world = Eigen::Matrix3d::Identity();
  // Perspective only: full vertical field of view in degrees, (0, 180). Default 25.
  double vertical_fov_deg = 25.0;
  // Orthographic only: half the visible height in world units, > 0. Default 1.
  double ortho_half_height = 1.0;
  // Perspective only: points closer than this (world units, along the view axis) are not drawn;
  // triangles crossing it are dropped whole. Default 1e-9 (a framed camera never needs clipping).
  double near = 1e-9;

  // A camera at `eye` looking at `target`; `up` need not be orthogonal to the view direction
  // but must not be parallel to it.
  static Camera LookAt(const Eigen::Vector3d& eye, const Eigen::Vector3d& target,
                       const Eigen::Vector3d& up, Projection projection = Projection::kPerspective);
  // Camera coordinates of a world point (the camera looks along -z).
  Eigen::Vector3d ToCamera(const Eigen::Vector3d& world) const {
    return camera_from_world * (world - eye);
  }
};

// A camera seeing every row of `positions` (#P by 3, world) from the face's front turned by
// `yaw_deg` about frame.up, with `margin` (fraction of the image, [0, 0.45]) left free on each
// side. `aspect` = image width / height.
Camera FrameView(const Points& positions, const ViewFrame& frame, double yaw_deg, double aspect,
                 Camera::Projection projection = Camera::Projection::kPerspective,
                 double margin = 0.04, double vertical_fov_deg = 25.0);

struct Light {
  // Direction from the surface towards the light. Default (0, 0, 1) in the camera frame: a
  // headlight.
  Eigen::Vector3d direction = Eigen::Vector3d::UnitZ();
  // true: `direction` is in camera coordinates (moves with the viewer); false: world. Default true.
  bool in_camera_frame = true;
  // Colour = albedo * (ambient + diffuse * max(0, n . l)); both in [0, 1]. Defaults 0.25, 0.75.
  double ambient = 0.25;
  double diffuse = 0.75;
};

struct Material {
  enum class Source { kUniform, kVertexColors, kTexture };
  // Where the albedo comes from. Default kUniform.
  Source source = Source::kUniform;
  // kUniform: the albedo. Default light grey.
  Rgb color = Rgb(0.78, 0.78, 0.78);
  // kVertexColors: #V by 3 in [0, 1]; empty means the mesh's own `colors`. Default empty.
  Points vertex_colors;
  // kTexture: sampled bilinearly through the mesh's uvs (per vertex or per corner). Not owned;
  // must outlive Render(). Default nullptr.
  const Image* texture = nullptr;
  // kTexture: true wraps uv outside [0, 1] (tiling), false clamps to the edge. Default false.
  bool repeat_texture = false;
  // false draws the albedo as is (no light), for legends and exact-pixel tests. Default true.
  bool lit = true;
  // (0, 1]. Below 1 the mesh's nearest surface is blended over everything drawn before it that
  // lies behind (one translucent layer per mesh; overlays of two meshes). Default 1.
  double opacity = 1.0;
};

// A mesh to draw; the pointer is not owned and must outlive Render().
struct SceneMesh {
  const Mesh* mesh = nullptr;
  Material material;
};

struct RenderOptions {
  // Output size in pixels, >= 1. Defaults 640 by 480.
  int width = 640;
  int height = 480;
  // Samples per pixel along each axis (1 = no anti-aliasing), [1, 8]. Default 2.
  int supersample = 2;
  // Colour where no surface is. Default white.
  Rgb background = Rgb(1, 1, 1);
  Light light;
  // true interpolates vertex normals (the mesh's, or area-weighted ones when it has none) for
  // smooth shading; false shades each triangle flat. Default true.
  bool smooth_normals = true;
  // true skips triangles facing away from the camera; false draws both sides (scans often have
  // mixed orientation). Default false.
  bool cull_back_faces = false;
  // At most this many threads (bands of rows in parallel), also capped by the hardware's, >= 1.
  // The picture does not depend on it. Default 8.
  int max_threads = 8;

  // Throws InputError naming the field when a value is out of range.
  void Check() const;
};

// Draws opaque meshes first (one z-buffer), then each translucent mesh in scene order.
// Throws InputError when a material's source lacks its data (no colours, no uvs, no texture).
Image Render(const std::vector<SceneMesh>& scene, const Camera& camera,
             const RenderOptions& options);

// Bilinear lookup of `image` at (u, v), v up, pixel centres at (i + 0.5) / width; `repeat`
// wraps u, v outside [0, 1] (tiling), else they are clamped to the edge.
Rgb SampleTexture(const Image& image, double u, double v, bool repeat);

// Convenience: one mesh, one material.
Image RenderMesh(const Mesh& mesh, const Material& material, const Camera& camera,
                 const RenderOptions& options);

}  // namespace facefit
