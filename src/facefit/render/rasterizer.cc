#include "facefit/render/rasterizer.h"

#include <glog/logging.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>
#include <thread>

#include "facefit/mesh/normals.h"
#include "facefit/util/errors.h"
#include "facefit/util/parallel.h"

namespace facefit {

ViewFrame ViewFrame::Rotated(const Eigen::Matrix3d& rotation) const {
  ViewFrame frame;
  frame.up = rotation * up;
  frame.forward = rotation * forward;
  return frame;
}

double ViewYawDeg(View view) {
  switch (view) {
    case View::kFront: return 0.0;
    case View::kThreeQuarter: return 45.0;
    case View::kProfile: return 90.0;
  }
  return 0.0;
}

std::string ViewName(View view) {
  switch (view) {
    case View::kFront: return "front";
    case View::kThreeQuarter: return "three_quarter";
    case View::kProfile: return "profile";
  }
  return "front";
}

std::vector<View> AllViews() { return {View::kFront, View::kThreeQuarter, View::kProfile}; }

Camera Camera::LookAt(const Eigen::Vector3d& eye, const Eigen::Vector3d& target,
                      const Eigen::Vector3d& up, Projection projection) {
  const Eigen::Vector3d backward = (eye - target).normalized();
  const Eigen::Vector3d right = up.cross(backward).normalized();
  CHECK(right.allFinite() && right.norm() > 0.5) << "LookAt: up is parallel to the view direction";
  const Eigen::Vector3d true_up = backward.cross(right);
  Camera camera;
  camera.projection = projection;
  camera.eye = eye;
  camera.camera_from_world.row(0) = right.transpose();
  camera.camera_from_world.row(1) = true_up.transpose();
  camera.camera_from_world.row(2) = backward.transpose();
  return camera;
}

Camera FrameView(const Points& positions, const ViewFrame& frame, double yaw_deg, double aspect,
                 Camera::Projection projection, double margin, double vertical_fov_deg) {
  CHECK_GT(positions.rows(), 0) << "FrameView needs at least one point";
  CHECK(margin >= 0.0 && margin <= 0.45) << "margin " << margin;
  CHECK_GT(aspect, 0.0);
  const Eigen::Vector3d forward = frame.forward.normalized();
  Eigen::Vector3d up = frame.up - frame.up.dot(forward) * forward;
  CHECK_GT(up.norm(), 1e-9) << "ViewFrame: up is parallel to forward";
  up.normalize();
  const Eigen::Vector3d backward =
      Eigen::AngleAxisd(yaw_deg * M_PI / 180.0, up) * forward;  // From the face to the eye.
  const Eigen::Vector3d right = up.cross(backward);

  const Eigen::Vector3d lo = positions.colwise().minCoeff().transpose();
  const Eigen::Vector3d hi = positions.colwise().maxCoeff().transpose();
  Eigen::Vector3d centre = 0.5 * (lo + hi);
  Eigen::Vector3d min_c = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
  Eigen::Vector3d max_c = -min_c;
  for (Eigen::Index i = 0; i < positions.rows(); ++i) {
    const Eigen::Vector3d q = positions.row(i).transpose() - centre;
    const Eigen::Vector3d c(right.dot(q), up.dot(q), backward.dot(q));
    min_c = min_c.cwiseMin(c);
    max_c = max_c.cwiseMax(c);
  }
  // Centre the projected extent, so a lopsided mesh still sits in the middle of the picture.
  centre += right * 0.5 * (min_c.x() + max_c.x()) + up * 0.5 * (min_c.y() + max_c.y());
  const double half_w = std::max(0.5 * (max_c.x() - min_c.x()), 0.0);
  const double half_h = std::max(0.5 * (max_c.y() - min_c.y()), 0.0);
  const double size = std::max({half_w, half_h, 0.5 * (max_c.z() - min_c.z()), 1e-12});
  const double usable = 1.0 - 2.0 * margin;

  Camera camera;
  if (projection == Camera::Projection::kOrthographic) {
    camera = Camera::LookAt(centre + backward * (max_c.z() + 2.0 * size), centre, up, projection);
    camera.ortho_half_height = std::max(std::max(half_h, half_w / aspect) / usable, 1e-12);
    return camera;
  }
  // Smallest eye distance D (from the centre, along backward) at which every point projects
  // inside the usable part of the image: |lateral| / (D - depth) <= tan(fov / 2) * usable.
  const double tan_y = std::tan(0.5 * vertical_fov_deg * M_PI / 180.0) * usable;
  const double tan_x = tan_y * aspect;
  double distance = max_c.z() + 1e-6 * size;
  for (Eigen::Index i = 0; i < positions.rows(); ++i) {
    const Eigen::Vector3d q = positions.row(i).transpose() - centre;
    const double depth = backward.dot(q);
    distance = std::max({distance, depth + std::abs(right.dot(q)) / tan_x,
                         depth + std::abs(up.dot(q)) / tan_y});
  }
  camera = Camera::LookAt(centre + backward * distance, centre, up, projection);
  camera.vertical_fov_deg = vertical_fov_deg;
  camera.near = 1e-6 * size;
  return camera;
}

void RenderOptions::Check() const {
  if (width < 1 || width > 16384) ThrowExpected("RenderOptions.width", "1..16384", std::to_string(width));
  if (height < 1 || height > 16384) {
    ThrowExpected("RenderOptions.height", "1..16384", std::to_string(height));
  }
  if (supersample < 1 || supersample > 8) {
    ThrowExpected("RenderOptions.supersample", "1..8", std::to_string(supersample));
  }
  if (max_threads < 1) ThrowExpected("RenderOptions.max_threads", ">= 1", std::to_string(max_threads));
  if (!(light.ambient >= 0 && light.ambient <= 1)) {
    ThrowExpected("RenderOptions.light.ambient", "[0, 1]", std::to_string(light.ambient));
  }
  if (!(light.diffuse >= 0 && light.diffuse <= 1)) {
    ThrowExpected("RenderOptions.light.diffuse", "[0, 1]", std::to_string(light.diffuse));
  }
  if (!(light.direction.norm() > 0)) {
    ThrowExpected("RenderOptions.light.direction", "a non-zero vector", "zero");
  }
}

namespace {

double Wrap(double t, bool repeat) { return repeat ? t - std::floor(t) : std::clamp(t, 0.0, 1.0); }

// Per-sample visibility over a band of rows [row0, row0 + rows): the nearest triangle and its
// perspective-correct barycentrics. Bands keep the buffers small and reused, which matters more
// than arithmetic here: touching fresh pages of a frame-sized buffer dominated the frame time.
struct VisibilityBuffer {
  int width = 0, rows = 0, row0 = 0;
  std::vector<float> closeness;  // Larger is nearer; -inf where nothing was drawn.
  std::vector<int> object;
  std::vector<int> triangle;
  std::vector<float> b1, b2;  // Barycentric weights of corners 1 and 2.

  VisibilityBuffer(int w, int band_rows)
      : width(w), rows(band_rows), closeness(static_cast<size_t>(w) * band_rows),
        object(closeness.size()), triangle(closeness.size()), b1(closeness.size()),
        b2(closeness.size()) {}
  void Clear(int first_row) {
    row0 = first_row;
    std::fill(closeness.begin(), closeness.end(), -std::numeric_limits<float>::infinity());
    std::fill(triangle.begin(), triangle.end(), -1);
  }
};

// A mesh ready to shade: world normals and a checked colour source.
struct PreparedMesh {
  const Mesh* mesh = nullptr;
  const Material* material = nullptr;
  Points face_normals;
  Points vertex_normals;       // Empty when shading flat.
  const Points* colors = nullptr;  // kVertexColors.
};

PreparedMesh Prepare(const SceneMesh& item, int index, const RenderOptions& options) {
  CHECK(item.mesh != nullptr) << "scene mesh " << index << " is null";
  const Mesh& mesh = *item.mesh;
  const Material& material = item.material;
  const std::string where = "scene mesh " + std::to_string(index);
  if (!(material.opacity > 0.0 && material.opacity <= 1.0)) {
    ThrowExpected(where + " material.opacity", "(0, 1]", std::to_string(material.opacity));
  }
  PreparedMesh prepared;
  prepared.mesh = &mesh;
  prepared.material = &material;
  prepared.face_normals = FaceNormals(mesh.positions, mesh.triangles);
  if (options.smooth_normals) {
    prepared.vertex_normals = mesh.normals.rows() == mesh.positions.rows()
                                  ? mesh.normals
                                  : VertexNormals(mesh.positions, mesh.triangles);
  }
  switch (material.source) {
    case Material::Source::kUniform:
      break;
    case Material::Source::kVertexColors:
      prepared.colors = material.vertex_colors.rows() > 0 ? &material.vertex_colors : &mesh.colors;
      if (prepared.colors->rows() != mesh.num_vertices()) {
        ThrowExpected(where + " vertex colours", std::to_string(mesh.num_vertices()) + " rows",
                      std::to_string(prepared.colors->rows()));
      }
      break;
    case Material::Source::kTexture:
      if (material.texture == nullptr || material.texture->empty()) {
        ThrowExpected(where + " material.texture", "an image", "none");
      }
      if (material.texture->channels < 1) {
        ThrowExpected(where + " texture channels", "1..4", std::to_string(material.texture->channels));
      }
      if (mesh.has_per_corner_uvs()) {
        if (mesh.uv_triangles.rows() != mesh.triangles.rows()) {
          ThrowExpected(where + " uv_triangles", std::to_string(mesh.num_triangles()) + " rows",
                        std::to_string(mesh.uv_triangles.rows()));
        }
      } else if (mesh.uvs.rows() != mesh.num_vertices()) {
        ThrowExpected(where + " uvs", std::to_string(mesh.num_vertices()) + " per-vertex rows",
                      std::to_string(mesh.uvs.rows()));
      }
      break;
  }
  return prepared;
}

// Screen-space vertex: pixel coordinates (of the supersampled buffer), closeness, 1/w.
struct ScreenVertex {
  double x = 0, y = 0, closeness = 0, inv_w = 1;
  bool valid = false;
};

std::vector<ScreenVertex> Project(const Points& positions, const Camera& camera, int width,
                                  int height) {
  std::vector<ScreenVertex> out(positions.rows());
  const double aspect = static_cast<double>(width) / height;
  const bool perspective = camera.projection == Camera::Projection::kPerspective;
  const double focal = perspective ? 1.0 / std::tan(0.5 * camera.vertical_fov_deg * M_PI / 180.0)
                                   : 1.0 / camera.ortho_half_height;
  for (Eigen::Index i = 0; i < positions.rows(); ++i) {
    const Eigen::Vector3d c = camera.ToCamera(positions.row(i).transpose());
    ScreenVertex& v = out[i];
    double nx, ny;
    if (perspective) {
      const double depth = -c.z();
      if (!(depth > camera.near)) continue;
      v.inv_w = 1.0 / depth;
      v.closeness = v.inv_w;  // 1/depth is affine in screen space and grows towards the eye.
      nx = focal * c.x() * v.inv_w / aspect;
      ny = focal * c.y() * v.inv_w;
    } else {
      v.inv_w = 1.0;
      v.closeness = c.z();
      nx = focal * c.x() / aspect;
      ny = focal * c.y();
    }
    v.x = 0.5 * (nx + 1.0) * width;
    v.y = 0.5 * (1.0 - ny) * height;
    v.valid = std::isfinite(v.x) && std::isfinite(v.y);
  }
  return out;
}

// Edge function (b - a) x (p - a) of the directed edge a -> b at p = (px, py): its sign tells the
// side of line ab; over a triangle's three edges divided by its signed area it gives the
// barycentrics. Evaluated with the endpoints in vertex-index order (negated for the other
// direction), so the two triangles sharing an edge get bit-identical values and no pixel centre
// on it is lost to rounding.
double EdgeFunction(const ScreenVertex& a, int ia, const ScreenVertex& b, int ib, double px, double py) {
  if (ia > ib) return -EdgeFunction(b, ib, a, ia, px, py);
  return (b.x - a.x) * (py - a.y) - (b.y - a.y) * (px - a.x);
}

// Sample-row range [first, last] a triangle may cover; first > last when it covers nothing
// (off screen, behind the eye, degenerate or culled).
void TriangleRows(const ScreenVertex& v0, const ScreenVertex& v1, const ScreenVertex& v2,
                  bool cull_back_faces, int height, int* first, int* last) {
  *first = 1;
  *last = 0;
  if (!v0.valid || !v1.valid || !v2.valid) return;
  const double area = (v1.x - v0.x) * (v2.y - v0.y) - (v1.y - v0.y) * (v2.x - v0.x);
  if (area == 0.0 || !std::isfinite(area)) return;
  // Counter-clockwise in the world seen from the front is clockwise on a y-down screen.
  if (cull_back_faces && area > 0.0) return;
  *first = std::max(0, static_cast<int>(std::ceil(std::min({v0.y, v1.y, v2.y}) - 0.5)));
  *last = std::min(height - 1, static_cast<int>(std::floor(std::max({v0.y, v1.y, v2.y}) - 0.5)));
}

// Writes the nearest fragment of triangles `faces` of `mesh` into the band of `buffer`; a
// fragment must also be nearer than `limit` (the opaque surface, for translucent passes) when
// given.
void Rasterize(const Mesh& mesh, int object, const std::vector<int>& faces,
               const std::vector<ScreenVertex>& screen, const std::vector<float>* limit,
               VisibilityBuffer* buffer) {
  const int width = buffer->width;
  const int band_first = buffer->row0, band_last = buffer->row0 + buffer->rows - 1;
  for (const int f : faces) {
    const ScreenVertex& v0 = screen[mesh.triangles(f, 0)];
    const ScreenVertex& v1 = screen[mesh.triangles(f, 1)];
    const ScreenVertex& v2 = screen[mesh.triangles(f, 2)];
    const double area = (v1.x - v0.x) * (v2.y - v0.y) - (v1.y - v0.y) * (v2.x - v0.x);
    const int x_begin = std::max(0, static_cast<int>(std::ceil(std::min({v0.x, v1.x, v2.x}) - 0.5)));
    const int x_end = std::min(width - 1, static_cast<int>(std::floor(std::max({v0.x, v1.x, v2.x}) - 0.5)));
    const int y_begin = std::max(band_first, static_cast<int>(std::ceil(std::min({v0.y, v1.y, v2.y}) - 0.5)));
    const int y_end = std::min(band_last, static_cast<int>(std::floor(std::max({v0.y, v1.y, v2.y}) - 0.5)));
    if (x_begin > x_end || y_begin > y_end) continue;
    const double inv_area = 1.0 / area;
    const int i0 = mesh.triangles(f, 0), i1 = mesh.triangles(f, 1), i2 = mesh.triangles(f, 2);
    // A pixel centre exactly on an edge belongs to the triangle on the positive side of the
    // edge's index-ordered direction, so a shared edge is drawn once, by one of its triangles.
    const double sign = area > 0 ? 1.0 : -1.0;
    const bool take0 = sign * (i1 < i2 ? 1 : -1) > 0;
    const bool take1 = sign * (i2 < i0 ? 1 : -1) > 0;
    const bool take2 = sign * (i0 < i1 ? 1 : -1) > 0;
    auto inside = [sign](double e, bool take_ties) { return sign * e > 0.0 || (e == 0.0 && take_ties); };
    for (int y = y_begin; y <= y_end; ++y) {
      const double py = y + 0.5;
      for (int x = x_begin; x <= x_end; ++x) {
        const double px = x + 0.5;
        // Edge functions opposite each corner; l_k = e_k / area are the barycentrics.
        const double e0 = EdgeFunction(v1, i1, v2, i2, px, py);
        const double e1 = EdgeFunction(v2, i2, v0, i0, px, py);
        const double e2 = EdgeFunction(v0, i0, v1, i1, px, py);
        if (!inside(e0, take0) || !inside(e1, take1) || !inside(e2, take2)) continue;
        const double l0 = e0 * inv_area, l1 = e1 * inv_area, l2 = e2 * inv_area;
        const float closeness =
            static_cast<float>(l0 * v0.closeness + l1 * v1.closeness + l2 * v2.closeness);
        const size_t s = static_cast<size_t>(y - band_first) * width + x;
        if (!(closeness > buffer->closeness[s])) continue;
        if (limit != nullptr && !(closeness > (*limit)[s])) continue;
        // Perspective-correct weights (for orthographic cameras inv_w = 1 and they are l_k).
        const double w0 = l0 * v0.inv_w, w1 = l1 * v1.inv_w, w2 = l2 * v2.inv_w;
        const double sum = w0 + w1 + w2;
        buffer->closeness[s] = closeness;
        buffer->object[s] = object;
        buffer->triangle[s] = f;
        buffer->b1[s] = static_cast<float>(w1 / sum);
        buffer->b2[s] = static_cast<float>(w2 / sum);
      }
    }
  }
}

Rgb ShadeSample(const PreparedMesh& prepared, int f, double b1, double b2, const Camera& camera,
                const Eigen::Vector3d& light_world, const RenderOptions& options) {
  const Mesh& mesh = *prepared.mesh;
  const Material& material = *prepared.material;
  const double b0 = 1.0 - b1 - b2;
  const int i0 = mesh.triangles(f, 0), i1 = mesh.triangles(f, 1), i2 = mesh.triangles(f, 2);
  Rgb albedo = material.color;
  if (material.source == Material::Source::kVertexColors) {
    const Points& c = *prepared.colors;
    albedo = b0 * c.row(i0).transpose() + b1 * c.row(i1).transpose() + b2 * c.row(i2).transpose();
  } else if (material.source == Material::Source::kTexture) {
    Eigen::Vector2d uv;
    if (mesh.has_per_corner_uvs()) {
      uv = b0 * mesh.uvs.row(mesh.uv_triangles(f, 0)).transpose() +
           b1 * mesh.uvs.row(mesh.uv_triangles(f, 1)).transpose() +
           b2 * mesh.uvs.row(mesh.uv_triangles(f, 2)).transpose();
    } else {
      uv = b0 * mesh.uvs.row(i0).transpose() + b1 * mesh.uvs.row(i1).transpose() +
           b2 * mesh.uvs.row(i2).transpose();
    }
    albedo = SampleTexture(*material.texture, uv.x(), uv.y(), material.repeat_texture);
  }
  if (!material.lit) return albedo;

  Eigen::Vector3d normal = prepared.face_normals.row(f).transpose();
  if (prepared.vertex_normals.rows() > 0) {
    const Eigen::Vector3d smooth = b0 * prepared.vertex_normals.row(i0).transpose() +
                                   b1 * prepared.vertex_normals.row(i1).transpose() +
                                   b2 * prepared.vertex_normals.row(i2).transpose();
    if (smooth.squaredNorm() > 1e-24) normal = smooth.normalized();
  }
  Eigen::Vector3d to_eye;
  if (camera.projection == Camera::Projection::kPerspective) {
    const Eigen::Vector3d p = b0 * mesh.positions.row(i0).transpose() +
                              b1 * mesh.positions.row(i1).transpose() +
                              b2 * mesh.positions.row(i2).transpose();
    to_eye = camera.eye - p;
  } else {
    to_eye = camera.camera_from_world.row(2).transpose();
  }
  if (normal.dot(to_eye) < 0.0) normal = -normal;  // Two-sided: light the side we see.
  const double lambert = std::max(0.0, normal.dot(light_world));
  return albedo * (options.light.ambient + options.light.diffuse * lambert);
}

}  // namespace

Rgb SampleTexture(const Image& image, double u, double v, bool repeat) {
  const double x = Wrap(u, repeat) * image.width - 0.5;
  const double y = (1.0 - Wrap(v, repeat)) * image.height - 0.5;
  const int x0 = static_cast<int>(std::floor(x)), y0 = static_cast<int>(std::floor(y));
  const double fx = x - x0, fy = y - y0;
  auto texel = [&](int xi, int yi) -> Rgb {
    if (repeat) {
      xi = ((xi % image.width) + image.width) % image.width;
      yi = ((yi % image.height) + image.height) % image.height;
    } else {
      xi = std::clamp(xi, 0, image.width - 1);
      yi = std::clamp(yi, 0, image.height - 1);
    }
    const std::uint8_t* p = image.at(xi, yi);
    if (image.channels >= 3) return Rgb(p[0], p[1], p[2]) / 255.0;
    return Rgb(p[0], p[0], p[0]) / 255.0;
  };
  return (1 - fy) * ((1 - fx) * texel(x0, y0) + fx * texel(x0 + 1, y0)) +
         fy * ((1 - fx) * texel(x0, y0 + 1) + fx * texel(x0 + 1, y0 + 1));
}

Image Render(const std::vector<SceneMesh>& scene, const Camera& camera,
             const RenderOptions& options) {
  options.Check();
  const int ss = options.supersample;
  const int width = options.width * ss, height = options.height * ss;
  std::vector<PreparedMesh> prepared;
  prepared.reserve(scene.size());
  for (size_t i = 0; i < scene.size(); ++i) {
    prepared.push_back(Prepare(scene[i], static_cast<int>(i), options));
  }
  const Eigen::Vector3d light_world =
      (options.light.in_camera_frame
           ? Eigen::Vector3d(camera.camera_from_world.transpose() * options.light.direction)
           : options.light.direction)
          .normalized();

  // Output rows are processed in bands of kBandPixels (times the supersampling in sample rows);
  // every triangle is listed in the bands its rows touch.
  constexpr int kBandPixels = 16;
  const int band_rows = kBandPixels * ss;
  const int num_bands = (height + band_rows - 1) / band_rows;
  std::vector<std::vector<ScreenVertex>> screen(scene.size());
  // faces[band][object]: triangles of that object touching that band.
  std::vector<std::vector<std::vector<int>>> faces(
      num_bands, std::vector<std::vector<int>>(scene.size()));
  for (size_t i = 0; i < scene.size(); ++i) {
    const Mesh& mesh = *scene[i].mesh;
    screen[i] = Project(mesh.positions, camera, width, height);
    for (int f = 0; f < mesh.num_triangles(); ++f) {
      int first = 0, last = 0;
      TriangleRows(screen[i][mesh.triangles(f, 0)], screen[i][mesh.triangles(f, 1)],
                   screen[i][mesh.triangles(f, 2)], options.cull_back_faces, height, &first, &last);
      for (int b = first < 0 ? 0 : first / band_rows; first <= last && b <= last / band_rows; ++b) {
        faces[b][i].push_back(f);
      }
    }
  }

  Image image(options.width, options.height, 3);
  const double inv = 1.0 / (ss * ss);
  // Bands are independent: threads take every n-th band, each with its own small buffers, and
  // write disjoint rows of `image`.
  auto render_bands = [&](int first_band, int band_step) {
    VisibilityBuffer opaque(width, band_rows), layer(width, band_rows);
    std::vector<float> color(static_cast<size_t>(width) * band_rows * 3);
    auto shade_buffer = [&](const VisibilityBuffer& buffer, double opacity) {
      for (size_t s = 0; s < buffer.triangle.size(); ++s) {
        if (buffer.triangle[s] < 0) continue;
        const Rgb c = ShadeSample(prepared[buffer.object[s]], buffer.triangle[s], buffer.b1[s],
                                  buffer.b2[s], camera, light_world, options);
        for (int k = 0; k < 3; ++k) {
          const float value = static_cast<float>(std::clamp(c[k], 0.0, 1.0));
          color[3 * s + k] = static_cast<float>(opacity * value + (1.0 - opacity) * color[3 * s + k]);
        }
      }
    };
    for (int b = first_band; b < num_bands; b += band_step) {
      const int row0 = b * band_rows;
      for (size_t s = 0; s < color.size() / 3; ++s) {
        for (int k = 0; k < 3; ++k) color[3 * s + k] = static_cast<float>(options.background[k]);
      }
      opaque.Clear(row0);
      for (size_t i = 0; i < scene.size(); ++i) {
        if (scene[i].material.opacity >= 1.0) {
          Rasterize(*scene[i].mesh, static_cast<int>(i), faces[b][i], screen[i], nullptr, &opaque);
        }
      }
      shade_buffer(opaque, 1.0);
      for (size_t i = 0; i < scene.size(); ++i) {
        if (scene[i].material.opacity >= 1.0) continue;
        layer.Clear(row0);
        Rasterize(*scene[i].mesh, static_cast<int>(i), faces[b][i], screen[i], &opaque.closeness,
                  &layer);
        shade_buffer(layer, scene[i].material.opacity);
      }
      // Box-filter the band's samples down to output pixels.
      for (int y = row0 / ss; y < std::min(options.height, (row0 + band_rows) / ss); ++y) {
        for (int x = 0; x < options.width; ++x) {
          for (int k = 0; k < 3; ++k) {
            double sum = 0.0;
            for (int dy = 0; dy < ss; ++dy) {
              const size_t row = static_cast<size_t>(y * ss + dy - row0) * width;
              for (int dx = 0; dx < ss; ++dx) sum += color[3 * (row + x * ss + dx) + k];
            }
            image.at(x, y)[k] =
                static_cast<std::uint8_t>(std::lround(std::clamp(sum * inv, 0.0, 1.0) * 255.0));
          }
        }
      }
    }
  };
  const int threads = std::clamp(MaxThreads(), 1, std::min(options.max_threads, num_bands));
  std::vector<std::thread> workers;
  for (int t = 1; t < threads; ++t) workers.emplace_back(render_bands, t, threads);
  render_bands(0, threads);
  for (std::thread& worker : workers) worker.join();
  return image;
}

Image RenderMesh(const Mesh& mesh, const Material& material, const Camera& camera,
                 const RenderOptions& options) {
  return Render({SceneMesh{&mesh, material}}, camera, options);
}

}  // namespace facefit
