// See viewer.h.
#include "facefit/render/viewer.h"

#include <glog/logging.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <map>
#include <nlohmann/json.hpp>
#include <utility>

#include "facefit/mesh/decimate.h"
#include "facefit/render/plot.h"
#include "facefit/util/atomic_file.h"
#include "facefit/util/base64.h"
#include "facefit/util/errors.h"

namespace facefit {

// The bundle and its provenance, generated at build time (src/viewer/build.mjs; an empty script
// and the reason when it could not be built).
extern const char kViewerScript[];
extern const char kViewerBuildNote[];

namespace {

// Quality of embedded textures: photos at 90 look like the PNG pictures at a fifth of the bytes.
constexpr int kTextureJpegQuality = 90;

bool IsId(const std::string& id) {
  return !id.empty() && std::all_of(id.begin(), id.end(), [](char c) {
    return (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_';
  });
}

// Little-endian float32 or uint32 arrays (every platform facefit builds on) as base64.
std::string Float32Base64(const double* values, size_t count) {
  std::vector<float> floats(values, values + count);
  return Base64(std::string_view(reinterpret_cast<const char*>(floats.data()),
                                 floats.size() * sizeof(float)));
}
std::string PointsBase64(const Points& points) {
  return Float32Base64(points.data(), points.size());
}

nlohmann::json Vector(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }

// Bilinear sample of `image` at (u, v) with v up (OBJ), clamped to the edges; RGB in [0, 1].
Rgb Sample(const Image& image, double u, double v) {
  const double x = std::clamp(u, 0.0, 1.0) * (image.width - 1);
  const double y = (1.0 - std::clamp(v, 0.0, 1.0)) * (image.height - 1);
  const int x0 = static_cast<int>(x), y0 = static_cast<int>(y);
  const int x1 = std::min(x0 + 1, image.width - 1), y1 = std::min(y0 + 1, image.height - 1);
  const double fx = x - x0, fy = y - y0;
  Rgb rgb;
  for (int c = 0; c < 3; ++c) {
    const int channel = std::min(c, image.channels - 1);
    const double top = (1 - fx) * image.at(x0, y0)[channel] + fx * image.at(x1, y0)[channel];
    const double bottom = (1 - fx) * image.at(x0, y1)[channel] + fx * image.at(x1, y1)[channel];
    rgb(c) = ((1 - fy) * top + fy * bottom) / 255.0;
  }
  return rgb;
}

// Vertex colours from the texture through each vertex's UV (the first corner's, with seams).
Points BakeTexture(const Mesh& mesh, const Image& texture) {
  std::vector<int> uv_of(mesh.num_vertices(), -1);
  for (int f = 0; f < mesh.num_triangles(); ++f) {
    for (int k = 0; k < 3; ++k) {
      int& uv = uv_of[mesh.triangles(f, k)];
      if (uv < 0) uv = mesh.has_per_corner_uvs() ? mesh.uv_triangles(f, k) : mesh.triangles(f, k);
    }
  }
  Points colors = Points::Constant(mesh.num_vertices(), 3, 0.8);
  for (int v = 0; v < mesh.num_vertices(); ++v) {
    if (uv_of[v] >= 0)
      colors.row(v) = Sample(texture, mesh.uvs(uv_of[v], 0), mesh.uvs(uv_of[v], 1)).transpose();
  }
  return colors;
}

// Box-filtered to at most `max_size` on its longer side.
Image Downsampled(const Image& image, int max_size) {
  const int factor = (std::max(image.width, image.height) + max_size - 1) / max_size;
  if (factor <= 1) return image;
  Image out(image.width / factor, image.height / factor, image.channels);
  for (int y = 0; y < out.height; ++y) {
    for (int x = 0; x < out.width; ++x) {
      for (int c = 0; c < image.channels; ++c) {
        int sum = 0;
        for (int dy = 0; dy < factor; ++dy) {
          for (int dx = 0; dx < factor; ++dx) sum += image.at(x * factor + dx, y * factor + dy)[c];
        }
        out.at(x, y)[c] = static_cast<std::uint8_t>(sum / (factor * factor));
      }
    }
  }
  return out;
}

// Rows of `values` picked by `rows` (a vertex split).
Points Pick(const Points& values, const std::vector<int>& rows) {
  Points out(static_cast<Eigen::Index>(rows.size()), 3);
  for (size_t i = 0; i < rows.size(); ++i) out.row(i) = values.row(rows[i]);
  return out;
}

// A mesh layer as the page draws it: within the triangle budget, one UV per vertex.
struct DisplayMesh {
  Mesh mesh;
  Image texture;
  std::vector<Points> morphs;
  std::vector<Points> frames;
  std::string note;
};

DisplayMesh PrepareMesh(const ViewerLayer& layer, const ViewerOptions& options) {
  DisplayMesh out{layer.mesh, layer.texture, layer.morph_positions, layer.frames, ""};
  Mesh& mesh = out.mesh;
  mesh.normals.resize(0, 3);
  const bool textured = mesh.has_uvs() && !out.texture.empty();
  if (!textured) {
    mesh.uvs.resize(0, 2);
    mesh.uv_triangles.resize(0, 3);
    out.texture = Image();
  }
  if (mesh.num_triangles() > options.max_triangles) {
    const int before = mesh.num_triangles();
    if (textured) {
      mesh.colors = BakeTexture(mesh, out.texture);
      out.texture = Image();
    }
    const Decimation decimation = DecimateForDisplay(mesh, options.max_triangles);
    for (Points& morph : out.morphs) morph = MeanOverClusters(decimation, morph);
    for (Points& frame : out.frames) frame = MeanOverClusters(decimation, frame);
    mesh = decimation.mesh;
    out.note = layer.name + ": decimated from " + std::to_string(before) + " to " +
               std::to_string(mesh.num_triangles()) + " triangles for display" +
               (textured ? " (its texture shown as vertex colours)." : ".");
    return out;
  }
  if (textured && mesh.has_per_corner_uvs()) {
    // One page vertex per distinct (vertex, UV) pair, as glTF stores seams.
    std::map<std::pair<int, int>, int> split;
    std::vector<int> source;
    TexCoords uvs(mesh.num_triangles() * 3, 2);
    Triangles triangles(mesh.num_triangles(), 3);
    for (int f = 0; f < mesh.num_triangles(); ++f) {
      for (int k = 0; k < 3; ++k) {
        const std::pair<int, int> key(mesh.triangles(f, k), mesh.uv_triangles(f, k));
        const auto [it, inserted] = split.emplace(key, static_cast<int>(source.size()));
        if (inserted) {
          uvs.row(source.size()) = mesh.uvs.row(key.second);
          source.push_back(key.first);
        }
        triangles(f, k) = it->second;
      }
    }
    Mesh split_mesh;
    split_mesh.positions = Pick(mesh.positions, source);
    split_mesh.triangles = triangles;
    split_mesh.uvs = uvs.topRows(static_cast<Eigen::Index>(source.size()));
    if (mesh.has_colors()) split_mesh.colors = Pick(mesh.colors, source);
    for (Points& morph : out.morphs) morph = Pick(morph, source);
    for (Points& frame : out.frames) frame = Pick(frame, source);
    mesh = std::move(split_mesh);
  }
  return out;
}

void CheckLayer(const ViewerLayer& layer) {
  CHECK(IsId(layer.id)) << "viewer layer id '" << layer.id << "'";
  CHECK(layer.opacity > 0.0 && layer.opacity <= 1.0) << layer.id << ": opacity " << layer.opacity;
  CHECK_GT(layer.mesh.num_vertices(), 0) << layer.id;
  layer.mesh.CheckConsistent();
  CHECK_EQ(layer.morph_names.size(), layer.morph_positions.size()) << layer.id;
  for (const Points& morph : layer.morph_positions)
    CHECK_EQ(morph.rows(), layer.mesh.num_vertices()) << layer.id;
  for (const Points& frame : layer.frames)
    CHECK_EQ(frame.rows(), layer.mesh.num_vertices()) << layer.id;
  CHECK(layer.frame_labels.empty() || layer.frame_labels.size() == layer.frames.size()) << layer.id;
  CHECK(layer.frames.empty() || layer.fps > 0.0) << layer.id;
  if (layer.kind == ViewerLayer::Kind::kMesh) CHECK_GT(layer.mesh.num_triangles(), 0) << layer.id;
}

}  // namespace

void ViewerOptions::Check() const {
  if (max_triangles < 1000) {
    ThrowExpected("ViewerOptions.max_triangles (--report_viewer_triangles)", ">= 1000",
                  std::to_string(max_triangles));
  }
  if (max_texture_size < 64) {
    ThrowExpected("ViewerOptions.max_texture_size", ">= 64", std::to_string(max_texture_size));
  }
}

bool ViewerBuilt() { return kViewerScript[0] != '\0'; }

std::string ViewerBuildNote() { return kViewerBuildNote; }

std::vector<ViewerCamera> ReportViewerCameras(const Points& framed, const ViewFrame& frame,
                                              const PictureOptions& options) {
  CHECK_GT(framed.rows(), 0);
  const Eigen::Vector3d centre =
      0.5 * (framed.colwise().minCoeff() + framed.colwise().maxCoeff()).transpose();
  std::vector<ViewerCamera> cameras;
  for (View view : AllViews()) {
    const Camera camera = FrameView(framed, frame, ViewYawDeg(view),
                                    static_cast<double>(options.width) / options.height,
                                    Camera::Projection::kPerspective, options.margin);
    ViewerCamera out;
    out.name = ViewName(view);
    out.label = view == View::kFront          ? "Front"
                : view == View::kThreeQuarter ? "Three-quarter"
                                              : "Profile";
    out.eye = camera.eye;
    const Eigen::Vector3d backward = camera.camera_from_world.row(2).transpose();
    // The orbit centre: the framed extent's centre projected onto the line of sight.
    out.target = camera.eye - backward * (camera.eye - centre).dot(backward);
    out.up = camera.camera_from_world.row(1).transpose();
    cameras.push_back(out);
  }
  return cameras;
}

std::string ViewerSceneJson(const ViewerScene& scene, const ViewerOptions& options) {
  options.Check();
  CHECK(!scene.views.empty()) << "a viewer scene needs a view";
  nlohmann::json json;
  json["version"] = 1;
  json["title"] = scene.title;
  json["unit"] = scene.unit;
  std::vector<std::string> notes = scene.notes;
  for (const ViewerCamera& view : scene.views) {
    CHECK(IsId(view.name)) << "viewer view name '" << view.name << "'";
    json["views"].push_back({{"name", view.name},
                             {"label", view.label},
                             {"eye", Vector(view.eye)},
                             {"target", Vector(view.target)},
                             {"up", Vector(view.up)},
                             {"fov_deg", view.fov_deg}});
  }
  if (!scene.colorbar_image.empty()) {
    json["colorbar"] = {{"image", scene.colorbar_image},
                        {"caption", scene.colorbar_caption},
                        {"layer", scene.colorbar_layer}};
  }
  json["layers"] = nlohmann::json::array();
  for (const ViewerLayer& layer : scene.layers) {
    CheckLayer(layer);
    nlohmann::json out = {{"id", layer.id},
                          {"name", layer.name},
                          {"visible", layer.visible},
                          {"opacity", layer.opacity},
                          {"color", Vector(layer.color)}};
    if (layer.kind == ViewerLayer::Kind::kPoints) {
      out["kind"] = "points";
      out["size"] = layer.point_size;
      out["positions"] = PointsBase64(layer.mesh.positions);
      json["layers"].push_back(out);
      continue;
    }
    const DisplayMesh display = PrepareMesh(layer, options);
    const Mesh& mesh = display.mesh;
    if (!display.note.empty()) notes.push_back(display.note);
    out["kind"] = "mesh";
    out["positions"] = PointsBase64(mesh.positions);
    std::vector<std::uint32_t> indices(mesh.triangles.data(),
                                       mesh.triangles.data() + mesh.triangles.size());
    out["indices"] = Base64(std::string_view(reinterpret_cast<const char*>(indices.data()),
                                             indices.size() * sizeof(std::uint32_t)));
    if (mesh.has_colors()) {
      std::string bytes(static_cast<size_t>(mesh.colors.size()), '\0');
      for (Eigen::Index i = 0; i < mesh.colors.size(); ++i) {
        bytes[i] =
            static_cast<char>(std::lround(std::clamp(mesh.colors.data()[i], 0.0, 1.0) * 255.0));
      }
      out["colors"] = Base64(bytes);
    }
    if (!display.texture.empty()) {
      TexCoords uvs = mesh.uvs;
      out["uvs"] = Float32Base64(uvs.data(), static_cast<size_t>(uvs.size()));
      const std::vector<std::uint8_t> jpeg =
          EncodeJpeg(Downsampled(display.texture, options.max_texture_size), kTextureJpegQuality);
      out["texture"] =
          "data:image/jpeg;base64," +
          Base64(std::string_view(reinterpret_cast<const char*>(jpeg.data()), jpeg.size()));
    }
    for (size_t m = 0; m < display.morphs.size(); ++m) {
      out["morphs"].push_back(
          {{"name", layer.morph_names[m]},
           {"offsets", PointsBase64(Points(display.morphs[m] - mesh.positions))}});
    }
    if (!display.frames.empty()) {
      nlohmann::json frames = {{"fps", layer.fps},
                               {"positions", nlohmann::json::array()},
                               {"labels", layer.frame_labels}};
      for (const Points& frame : display.frames) frames["positions"].push_back(PointsBase64(frame));
      out["frames"] = frames;
    }
    json["layers"].push_back(out);
  }
  json["notes"] = notes;
  // Inside <script>, "</" could close the element: JSON allows "<\/" for it.
  std::string text = json.dump();
  std::string escaped;
  escaped.reserve(text.size());
  for (size_t i = 0; i < text.size(); ++i) {
    escaped += text[i];
    if (text[i] == '<' && i + 1 < text.size() && text[i + 1] == '/') escaped += '\\';
  }
  return escaped;
}

void WriteViewerHtml(const std::string& path, const ViewerScene& scene,
                     const ViewerOptions& options) {
  CHECK(ViewerBuilt()) << "this facefit was built without the viewer: " << ViewerBuildNote();
  WriteFileAtomically(path,
                      "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>" +
                          HtmlEscape(scene.title) +
                          " - 3D view</title></head>\n<body>\n<script>window.FACEFIT_SCENE = " +
                          ViewerSceneJson(scene, options) + ";</script>\n<script>" + kViewerScript +
                          "</script>\n</body></html>\n");
}

}  // namespace facefit
