#include "facefit/synth/distractors.h"

#include <glog/logging.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>

#include "facefit/mesh/topology.h"
#include "facefit/synth/smooth_functions.h"
#include "facefit/util/errors.h"

namespace facefit {
namespace {

using synth_internal::SmoothProfile;
using synth_internal::SmoothStep;

// Proportions of the head relative to the face width W (a 140 mm wide face gives a head 157 mm
// wide, 235 mm tall and 196 mm deep), from typical adult anthropometry.
constexpr double kHeadHalfWidth = 0.56;
constexpr double kHeadHalfHeight = 0.84;
constexpr double kHeadHalfDepth = 0.70;
// Head centre this far (x W) below the top of the face; chin this far below the top.
constexpr double kHeadCentreBelowTop = 0.45;
constexpr double kChinBelowTop = 1.36;
// The scalp overlaps the face by this much inside its outline and sits this far behind the
// outline there (mm), and is bent toward the outline within kBlendDistance (mm) outside it.
constexpr double kScalpOverlap = 4.0;
constexpr double kScalpBehind = 1.5;
constexpr double kBlendDistance = 25.0;

// Makes every triangle face away from the vertical axis through `centre` (x, z) or, with
// `radial`, away from the point `centre`: the surfaces built here are convex around it.
void OrientOutward(const Eigen::Vector3d& centre, bool radial, Mesh* mesh) {
  for (int f = 0; f < mesh->num_triangles(); ++f) {
    const Eigen::Vector3d a = mesh->positions.row(mesh->triangles(f, 0)).transpose();
    const Eigen::Vector3d b = mesh->positions.row(mesh->triangles(f, 1)).transpose();
    const Eigen::Vector3d c = mesh->positions.row(mesh->triangles(f, 2)).transpose();
    Eigen::Vector3d out = (a + b + c) / 3.0 - centre;
    if (!radial) out.y() = 0.0;
    if ((b - a).cross(c - a).dot(out) < 0.0) std::swap(mesh->triangles(f, 1), mesh->triangles(f, 2));
  }
}

Mesh Ellipsoid(const Eigen::Vector3d& centre, const Eigen::Vector3d& radii, double tessellation,
               TexCoords* coordinates) {
  const double r = radii.maxCoeff();
  const int n_lat = std::max(6, static_cast<int>(std::ceil(M_PI * r / tessellation)));
  const int n_az = std::max(8, static_cast<int>(std::ceil(2 * M_PI * r / tessellation)));
  Mesh mesh;
  mesh.positions.resize(2 + (n_lat - 1) * n_az, 3);
  coordinates->resize(mesh.positions.rows(), 2);
  const double mean_radius = 0.5 * (radii.x() + radii.z());
  auto point = [&](double beta, double phi) {
    return Eigen::Vector3d(centre.x() + radii.x() * std::cos(beta) * std::sin(phi),
                           centre.y() + radii.y() * std::sin(beta),
                           centre.z() + radii.z() * std::cos(beta) * std::cos(phi));
  };
  mesh.positions.row(0) = point(-M_PI / 2, 0).transpose();
  coordinates->row(0) << 0, centre.y() - radii.y();
  for (int i = 1; i < n_lat; ++i) {
    const double beta = -M_PI / 2 + M_PI * i / n_lat;
    for (int k = 0; k < n_az; ++k) {
      const double phi = -M_PI + 2 * M_PI * k / n_az;
      const int v = 1 + (i - 1) * n_az + k;
      mesh.positions.row(v) = point(beta, phi).transpose();
      coordinates->row(v) << phi * mean_radius, mesh.positions(v, 1);
    }
  }
  const int top = static_cast<int>(mesh.positions.rows()) - 1;
  mesh.positions.row(top) = point(M_PI / 2, 0).transpose();
  coordinates->row(top) << 0, centre.y() + radii.y();
  std::vector<Eigen::Vector3i> triangles;
  auto ring = [&](int i, int k) { return 1 + (i - 1) * n_az + (k % n_az); };
  for (int k = 0; k < n_az; ++k) {
    triangles.emplace_back(0, ring(1, k), ring(1, k + 1));
    for (int i = 1; i + 1 < n_lat; ++i) {
      triangles.emplace_back(ring(i, k), ring(i + 1, k), ring(i + 1, k + 1));
      triangles.emplace_back(ring(i, k), ring(i + 1, k + 1), ring(i, k + 1));
    }
    triangles.emplace_back(top, ring(n_lat - 1, k + 1), ring(n_lat - 1, k));
  }
  mesh.triangles.resize(static_cast<Eigen::Index>(triangles.size()), 3);
  for (size_t f = 0; f < triangles.size(); ++f) mesh.triangles.row(f) = triangles[f].transpose();
  OrientOutward(centre, /*radial=*/true, &mesh);
  return mesh;
}

// Vertical elliptic tube (open ends) around (centre_x, centre_z) from y0 to y1.
Mesh Tube(double centre_x, double centre_z, double radius_x, double radius_z, double y0, double y1,
          double tessellation, TexCoords* coordinates) {
  const int n_az = std::max(8, static_cast<int>(std::ceil(2 * M_PI * std::max(radius_x, radius_z) / tessellation)));
  const int n_y = std::max(1, static_cast<int>(std::ceil((y1 - y0) / tessellation)));
  Mesh mesh;
  mesh.positions.resize((n_y + 1) * n_az, 3);
  coordinates->resize(mesh.positions.rows(), 2);
  for (int j = 0; j <= n_y; ++j) {
    for (int k = 0; k < n_az; ++k) {
      const double phi = -M_PI + 2 * M_PI * k / n_az;
      const int v = j * n_az + k;
      mesh.positions.row(v) << centre_x + radius_x * std::sin(phi), y0 + (y1 - y0) * j / n_y,
          centre_z + radius_z * std::cos(phi);
      coordinates->row(v) << phi * 0.5 * (radius_x + radius_z), mesh.positions(v, 1);
    }
  }
  mesh.triangles.resize(2 * n_y * n_az, 3);
  int f = 0;
  for (int j = 0; j < n_y; ++j) {
    for (int k = 0; k < n_az; ++k) {
      const int a = j * n_az + k, b = j * n_az + (k + 1) % n_az;
      const int c = a + n_az, d = b + n_az;
      mesh.triangles.row(f++) << a, b, d;
      mesh.triangles.row(f++) << a, d, c;
    }
  }
  return mesh;
}

// Keeps the triangles whose vertices all pass `keep` (vertices are kept, referenced or not).
template <typename Keep>
void KeepTriangles(Keep keep, Mesh* mesh) {
  std::vector<int> kept;
  for (int f = 0; f < mesh->num_triangles(); ++f) {
    if (keep(mesh->triangles(f, 0)) && keep(mesh->triangles(f, 1)) && keep(mesh->triangles(f, 2))) {
      kept.push_back(f);
    }
  }
  Triangles triangles(static_cast<Eigen::Index>(kept.size()), 3);
  for (size_t i = 0; i < kept.size(); ++i) triangles.row(i) = mesh->triangles.row(kept[i]);
  mesh->triangles = triangles;
}

// The face outline projected on the xy plane: inside test and distance.
class Outline2d {
 public:
  explicit Outline2d(const std::vector<Eigen::Vector3d>& outline) {
    for (const Eigen::Vector3d& p : outline) points_.emplace_back(p.x(), p.y());
  }
  bool empty() const { return points_.empty(); }
  // Signed distance in the plane: negative inside.
  double SignedDistance(const Eigen::Vector2d& p) const {
    bool inside = false;
    double best = std::numeric_limits<double>::infinity();
    const size_t n = points_.size();
    for (size_t i = 0, j = n - 1; i < n; j = i++) {
      const Eigen::Vector2d& a = points_[i];
      const Eigen::Vector2d& b = points_[j];
      if ((a.y() > p.y()) != (b.y() > p.y()) &&
          p.x() < (b.x() - a.x()) * (p.y() - a.y()) / (b.y() - a.y()) + a.x()) {
        inside = !inside;
      }
      const Eigen::Vector2d ab = b - a;
      const double t = std::clamp((p - a).dot(ab) / std::max(ab.squaredNorm(), 1e-30), 0.0, 1.0);
      best = std::min(best, (a + t * ab - p).norm());
    }
    return inside ? -best : best;
  }

 private:
  std::vector<Eigen::Vector2d> points_;
};

// Depth of the front of an ellipsoid at (x, y), or NaN outside its footprint.
double EllipsoidFrontZ(const Eigen::Vector3d& centre, const Eigen::Vector3d& radii, double x, double y) {
  const double dx = (x - centre.x()) / radii.x(), dy = (y - centre.y()) / radii.y();
  const double q = 1.0 - dx * dx - dy * dy;
  return q > 0.0 ? centre.z() + radii.z() * std::sqrt(q) : std::numeric_limits<double>::quiet_NaN();
}

Eigen::Vector3d Clamp01(const Eigen::Vector3d& color) { return color.cwiseMax(0.0).cwiseMin(1.0); }

}  // namespace

std::string SceneLabelName(int label) {
  switch (label) {
    case kLabelFace: return "face";
    case kLabelScalp: return "scalp";
    case kLabelHair: return "hair";
    case kLabelEar: return "ear";
    case kLabelNeck: return "neck";
    case kLabelShoulders: return "shoulders";
    case kLabelBackground: return "background";
    case kLabelEye: return "eye";
    case kLabelSpike: return "spike";
    default: return "none";
  }
}

void DistractorOptions::Check() const {
  auto check = [](const std::string& field, double value, double low, double high) {
    if (!(value >= low && value <= high)) {
      ThrowExpected("DistractorOptions." + field,
                    "a value in [" + std::to_string(low) + ", " + std::to_string(high) + "]",
                    std::to_string(value));
    }
  };
  check("background_gap_mm", background_gap_mm, 10.0, 100000.0);
  check("hair_dropout", hair_dropout, 0.0, 1.0);
  check("hair_noise_scale", hair_noise_scale, 0.0, 100.0);
  check("tessellation_mm", tessellation_mm, 0.5, 50.0);
}

FaceMeasures MeasureFace(const Mesh& face) {
  CHECK_GT(face.num_vertices(), 0);
  FaceMeasures measures;
  const Eigen::RowVector3d low = face.positions.colwise().minCoeff();
  const Eigen::RowVector3d high = face.positions.colwise().maxCoeff();
  measures.width = high.x() - low.x();
  measures.center_x = 0.5 * (low.x() + high.x());
  measures.top_y = high.y();
  measures.front_z = high.z();
  measures.center = 0.5 * (low + high).transpose();
  const std::vector<std::vector<int>> loops = BoundaryLoops(face.triangles, face.num_vertices());
  if (!loops.empty()) {
    for (int v : loops.front()) measures.outline.push_back(face.positions.row(v).transpose());
  }
  return measures;
}

std::vector<SceneSurface> MakeHeadDistractors(const FaceMeasures& face, const DistractorOptions& options,
                                              const SkinParameters& skin, Random* random) {
  options.Check();
  CHECK_GT(face.width, 0.0);
  const double w = face.width;
  const double t = options.tessellation_mm;
  const Eigen::Vector3d radii(kHeadHalfWidth * w, kHeadHalfHeight * w, kHeadHalfDepth * w);
  Eigen::Vector3d centre(face.center_x, face.top_y - kHeadCentreBelowTop * w, 0.0);
  // Head depth: the ellipsoid through the face's outline (median over outline points), or a
  // typical offset from the nose tip for a closed mesh.
  std::vector<double> depths;
  for (const Eigen::Vector3d& p : face.outline) {
    const double dx = (p.x() - centre.x()) / radii.x(), dy = (p.y() - centre.y()) / radii.y();
    const double q = 1.0 - dx * dx - dy * dy;
    if (q > 0.05) depths.push_back(p.z() - radii.z() * std::sqrt(q));
  }
  if (!depths.empty()) {
    std::nth_element(depths.begin(), depths.begin() + depths.size() / 2, depths.end());
    centre.z() = depths[depths.size() / 2];
  } else {
    centre.z() = face.front_z - 0.9 * w;
  }
  const double chin_y = face.top_y - kChinBelowTop * w;
  const Outline2d outline(face.outline);
  const bool open_face = !outline.empty();
  // Drawn in a fixed order whatever is switched on, so each switch leaves the others unchanged.
  const double hair_thickness = random->Uniform(6.0, 14.0);
  const double hairline_lift = random->Uniform(0.0, 10.0);
  std::vector<SceneSurface> surfaces;

  // Where the face is, the head is cut away: inside the outline (less the overlap), front half.
  auto covered_by_face = [&](const Eigen::Vector3d& p) {
    return open_face && p.z() > centre.z() &&
           outline.SignedDistance(Eigen::Vector2d(p.x(), p.y())) < -kScalpOverlap;
  };
  const double bottom_clip = centre.y() - 0.75 * radii.y();
  // Bends the front of an ellipsoid mesh toward the face's outline (the scalp, and the hair laid
  // over it before its thickness is added).
  auto bend_toward_outline = [&](Mesh* mesh) {
    for (int v = 0; v < mesh->num_vertices(); ++v) {
      Eigen::Vector3d p = mesh->positions.row(v).transpose();
      if (p.z() <= centre.z()) continue;
      const double d = outline.SignedDistance(Eigen::Vector2d(p.x(), p.y()));
      if (d > kBlendDistance) continue;
      int nearest = 0;
      double best = std::numeric_limits<double>::infinity();
      for (size_t i = 0; i < face.outline.size(); ++i) {
        const double e = std::hypot(face.outline[i].x() - p.x(), face.outline[i].y() - p.y());
        if (e < best) {
          best = e;
          nearest = static_cast<int>(i);
        }
      }
      const Eigen::Vector3d& b = face.outline[nearest];
      const double front = EllipsoidFrontZ(centre, radii, b.x(), b.y());
      if (std::isnan(front)) continue;
      const double weight = d <= 0.0 ? 1.0 : 1.0 - SmoothStep(0.0, kBlendDistance, d);
      mesh->positions(v, 2) += weight * (b.z() - kScalpBehind - front);
    }
  };

  if (open_face && options.scalp) {
    SceneSurface scalp;
    scalp.label = kLabelScalp;
    scalp.mesh = Ellipsoid(centre, radii, t, &scalp.color_coordinates);
    const Mesh unbent = scalp.mesh;
    KeepTriangles([&](int v) {
      const Eigen::Vector3d p = unbent.positions.row(v).transpose();
      return p.y() > bottom_clip && !covered_by_face(p);
    }, &scalp.mesh);
    bend_toward_outline(&scalp.mesh);
    const SkinParameters tone = skin;
    scalp.color = [tone](const Eigen::Vector2d& q) {
      return Clamp01(tone.tone * (0.94 + 0.1 * ValueNoise(q.x() / 9.0, q.y() / 9.0, tone.pattern_seed + 7)));
    };
    surfaces.push_back(std::move(scalp));
  }

  if (open_face && options.hair) {
    // Hairline by azimuth from the front: just above the face, down to the temples, the nape.
    const double top = face.top_y + 3.0 + hairline_lift;
    const SmoothProfile hairline{{0.0, top}, {0.45, top}, {1.1, centre.y() - 0.05 * radii.y()},
                                 {1.6, centre.y() - 0.2 * radii.y()}, {3.2, centre.y() - 0.6 * radii.y()}};
    SceneSurface hair;
    hair.label = kLabelHair;
    hair.mesh = Ellipsoid(centre, radii, t, &hair.color_coordinates);
    const Mesh unbent = hair.mesh;
    bend_toward_outline(&hair.mesh);
    std::vector<bool> keep(hair.mesh.num_vertices());
    for (int v = 0; v < hair.mesh.num_vertices(); ++v) {
      const Eigen::Vector3d p = unbent.positions.row(v).transpose();
      const double azimuth = std::abs(std::atan2(p.x() - centre.x(), p.z() - centre.z()));
      const double line = hairline(azimuth);
      keep[v] = p.y() > line - 1.0 && !covered_by_face(p) && p.y() > bottom_clip;
      // Thickness grows from nothing at the hairline over 12 mm, along the ellipsoid normal.
      const Eigen::Vector3d normal = (p - centre).cwiseQuotient(radii.cwiseProduct(radii)).normalized();
      hair.mesh.positions.row(v) += (hair_thickness * SmoothStep(line, line + 12.0, p.y()) * normal).transpose();
    }
    KeepTriangles([&](int v) { return keep[v]; }, &hair.mesh);
    const SkinParameters tone = skin;
    hair.color = [tone](const Eigen::Vector2d& q) {
      const double strands = ValueNoise(q.x() / 0.8, q.y() / 6.0, tone.pattern_seed + 11);
      return Clamp01(tone.hair * (0.65 + 0.7 * strands));
    };
    hair.dropout_probability = options.hair_dropout;
    hair.noise_scale = options.hair_noise_scale;
    surfaces.push_back(std::move(hair));
  }

  if (open_face && options.ears) {
    const double ear_y = face.top_y - 0.57 * w;
    const Eigen::Vector3d ear_radii(0.06 * w, 0.22 * w, 0.13 * w);
    for (const double side : {1.0, -1.0}) {
      const double dy = (ear_y - centre.y()) / radii.y();
      const double head_x = radii.x() * std::sqrt(std::max(0.0, 1.0 - dy * dy));
      const Eigen::Vector3d ear_centre(centre.x() + side * (head_x + 0.3 * ear_radii.x()), ear_y, centre.z());
      SceneSurface ear;
      ear.label = kLabelEar;
      ear.mesh = Ellipsoid(ear_centre, ear_radii, t, &ear.color_coordinates);
      const SkinParameters tone = skin;
      ear.color = [tone](const Eigen::Vector2d&) {
        return Clamp01(tone.tone.cwiseProduct(Eigen::Vector3d(1.02, 0.92, 0.92)));
      };
      surfaces.push_back(std::move(ear));
    }
  }

  if (options.neck) {
    SceneSurface neck;
    neck.label = kLabelNeck;
    neck.mesh = Tube(centre.x(), centre.z() - 0.05 * radii.z(), 0.37 * w, 0.36 * w, chin_y - 0.95 * w,
                     centre.y(), t, &neck.color_coordinates);
    OrientOutward(Eigen::Vector3d(centre.x(), 0.0, centre.z() - 0.05 * radii.z()), false, &neck.mesh);
    const SkinParameters tone = skin;
    neck.color = [tone](const Eigen::Vector2d& q) {
      return Clamp01(tone.tone * (0.90 + 0.1 * ValueNoise(q.x() / 9.0, q.y() / 9.0, tone.pattern_seed + 13)));
    };
    surfaces.push_back(std::move(neck));
  }

  if (options.shoulders) {
    SceneSurface shoulders;
    shoulders.label = kLabelShoulders;
    const Eigen::Vector3d torso_centre(centre.x(), chin_y - 1.07 * w, centre.z() + 0.2 * radii.z());
    const Eigen::Vector3d torso_radii(1.32 * w, 0.64 * w, 0.78 * w);
    shoulders.mesh = Ellipsoid(torso_centre, torso_radii, t, &shoulders.color_coordinates);
    const Eigen::Vector3d cloth(random->Uniform(0.1, 0.6), random->Uniform(0.1, 0.6), random->Uniform(0.1, 0.6));
    shoulders.color = [cloth](const Eigen::Vector2d& q) {
      return Clamp01(cloth * (0.85 + 0.3 * ValueNoise(q.x() / 1.5, q.y() / 1.5, 17)));
    };
    surfaces.push_back(std::move(shoulders));
  }
  return surfaces;
}

SceneSurface MakeEyeball(const Eigen::Vector3d& center, double radius, const Eigen::Vector3d& forward,
                         const Eigen::Vector3d& iris, double tessellation_mm) {
  SceneSurface eye;
  eye.label = kLabelEye;
  TexCoords unused;
  eye.mesh = Ellipsoid(center, Eigen::Vector3d::Constant(radius), tessellation_mm, &unused);
  // Colour coordinates: angle (degrees) between the point's direction and `forward`.
  eye.color_coordinates.resize(eye.mesh.num_vertices(), 2);
  for (int v = 0; v < eye.mesh.num_vertices(); ++v) {
    const Eigen::Vector3d direction = (eye.mesh.positions.row(v).transpose() - center).normalized();
    eye.color_coordinates.row(v) << std::acos(std::clamp(direction.dot(forward), -1.0, 1.0)) * 180.0 / M_PI, 0.0;
  }
  eye.color = [iris](const Eigen::Vector2d& q) -> Eigen::Vector3d {
    const double angle = q.x();
    if (angle < 9.5) return Eigen::Vector3d(0.03, 0.03, 0.03);
    if (angle < 29.0) return iris;
    return Eigen::Vector3d(0.92, 0.90, 0.88);
  };
  return eye;
}

SceneSurface MakeBackgroundWall(const RangeCamera& camera, double depth_mm) {
  CHECK_GT(depth_mm, 0.0);
  SceneSurface wall;
  wall.label = kLabelBackground;
  // A pixel of margin beyond the image on every side.
  const double half_x = depth_mm * (0.5 * camera.cols + 1.0) / camera.focal_px;
  const double half_y = depth_mm * (0.5 * camera.rows + 1.0) / camera.focal_px;
  wall.mesh.positions.resize(4, 3);
  wall.mesh.positions << -half_x, -half_y, -depth_mm, half_x, -half_y, -depth_mm, half_x, half_y,
      -depth_mm, -half_x, half_y, -depth_mm;
  wall.mesh.triangles.resize(2, 3);
  wall.mesh.triangles << 0, 1, 2, 0, 2, 3;  // Counter-clockwise seen from the camera (+z).
  wall.color_coordinates = wall.mesh.positions.leftCols(2);
  wall.color = [](const Eigen::Vector2d& q) {
    return Eigen::Vector3d::Constant(0.55 + 0.1 * ValueNoise(q.x() / 40.0, q.y() / 40.0, 23));
  };
  return wall;
}

}  // namespace facefit
