#pragma once
// The report's interactive 3D view: D/report/viewer.html, one page that opens from file:// with
// no server and no network. It holds the viewer (src/viewer/viewer.js with three.js, bundled by
// esbuild into one classic script at build time and compiled into facefit) and the scene as
// data: layers of meshes and points as base64 arrays, the report's cameras, a colour bar.
//
// A facefit built without the bundle (npm unreachable at build time) writes no viewer;
// ViewerBuilt() says so and ViewerBuildNote() why, and the report says it instead of linking.
#include <string>
#include <vector>

#include "facefit/io/image.h"
#include "facefit/mesh/mesh.h"
#include "facefit/render/mesh_pictures.h"
#include "facefit/render/rasterizer.h"

namespace facefit {

// One button of the viewer: a camera like the report's pictures'.
struct ViewerCamera {
  std::string name;   // [a-z0-9_]+, e.g. "front"; the page's button is #view-<name>.
  std::string label;  // Button text.
  Eigen::Vector3d eye = Eigen::Vector3d(0, 0, 1);
  Eigen::Vector3d target = Eigen::Vector3d::Zero();
  Eigen::Vector3d up = Eigen::Vector3d::UnitY();
  double fov_deg = 25.0;  // Vertical field of view.
};

struct ViewerLayer {
  enum class Kind { kMesh, kPoints };
  std::string id;    // [a-z0-9_]+, unique in the scene; the page's controls are #layer-<id>-*.
  std::string name;  // Label in the page.
  Kind kind = Kind::kMesh;
  bool visible = true;
  double opacity = 1.0;               // (0, 1].
  Rgb color = Rgb(0.80, 0.80, 0.80);  // Without colours or texture.
  // Positions (and triangles for a mesh); colours, UVs (per vertex or per corner) optional.
  Mesh mesh;
  // Through mesh.uvs when both are present.
  Image texture;
  // A rig: absolute positions (#V by 3) of each named target; the page has one slider each.
  std::vector<std::string> morph_names;
  std::vector<Points> morph_positions;
  // A sequence: absolute positions (#V by 3) of every frame, played at `fps`.
  std::vector<Points> frames;
  std::vector<std::string> frame_labels;
  double fps = 25.0;
  double point_size = 4.0;  // Points layers, CSS pixels.
};

struct ViewerScene {
  std::string title = "facefit run";
  std::string unit = "scan units";
  std::vector<std::string> notes;   // Shown in the page (decimation notes are added to them).
  std::vector<ViewerCamera> views;  // >= 1; the first is the initial view and Reset.
  // A colour bar image beside the page (a path relative to it), shown with `colorbar_layer`.
  std::string colorbar_image;
  std::string colorbar_caption;
  std::string colorbar_layer;
  std::vector<ViewerLayer> layers;  // Drawn in order.
};

struct ViewerOptions {
  // Display budget of one mesh layer: larger meshes are decimated (mesh/decimate.h), textures
  // baked into vertex colours first, with a note in the page. >= 1000. Default 300000.
  int max_triangles = 300000;
  // Longest side of an embedded texture; larger ones are downsampled (box filter). >= 64.
  // Default 2048.
  int max_texture_size = 2048;

  void Check() const;
};

// Whether this facefit carries the viewer, and which three.js and esbuild built it (or why not).
bool ViewerBuilt();
std::string ViewerBuildNote();

// The front, three-quarter and profile cameras of the report's pictures of `framed` (FrameView
// with `options`' margin and a 25-degree lens), for views in `frame`.
std::vector<ViewerCamera> ReportViewerCameras(const Points& framed, const ViewFrame& frame,
                                              const PictureOptions& options);

// The scene as the page's JSON (the layout src/viewer/viewer.js reads). CHECKs programmer errors
// (ids, sizes).
std::string ViewerSceneJson(const ViewerScene& scene, const ViewerOptions& options);

// Writes the page to `path` atomically. CHECKs ViewerBuilt().
void WriteViewerHtml(const std::string& path, const ViewerScene& scene,
                     const ViewerOptions& options);

}  // namespace facefit
