#include "facefit/synth/synth_case.h"

#include <glog/logging.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <sstream>

#include "facefit/io/read_mesh.h"
#include "facefit/io/transform_json.h"
#include "facefit/mesh/normals.h"
#include "facefit/util/atomic_file.h"
#include "facefit/util/errors.h"

namespace facefit {
namespace {

// Random streams derived from a case's seed (random.h): one purpose each.
constexpr std::uint64_t kPoseStream = 11;
constexpr std::uint64_t kDistractorStream = 12;
constexpr std::uint64_t kSkinStream = 13;
constexpr std::uint64_t kNoiseStreamBase = 1000;
// Side (texels) of ground_truth_texture.png.
constexpr int kTextureSize = 512;
// Where the skin layout puts a mesh's nose tip, and the face width it assumes (mm): those of the
// mean FaceModel face.
constexpr double kSkinNoseTipY = -19.4;
constexpr double kSkinFaceWidth = 139.0;
// A template vertex counts as measured when the valid face point of its pixel lies within
// kVisibleDepthSlack + kVisibleDepthPixels pixel footprints of it in depth (mm): enough for
// the half-pixel offset between its ray and the pixel centre's on a surface seen at up to ~75
// degrees (0.7 px * tan 75 = 2.6 px), much less than the depth step of an occluding nose or lid.
constexpr double kVisibleDepthSlack = 1.0;
constexpr double kVisibleDepthPixels = 3.0;

double MillimetresPerUnit(const std::string& unit) {
  if (unit == "mm") return 1.0;
  if (unit == "cm") return 10.0;
  if (unit == "m") return 1000.0;
  LOG(FATAL) << "unit " << unit;
  return 0.0;
}

bool IsUnit(const std::string& unit) { return unit == "mm" || unit == "cm" || unit == "m"; }

nlohmann::json ToJson(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }

// The scanner's parameters; the spike ones only when spikes are on, so that case.json of a case
// without spikes keeps the bytes it had before spikes existed.
nlohmann::json ToJson(const ScannerOptions& o) {
  nlohmann::json json = {{"rows", o.rows},
                         {"cols", o.cols},
                         {"pixel_size_mm", o.pixel_size_mm},
                         {"distance_mm", o.distance_mm},
                         {"grazing_angle_deg", o.grazing_angle_deg},
                         {"noise_sigma_mm", o.noise_sigma_mm},
                         {"hole_count", o.hole_count},
                         {"hole_radius_mm", o.hole_radius_mm}};
  if (o.spike_fraction > 0.0) {
    json["spike_fraction"] = o.spike_fraction;
    json["spike_min_mm"] = o.spike_min_mm;
    json["spike_max_mm"] = o.spike_max_mm;
    json["spike_cluster_pixels"] = o.spike_cluster_pixels;
  }
  return json;
}

nlohmann::json ToJson(const DistractorOptions& o) {
  return {{"scalp", o.scalp},
          {"hair", o.hair},
          {"ears", o.ears},
          {"neck", o.neck},
          {"shoulders", o.shoulders},
          {"background", o.background},
          {"background_gap_mm", o.background_gap_mm},
          {"hair_dropout", o.hair_dropout},
          {"hair_noise_scale", o.hair_noise_scale},
          {"tessellation_mm", o.tessellation_mm}};
}

Eigen::Vector3d IrisColor(std::uint64_t pattern_seed) {
  switch (MixSeed(pattern_seed) % 3) {
    case 0: return Eigen::Vector3d(0.30, 0.18, 0.10);  // Brown.
    case 1: return Eigen::Vector3d(0.30, 0.42, 0.58);  // Blue.
    default: return Eigen::Vector3d(0.33, 0.40, 0.25);  // Green.
  }
}

void WritePpm(const std::string& path, const Image& image) {
  CHECK_EQ(image.channels, 3);
  std::string bytes = "P6\n" + std::to_string(image.width) + " " + std::to_string(image.height) + "\n255\n";
  bytes.append(reinterpret_cast<const char*>(image.pixels.data()), image.pixels.size());
  WriteFileAtomically(path, bytes, /*binary=*/true);
}

template <typename T>
void WriteLines(const std::string& path, const std::vector<T>& values) {
  std::ostringstream out;
  for (const T& value : values) out << static_cast<int>(value) << "\n";
  WriteFileAtomically(path, out.str());
}

}  // namespace

FaceScene SynthFaceScene(const FaceModel& model, const FaceIdentity& identity,
                         const ExpressionWeights& expression, FaceColorMode color_mode,
                         const SkinParameters& skin, bool eyeballs,
                         const FaceMeasures* neutral_measures) {
  FaceScene scene;
  scene.face = model.GenerateMesh(identity, expression);
  scene.canonical_from_face = Sim3::Identity();
  scene.measures = neutral_measures != nullptr ? *neutral_measures : MeasureFace(scene.face);
  scene.skin = skin;
  if (color_mode == FaceColorMode::kSkin) {
    scene.color_coordinates = model.surface_coordinates();
    scene.color = [skin](const Eigen::Vector2d& q) { return SkinColor(q, skin); };
    scene.texture = RenderUvTexture(
        [skin](const Eigen::Vector2d& uv) { return SkinColor(FaceModel::SurfaceCoordinatesOfUv(uv), skin); },
        kTextureSize);
  } else {
    scene.color_coordinates = scene.face.uvs;
    scene.color = [](const Eigen::Vector2d& uv) { return CheckerColor(uv); };
    scene.texture = RenderUvTexture(scene.color, kTextureSize);
  }
  if (eyeballs) {
    const FaceModel::Eyeballs eyes = model.GenerateEyeballs(identity);
    const Eigen::Vector3d iris = IrisColor(skin.pattern_seed);
    // Eyeballs need finer facets than the head: their silhouette shows in the eye openings.
    constexpr double kEyeTessellation = 1.0;
    for (const Eigen::Vector3d& centre : {eyes.left, eyes.right}) {
      scene.extras.push_back(MakeEyeball(centre, FaceLayout::kEyeballRadius, Eigen::Vector3d::UnitZ(),
                                         iris, kEyeTessellation));
    }
  }
  scene.landmarks = model.landmarks();
  nlohmann::json identity_json = nlohmann::json::object();
  for (int k = 0; k < NumIdentityParameters(); ++k) {
    identity_json[IdentityParameterNames()[k]] = identity.coefficients[k];
  }
  nlohmann::json expression_json = nlohmann::json::object();
  for (const auto& [name, weight] : expression) expression_json[name] = weight;
  scene.description = {{"source", "face_model"},
                       {"template_vertices", model.num_vertices()},
                       {"identity", identity_json},
                       {"expression", expression_json},
                       {"color", FaceColorModeName(color_mode)},
                       {"eyeballs", eyeballs}};
  return scene;
}

void MeshFrameOptions::Check() const {
  if (unit != "auto" && !IsUnit(unit)) {
    ThrowExpected("MeshFrameOptions.unit", "auto|mm|cm|m", "'" + unit + "'");
  }
  if (frame != "axes" && frame != "normal") {
    ThrowExpected("MeshFrameOptions.frame", "axes|normal", "'" + frame + "'");
  }
}

FaceScene MeshFaceScene(const Mesh& mesh, const MeshFrameOptions& frame, FaceColorMode color_mode,
                        const SkinParameters& skin) {
  frame.Check();
  if (mesh.num_vertices() == 0 || mesh.num_triangles() == 0) {
    ThrowExpected("face mesh", "a mesh with vertices and triangles",
                  std::to_string(mesh.num_vertices()) + " vertices, " +
                      std::to_string(mesh.num_triangles()) + " triangles");
  }
  // All triangles degenerate (collinear or coincident points) leave no surface to scan or frame.
  if (!(FaceAreas(mesh.positions, mesh.triangles).sum() > 0.0)) {
    ThrowExpected("face mesh", "triangles of non-zero total area", "only degenerate triangles");
  }
  FaceScene scene;
  scene.face = mesh;
  scene.skin = skin;
  const Eigen::Vector3d low = mesh.positions.colwise().minCoeff().transpose();
  const Eigen::Vector3d high = mesh.positions.colwise().maxCoeff().transpose();
  std::string unit = frame.unit;
  if (unit == "auto") {
    const double diagonal = (high - low).norm();
    unit = diagonal >= 90.0 ? "mm" : (diagonal >= 2.8 ? "cm" : "m");
  }
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  if (frame.frame == "normal") {
    const Points normals = FaceNormals(mesh.positions, mesh.triangles);
    const Eigen::VectorXd areas = FaceAreas(mesh.positions, mesh.triangles);
    Eigen::Vector3d forward = (normals.transpose() * areas).normalized();
    Eigen::Vector3d up = Eigen::Vector3d::UnitY() - forward.y() * forward;
    if (!forward.allFinite() || up.norm() < 1e-3) {
      ThrowExpected("face mesh", "a face whose mean normal is not vertical (estimating its frame)",
                    "mean normal " + std::to_string(forward.y()) + " along y");
    }
    up.normalize();
    rotation.row(0) = up.cross(forward).transpose();
    rotation.row(1) = up.transpose();
    rotation.row(2) = forward.transpose();
  }
  scene.canonical_from_face.scale = MillimetresPerUnit(unit);
  scene.canonical_from_face.rotation = rotation;
  scene.canonical_from_face.translation =
      -scene.canonical_from_face.scale * (rotation * (0.5 * (low + high)));
  const Points canonical = scene.canonical_from_face.Apply(mesh.positions);
  Mesh canonical_mesh;
  canonical_mesh.positions = canonical;
  canonical_mesh.triangles = mesh.triangles;
  scene.measures = MeasureFace(canonical_mesh);
  if (!(scene.measures.width > 0.0)) {
    ThrowExpected("face mesh", "a face with a non-zero width across its frame's x axis",
                  "width " + std::to_string(scene.measures.width));
  }
  const int n = mesh.num_vertices();
  if (color_mode == FaceColorMode::kSkin) {
    Eigen::Index tip;
    canonical.col(2).maxCoeff(&tip);
    const double to_template = kSkinFaceWidth / scene.measures.width;
    scene.color_coordinates.resize(n, 2);
    for (int i = 0; i < n; ++i) {
      scene.color_coordinates(i, 0) = (canonical(i, 0) - canonical(tip, 0)) * to_template;
      scene.color_coordinates(i, 1) = (canonical(i, 1) - canonical(tip, 1)) * to_template + kSkinNoseTipY;
    }
    scene.color = [skin](const Eigen::Vector2d& q) { return SkinColor(q, skin); };
  } else {
    if (mesh.has_uvs() && !mesh.has_per_corner_uvs()) {
      scene.color_coordinates = mesh.uvs;
      scene.texture = RenderUvTexture([](const Eigen::Vector2d& uv) { return CheckerColor(uv); },
                                      kTextureSize);
    } else {
      // Planar layout: the face's width maps to [0, 1].
      scene.color_coordinates.resize(n, 2);
      for (int i = 0; i < n; ++i) {
        scene.color_coordinates(i, 0) = (canonical(i, 0) - scene.measures.center_x) / scene.measures.width + 0.5;
        scene.color_coordinates(i, 1) = canonical(i, 1) / scene.measures.width + 0.5;
      }
    }
    scene.color = [](const Eigen::Vector2d& uv) { return CheckerColor(uv); };
  }
  scene.description = {{"source", "mesh"},
                       {"vertices", n},
                       {"triangles", mesh.num_triangles()},
                       {"mesh_unit", unit},
                       {"mesh_frame", frame.frame},
                       {"color", FaceColorModeName(color_mode)}};
  return scene;
}

void CaseOptions::Check() const {
  scanner.Check();
  distractors.Check();
  if (!(max_rotation_deg >= 0.0 && max_rotation_deg <= 180.0)) {
    ThrowExpected("CaseOptions.max_rotation_deg", "an angle in [0, 180] degrees",
                  std::to_string(max_rotation_deg));
  }
  for (const auto& [name, value] : {std::pair<const char*, double>{"max_yaw_deg", max_yaw_deg},
                                    {"max_pitch_deg", max_pitch_deg},
                                    {"max_roll_deg", max_roll_deg}}) {
    if (!(value >= 0.0 && value <= 90.0)) {
      ThrowExpected(std::string("CaseOptions.") + name, "an angle in [0, 90] degrees",
                    std::to_string(value));
    }
  }
  for (int k = 0; k < 3; ++k) {
    if (!(std::abs(head_turn_deg[k]) <= 90.0)) {
      ThrowExpected("CaseOptions.head_turn_deg", "angles in [-90, 90] degrees",
                    std::to_string(head_turn_deg[k]));
    }
  }
  if (!(max_translation_mm >= 0.0 && max_translation_mm <= 10000.0)) {
    ThrowExpected("CaseOptions.max_translation_mm", "a distance in [0, 10000] mm",
                  std::to_string(max_translation_mm));
  }
  if (!IsUnit(unit)) ThrowExpected("CaseOptions.unit", "mm|cm|m", "'" + unit + "'");
  if (!(scale_ratio >= 1e-3 && scale_ratio <= 1e3)) {
    ThrowExpected("CaseOptions.scale_ratio", "a factor in [0.001, 1000]", std::to_string(scale_ratio));
  }
}

double CaseOptions::ScanUnitsPerMm() const { return scale_ratio / MillimetresPerUnit(unit); }

namespace {

// Yaw about +y, then pitch about +x, then roll about +z (degrees), as one rotation.
Eigen::Matrix3d YawPitchRoll(const Eigen::Vector3d& degrees) {
  const Eigen::Vector3d rad = degrees * M_PI / 180.0;
  return (Eigen::AngleAxisd(rad(0), Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(rad(1), Eigen::Vector3d::UnitX()) *
          Eigen::AngleAxisd(rad(2), Eigen::Vector3d::UnitZ()))
      .toRotationMatrix();
}

}  // namespace

ScanCase MakeScanCase(const FaceScene& scene, const CaseOptions& options, std::uint64_t seed, int frame) {
  options.Check();
  CHECK_GE(frame, 0);
  const Mesh& face = scene.face;
  CHECK_EQ(scene.color_coordinates.rows(), face.num_vertices());
  const Points canonical = scene.canonical_from_face.Apply(face.positions);
  const Eigen::Vector3d& centre = scene.measures.center;

  // Pose: the head turned about its centre, the front of the face distance_mm from the camera.
  Random pose_random(seed, kPoseStream);
  const double angle_deg = pose_random.Uniform(0.0, options.max_rotation_deg);
  const Eigen::Vector3d axis = pose_random.UnitVector();
  Eigen::Vector3d jitter;
  for (int k = 0; k < 3; ++k) {
    jitter[k] = pose_random.Uniform(-options.max_translation_mm, options.max_translation_mm);
  }
  // Drawn after the others, so cases without a yaw/pitch/roll turn keep their poses.
  Eigen::Vector3d yaw_pitch_roll_deg = Eigen::Vector3d::Zero();
  const bool turned = options.max_yaw_deg > 0.0 || options.max_pitch_deg > 0.0 || options.max_roll_deg > 0.0;
  if (turned) {
    yaw_pitch_roll_deg << pose_random.Uniform(-options.max_yaw_deg, options.max_yaw_deg),
        pose_random.Uniform(-options.max_pitch_deg, options.max_pitch_deg),
        pose_random.Uniform(-options.max_roll_deg, options.max_roll_deg);
  }
  const Eigen::Vector3d ypr_rad = yaw_pitch_roll_deg * M_PI / 180.0;
  Sim3 camera_from_canonical;
  camera_from_canonical.rotation =
      Eigen::AngleAxisd(angle_deg * M_PI / 180.0, axis).toRotationMatrix() *
      Eigen::AngleAxisd(ypr_rad(0), Eigen::Vector3d::UnitY()).toRotationMatrix() *
      Eigen::AngleAxisd(ypr_rad(1), Eigen::Vector3d::UnitX()).toRotationMatrix() *
      Eigen::AngleAxisd(ypr_rad(2), Eigen::Vector3d::UnitZ()).toRotationMatrix() *
      YawPitchRoll(options.head_turn_deg);
  const Eigen::Vector3d target =
      jitter - Eigen::Vector3d(0, 0, options.scanner.distance_mm + (scene.measures.front_z - centre.z()));
  camera_from_canonical.translation = target - camera_from_canonical.rotation * centre;

  // The scene in the camera frame.
  std::vector<SceneSurface> surfaces;
  SceneSurface face_surface;
  face_surface.label = kLabelFace;
  face_surface.mesh.positions = camera_from_canonical.Apply(canonical);
  face_surface.mesh.triangles = face.triangles;
  face_surface.color_coordinates = scene.color_coordinates;
  face_surface.color = scene.color;
  face_surface.receives_holes = true;
  surfaces.push_back(face_surface);
  Random distractor_random(seed, kDistractorStream);
  std::vector<SceneSurface> head =
      MakeHeadDistractors(scene.measures, options.distractors, scene.skin, &distractor_random);
  head.insert(head.end(), scene.extras.begin(), scene.extras.end());
  for (SceneSurface& surface : head) {
    surface.mesh.positions = camera_from_canonical.Apply(surface.mesh.positions);
    surfaces.push_back(std::move(surface));
  }
  const RangeCamera camera = options.scanner.Camera();
  if (options.distractors.background) {
    surfaces.push_back(
        MakeBackgroundWall(camera, options.scanner.distance_mm + options.distractors.background_gap_mm));
  }

  Random noise_random(seed, kNoiseStreamBase + static_cast<std::uint64_t>(frame));
  const RangeScan range_scan = ScanScene(surfaces, options.scanner, &noise_random);
  std::vector<int> label_pixels(kLabelEye + 1, 0);
  for (int pixel = 0; pixel < range_scan.image.num_pixels(); ++pixel) {
    if (range_scan.image.valid[pixel] && range_scan.labels[pixel] >= 0) ++label_pixels[range_scan.labels[pixel]];
  }
  if (label_pixels[kLabelFace] == 0) {
    ThrowExpected("scanner view", "the face in the camera's view",
                  "no face pixel (check distance_mm, pixel_size_mm, max_translation_mm)");
  }

  ScanCase result;
  result.unit = options.unit;
  const double units_per_mm = options.ScanUnitsPerMm();
  Sim3 scan_from_camera;
  scan_from_camera.scale = units_per_mm;
  result.scan_from_template = scan_from_camera * camera_from_canonical * scene.canonical_from_face;
  result.range_image = range_scan.image;
  result.range_image.xyz *= units_per_mm;
  result.photo = range_scan.photo;
  result.scan = RangeImageToMesh(result.range_image);
  const int num_scan = result.scan.num_vertices();
  result.scan.colors.resize(num_scan, 3);
  result.scan.uvs.resize(num_scan, 2);
  result.scan_labels.resize(num_scan);
  for (int v = 0; v < num_scan; ++v) {
    const int r = result.scan.pixels(v, 0), c = result.scan.pixels(v, 1);
    const std::uint8_t* rgb = result.photo.at(c, r);
    result.scan.colors.row(v) << rgb[0] / 255.0, rgb[1] / 255.0, rgb[2] / 255.0;
    result.scan.uvs.row(v) << (c + 0.5) / camera.cols, 1.0 - (r + 0.5) / camera.rows;
    const int pixel = r * camera.cols + c;
    result.scan_labels[v] = range_scan.spikes[pixel] ? kLabelSpike : range_scan.labels[pixel];
  }

  // Ground truth.
  const int n = face.num_vertices();
  result.ground_truth.positions = result.scan_from_template.Apply(face.positions);
  result.ground_truth.triangles = face.triangles;
  if (face.has_uvs() && !face.has_per_corner_uvs()) result.ground_truth.uvs = face.uvs;
  result.ground_truth.colors.resize(n, 3);
  for (int i = 0; i < n; ++i) {
    result.ground_truth.colors.row(i) =
        scene.color(scene.color_coordinates.row(i).transpose()).cwiseMax(0.0).cwiseMin(1.0).transpose();
  }
  if (result.ground_truth.has_uvs()) result.ground_truth_texture = scene.texture;
  result.ground_truth_visible.assign(n, 0);
  const double depth_tolerance = kVisibleDepthSlack + kVisibleDepthPixels * options.scanner.pixel_size_mm;
  int visible = 0;
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector3d p = face_surface.mesh.positions.row(i).transpose();
    if (p.z() >= 0.0) continue;
    const Eigen::Vector2d pixel = camera.Project(p);
    const int c = static_cast<int>(std::floor(pixel.x())), r = static_cast<int>(std::floor(pixel.y()));
    if (r < 0 || c < 0 || r >= camera.rows || c >= camera.cols) continue;
    const int index = r * camera.cols + c;
    if (!range_scan.image.valid[index] || range_scan.labels[index] != kLabelFace) continue;
    if (range_scan.spikes[index]) continue;
    if (std::abs(range_scan.exact_depth[index] - p.norm()) > depth_tolerance) continue;
    result.ground_truth_visible[i] = 1;
    ++visible;
  }
  result.landmarks = scene.landmarks;
  result.landmark_positions.resize(static_cast<Eigen::Index>(scene.landmarks.size()), 3);
  for (size_t k = 0; k < scene.landmarks.size(); ++k) {
    result.landmark_positions.row(k) = result.ground_truth.positions.row(scene.landmarks[k].vertex);
  }

  nlohmann::json labels = nlohmann::json::object();
  for (int label = 0; label <= kLabelEye; ++label) labels[SceneLabelName(label)] = label_pixels[label];
  result.parameters = {
      {"seed", seed},
      {"frame", frame},
      {"face", scene.description},
      {"scanner", ToJson(options.scanner)},
      {"distractors", ToJson(options.distractors)},
      {"pose",
       {{"max_rotation_deg", options.max_rotation_deg},
        {"rotation_deg", angle_deg},
        {"rotation_axis", ToJson(axis)},
        {"max_translation_mm", options.max_translation_mm},
        {"offset_mm", ToJson(jitter)}}},
      {"unit", options.unit},
      {"scale_ratio", options.scale_ratio},
      {"counts",
       {{"scan_vertices", num_scan},
        {"scan_triangles", result.scan.num_triangles()},
        {"hit_pixels", range_scan.hit_pixels},
        {"valid_pixels_by_label", labels},
        {"grazing_dropped", range_scan.grazing_dropped},
        {"material_dropped", range_scan.material_dropped},
        {"hole_dropped", range_scan.hole_dropped},
        {"template_vertices", n},
        {"template_vertices_visible", visible}}}};
  if (options.scanner.spike_fraction > 0.0) {
    result.parameters["counts"]["spike_pixels"] = range_scan.spike_pixels;
  }
  if (turned) {
    result.parameters["pose"]["max_yaw_pitch_roll_deg"] = {options.max_yaw_deg, options.max_pitch_deg,
                                                           options.max_roll_deg};
    result.parameters["pose"]["yaw_pitch_roll_deg"] = ToJson(yaw_pitch_roll_deg);
  }
  return result;
}

void SynthFaceOptions::Check() const { CheckExpressionWeights(expression, "SynthFaceOptions.expression"); }

FaceIdentity SynthIdentity(const SynthFaceOptions& face, std::uint64_t seed) {
  return face.mean_identity ? FaceIdentity::Mean() : RandomIdentity(seed);
}

SkinParameters SynthSkin(std::uint64_t seed) {
  Random random(seed, kSkinStream);
  return RandomSkin(&random);
}

ScanCase MakeSynthScanCase(const FaceModel& model, const SynthFaceOptions& face,
                           const CaseOptions& options, std::uint64_t seed) {
  face.Check();
  const FaceScene scene = SynthFaceScene(model, SynthIdentity(face, seed), face.expression, face.color,
                                         SynthSkin(seed), face.eyeballs);
  return MakeScanCase(scene, options, seed);
}

void WriteSynthSequence(const std::string& dir, const FaceModel& model,
                        const SynthFaceOptions& face, const ExpressionRamps& ramps, int frames,
                        double fps, double head_motion_deg, const CaseOptions& options,
                        std::uint64_t seed, const std::string& format,
                        const nlohmann::json& command) {
  if (frames < 1 || frames > 100000) {
    ThrowExpected("frames", "a frame count in [1, 100000]", std::to_string(frames));
  }
  if (!(fps > 0.0 && fps <= 10000.0)) ThrowExpected("fps", "a rate in (0, 10000]", std::to_string(fps));
  if (!(head_motion_deg >= 0.0 && head_motion_deg <= 45.0)) {
    ThrowExpected("head_motion_deg", "an angle in [0, 45] degrees",
                  std::to_string(head_motion_deg));
  }
  ExpressionWeights ends;
  for (const auto& [name, keys] : ramps) ends[name] = *std::max_element(keys.begin(), keys.end());
  CheckExpressionWeights(ends, "expression ramps");
  options.Check();
  const FaceIdentity identity = SynthIdentity(face, seed);
  const SkinParameters skin = SynthSkin(seed);
  // The head is placed from the neutral face, so only the face moves between frames.
  const FaceMeasures neutral = MeasureFace(model.GenerateMesh(identity));
  nlohmann::json frame_list = nlohmann::json::array();
  nlohmann::json ramps_json = nlohmann::json::object();
  for (const auto& [name, keys] : ramps) ramps_json[name] = keys;
  for (int f = 0; f < frames; ++f) {
    const double t = frames == 1 ? 0.0 : static_cast<double>(f) / (frames - 1);
    const ExpressionWeights weights = ExpressionsAlongRamps(ramps, t);
    const FaceScene scene = SynthFaceScene(model, identity, weights, face.color, skin, face.eyeballs, &neutral);
    CaseOptions frame_options = options;
    frame_options.head_turn_deg =
        Eigen::Vector3d(head_motion_deg * std::sin(2 * M_PI * t),
                        0.5 * head_motion_deg * std::sin(4 * M_PI * t), 0.0);
    ScanCase scan_case = MakeScanCase(scene, frame_options, seed, f);
    char name[32];
    std::snprintf(name, sizeof(name), "frame_%05d", f);
    scan_case.parameters["time_s"] = f / fps;
    scan_case.parameters["command"] = command;
    WriteScanCase((std::filesystem::path(dir) / name).string(), scan_case, format);
    frame_list.push_back({{"folder", name}, {"time_s", f / fps}, {"expression", scene.description["expression"]}});
  }
  const nlohmann::json sequence = {{"frames", frames},
                                   {"fps", fps},
                                   {"seed", seed},
                                   {"head_motion_deg", head_motion_deg},
                                   {"format", format},
                                   {"ramps", ramps_json},
                                   {"frame_list", frame_list},
                                   {"command", command}};
  WriteFileAtomically((std::filesystem::path(dir) / "sequence.json").string(), sequence.dump(2) + "\n");
}

const std::vector<std::string>& ScanFormats() {
  static const std::vector<std::string> formats = {"ply", "obj", "abs", "wrl"};
  return formats;
}

void WriteScanCase(const std::string& dir, const ScanCase& scan_case, const std::string& format) {
  const std::vector<std::string>& formats = ScanFormats();
  if (std::find(formats.begin(), formats.end(), format) == formats.end()) {
    ThrowExpected("scan format", "ply|obj|abs|wrl", "'" + format + "'");
  }
  MakeDirectories(dir);
  const std::filesystem::path folder(dir);
  auto path = [&](const std::string& name) { return (folder / name).string(); };
  nlohmann::json files = nlohmann::json::array();
  if (format == "abs") {
    WriteFrgcAbs(path("scan.abs"), scan_case.range_image);
    WritePpm(path("scan.ppm"), scan_case.photo);
    files = {"scan.abs", "scan.ppm"};
  } else {
    WritePng(path("scan_texture.png"), scan_case.photo);
    Mesh scan = scan_case.scan;
    scan.texture_path = path("scan_texture.png");
    WriteMesh(path("scan." + format), scan);
    files = {"scan." + format, "scan_texture.png"};
    if (format == "obj") files.push_back("scan.mtl");
  }
  WriteLines(path("scan_labels.txt"), scan_case.scan_labels);
  Mesh truth = scan_case.ground_truth;
  if (!scan_case.ground_truth_texture.empty()) {
    WritePng(path("ground_truth_texture.png"), scan_case.ground_truth_texture);
    truth.texture_path = path("ground_truth_texture.png");
    files.push_back("ground_truth_texture.png");
  }
  WriteMesh(path("ground_truth.ply"), truth);
  nlohmann::json extra = {{"unit", scan_case.unit}, {"transform", "scan_from_template"}};
  if (!scan_case.landmarks.empty()) {
    nlohmann::json landmarks = nlohmann::json::object();
    for (size_t k = 0; k < scan_case.landmarks.size(); ++k) {
      landmarks[scan_case.landmarks[k].name] = {
          {"vertex", scan_case.landmarks[k].vertex},
          {"position", ToJson(Eigen::Vector3d(scan_case.landmark_positions.row(k).transpose()))}};
    }
    extra["landmarks"] = landmarks;
  }
  WriteSim3Json(path("ground_truth.json"), scan_case.scan_from_template, extra);
  WriteLines(path("ground_truth_visible.txt"), scan_case.ground_truth_visible);
  files.insert(files.end(), {"scan_labels.txt", "ground_truth.ply", "ground_truth.json",
                             "ground_truth_visible.txt", "case.json"});
  nlohmann::json parameters = scan_case.parameters;
  parameters["format"] = format;
  parameters["files"] = files;
  WriteFileAtomically(path("case.json"), parameters.dump(2) + "\n");
}

}  // namespace facefit
