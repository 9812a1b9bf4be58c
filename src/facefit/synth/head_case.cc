#include "facefit/synth/head_case.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "facefit/io/file_bytes.h"
#include "facefit/io/read_mesh.h"
#include "facefit/synth/random.h"
#include "facefit/util/atomic_file.h"
#include "facefit/util/errors.h"

namespace facefit {
namespace {

// Random streams of a head case's seed (random.h), apart from the scanner's own.
constexpr std::uint64_t kPersonStream = 21;
constexpr std::uint64_t kUnitStream = 22;

// A float32 little-endian file of whole [#V][3] blocks, one Points each.
std::vector<Points> ReadOffsetBlocks(const std::string& path, int num_vertices) {
  const std::string bytes = ReadFileBytes(path);
  const std::size_t block = static_cast<std::size_t>(num_vertices) * 3 * sizeof(float);
  if (bytes.empty() || bytes.size() % block != 0) {
    ThrowExpected(path, "float32 offsets in whole blocks of " + std::to_string(num_vertices) +
                            " x 3 (" + std::to_string(block) + " bytes)",
                  std::to_string(bytes.size()) + " bytes");
  }
  std::vector<Points> blocks(bytes.size() / block, Points(num_vertices, 3));
  std::vector<float> values(static_cast<std::size_t>(num_vertices) * 3);
  for (std::size_t b = 0; b < blocks.size(); ++b) {
    std::memcpy(values.data(), bytes.data() + b * block, block);
    for (int i = 0; i < num_vertices; ++i) {
      for (int c = 0; c < 3; ++c) blocks[b](i, c) = values[3 * i + c];
    }
  }
  return blocks;
}

}  // namespace

HeadModel ReadHeadModel(const std::string& dir) {
  namespace fs = std::filesystem;
  HeadModel model;
  model.neutral = ReadMesh((fs::path(dir) / "head_neutral.obj").string());
  const int n = model.neutral.num_vertices();
  std::vector<std::string> mode_files;
  if (fs::is_directory(dir)) {
    for (const auto& entry : fs::directory_iterator(dir)) {
      const std::string name = entry.path().filename().string();
      if (name.rfind("identity_modes_", 0) == 0 && entry.path().extension() == ".f32") {
        mode_files.push_back(entry.path().string());
      }
    }
  }
  if (mode_files.empty()) ThrowExpected(dir, "a file identity_modes_*.f32", "none");
  std::sort(mode_files.begin(), mode_files.end());
  model.identity_modes = ReadOffsetBlocks(mode_files.front(), n);
  model.expressions = ReadOffsetBlocks((fs::path(dir) / "expression_deltas.f32").string(), n);
  const std::string names_path = (fs::path(dir) / "expression_names.txt").string();
  std::istringstream names(ReadFileBytes(names_path));
  for (std::string name; std::getline(names, name);) {
    if (!name.empty()) model.expression_names.push_back(name);
  }
  if (model.expression_names.size() != model.expressions.size()) {
    ThrowExpected(names_path, std::to_string(model.expressions.size()) + " names (one per expression)",
                  std::to_string(model.expression_names.size()));
  }
  return model;
}

void HeadCaseOptions::Check() const {
  const std::string where = "HeadCaseOptions.";
  if (model_unit != "mm" && model_unit != "cm" && model_unit != "m") {
    ThrowExpected(where + "model_unit", "mm|cm|m", "'" + model_unit + "'");
  }
  if (!(identity_sigma >= 0.0 && identity_sigma <= 10.0)) {
    ThrowExpected(where + "identity_sigma", "a value in [0, 10]", std::to_string(identity_sigma));
  }
  if (!(max_anisotropy >= 0.0 && max_anisotropy < 0.5)) {
    ThrowExpected(where + "max_anisotropy", "a value in [0, 0.5)", std::to_string(max_anisotropy));
  }
  if (!(expression_probability >= 0.0 && expression_probability <= 1.0)) {
    ThrowExpected(where + "expression_probability", "a value in [0, 1]",
                  std::to_string(expression_probability));
  }
  if (max_expressions < 1) {
    ThrowExpected(where + "max_expressions", ">= 1", std::to_string(max_expressions));
  }
  if (!(min_expression_weight >= 0.0 && min_expression_weight <= 1.0)) {
    ThrowExpected(where + "min_expression_weight", "a value in [0, 1]",
                  std::to_string(min_expression_weight));
  }
  for (const double angle : {max_yaw_deg, max_pitch_deg, max_roll_deg}) {
    if (!(angle >= 0.0 && angle <= 90.0)) {
      ThrowExpected(where + "max_yaw_deg/max_pitch_deg/max_roll_deg", "angles in [0, 90]",
                    std::to_string(angle));
    }
  }
  if (!(pixel_size_mm > 0.0 && pixel_size_mm <= 100.0)) {
    ThrowExpected(where + "pixel_size_mm", "a size in (0, 100] mm", std::to_string(pixel_size_mm));
  }
}

namespace {

void CheckTemplateIsPrefix(const HeadModel& model, const Mesh& template_mesh) {
  if (template_mesh.num_vertices() > model.neutral.num_vertices()) {
    ThrowExpected("template",
                  "at most the head's " + std::to_string(model.neutral.num_vertices()) +
                      " vertices (a prefix of the head)",
                  std::to_string(template_mesh.num_vertices()));
  }
}

// The neutral plus the identity modes, each at N(0, sigma) from `person`.
Points DrawIdentity(const HeadModel& model, double sigma, Random* person) {
  Points head = model.neutral.positions;
  for (const Points& mode : model.identity_modes) head += (sigma * person->Normal()) * mode;
  return head;
}

Eigen::Vector3d DrawAxisScale(double max_anisotropy, Random* person) {
  Eigen::Vector3d axis_scale;
  for (int c = 0; c < 3; ++c)
    axis_scale(c) = person->Uniform(1.0 - max_anisotropy, 1.0 + max_anisotropy);
  return axis_scale;
}

// The scanner's options for a head: it has its own scalp, ears and neck, so hair and shoulders
// would float off it; no random turn about an arbitrary axis.
CaseOptions HeadScanOptions(double pixel_size_mm) {
  CaseOptions options;
  options.scanner.pixel_size_mm = pixel_size_mm;
  options.distractors.scalp = false;
  options.distractors.hair = false;
  options.distractors.ears = false;
  options.distractors.neck = false;
  options.distractors.shoulders = false;
  options.max_rotation_deg = 0.0;
  return options;
}

// The scene of `head` (the model's topology and units), skin from the seed.
FaceScene HeadScene(const Mesh& head, const std::string& model_unit, std::uint64_t seed) {
  MeshFrameOptions mesh_frame;
  mesh_frame.unit = model_unit;
  mesh_frame.frame = "axes";
  return MeshFaceScene(head, mesh_frame, FaceColorMode::kSkin, SynthSkin(seed));
}

// `scene` scanned; the truth cut to the template's vertices.
ScanCase ScanHead(const FaceScene& scene, const Mesh& template_mesh, const CaseOptions& options,
                  std::uint64_t seed, int frame) {
  ScanCase scan_case = MakeScanCase(scene, options, seed, frame);
  const int n = template_mesh.num_vertices();
  Mesh& truth = scan_case.ground_truth;
  truth.positions.conservativeResize(n, 3);
  truth.colors.conservativeResize(n, 3);
  if (truth.has_uvs()) truth.uvs.conservativeResize(n, 2);
  truth.triangles = template_mesh.triangles;
  scan_case.ground_truth_visible.resize(n);
  return scan_case;
}

}  // namespace

HeadCase MakeHeadCase(const HeadModel& model, const Mesh& template_mesh, std::uint64_t seed,
                      const HeadCaseOptions& options) {
  options.Check();
  CheckTemplateIsPrefix(model, template_mesh);
  Random person(seed, kPersonStream);
  Mesh head = model.neutral;
  head.positions = DrawIdentity(model, options.identity_sigma, &person);
  std::ostringstream description;
  description << model.identity_modes.size() << " modes at N(0, " << options.identity_sigma << ")";
  if (!model.expressions.empty() && person.Uniform() < options.expression_probability) {
    const int count = 1 + person.UniformInt(options.max_expressions);
    description << ", wearing";
    for (int k = 0; k < count; ++k) {
      const int e = person.UniformInt(static_cast<int>(model.expressions.size()));
      const double weight = person.Uniform(options.min_expression_weight, 1.0);
      head.positions += weight * model.expressions[e];
      description << " " << model.expression_names[e] << ":" << weight;
    }
  }
  const Eigen::Vector3d axis_scale = DrawAxisScale(options.max_anisotropy, &person);
  head.positions = head.positions * axis_scale.asDiagonal();
  description << ", axis scales " << axis_scale.x() << " " << axis_scale.y() << " " << axis_scale.z();

  CaseOptions case_options = HeadScanOptions(options.pixel_size_mm);
  case_options.max_yaw_deg = options.max_yaw_deg;
  case_options.max_pitch_deg = options.max_pitch_deg;
  case_options.max_roll_deg = options.max_roll_deg;
  Random unit_random(seed, kUnitStream);
  const char* units[] = {"mm", "cm", "m"};
  case_options.unit = units[unit_random.UniformInt(3)];

  HeadCase result;
  result.head = head.positions;
  result.axis_scale = axis_scale;
  result.scan_case =
      ScanHead(HeadScene(head, options.model_unit, seed), template_mesh, case_options, seed, 0);
  const auto& turn = result.scan_case.parameters["pose"]["yaw_pitch_roll_deg"];
  description << ", yaw/pitch/roll " << turn[0].get<double>() << " " << turn[1].get<double>() << " "
              << turn[2].get<double>() << " deg, " << case_options.unit;
  result.description = description.str();
  result.scan_case.parameters["face"]["head"] = result.description;
  return result;
}

void WriteHeadSequence(const std::string& dir, const HeadModel& model, const Mesh& template_mesh,
                       const ExpressionRamps& ramps, int frames, double fps, double head_motion_deg,
                       std::uint64_t seed, const HeadCaseOptions& options) {
  options.Check();
  CheckTemplateIsPrefix(model, template_mesh);
  if (frames < 2 || frames > 100000)
    ThrowExpected("frames", "a frame count in [2, 100000]", std::to_string(frames));
  if (!(fps > 0.0 && fps <= 10000.0))
    ThrowExpected("fps", "a rate in (0, 10000]", std::to_string(fps));
  if (!(head_motion_deg >= 0.0 && head_motion_deg <= 45.0)) {
    ThrowExpected("head_motion_deg", "an angle in [0, 45] degrees",
                  std::to_string(head_motion_deg));
  }
  ExpressionWeights ends;
  for (const auto& [name, keys] : ramps) ends[name] = *std::max_element(keys.begin(), keys.end());
  CheckExpressionWeights(ends, "expression ramps", &model.expression_names);
  Random person(seed, kPersonStream);
  const Points identity = DrawIdentity(model, options.identity_sigma, &person);
  const Eigen::Vector3d axis_scale = DrawAxisScale(options.max_anisotropy, &person);
  // The head is placed (and its skin laid out) from the person at rest, so only the face moves
  // between frames.
  Mesh rest = model.neutral;
  rest.positions = identity * axis_scale.asDiagonal();
  const FaceScene rest_scene = HeadScene(rest, options.model_unit, seed);
  nlohmann::json frame_list = nlohmann::json::array();
  for (int f = 0; f < frames; ++f) {
    const double t = static_cast<double>(f) / (frames - 1);
    Mesh head = model.neutral;
    head.positions = identity;
    const ExpressionWeights weights = ExpressionsAlongRamps(ramps, t);
    for (const auto& [name, w] : weights) {
      const auto e = std::find(model.expression_names.begin(), model.expression_names.end(), name);
      head.positions += w * model.expressions[e - model.expression_names.begin()];
    }
    head.positions = head.positions * axis_scale.asDiagonal();
    CaseOptions case_options = HeadScanOptions(options.pixel_size_mm);
    case_options.max_yaw_deg = case_options.max_pitch_deg = case_options.max_roll_deg = 0.0;
    case_options.head_turn_deg =
        Eigen::Vector3d(head_motion_deg * std::sin(2 * M_PI * t),
                        0.5 * head_motion_deg * std::sin(4 * M_PI * t), 0.0);
    case_options.unit = "mm";
    FaceScene scene = rest_scene;
    scene.face.positions = head.positions;
    ScanCase scan_case = ScanHead(scene, template_mesh, case_options, seed, f);
    char name[32];
    std::snprintf(name, sizeof(name), "frame_%05d", f);
    scan_case.parameters["time_s"] = f / fps;
    scan_case.parameters["face"]["expression"] = nlohmann::json(weights);
    WriteScanCase((std::filesystem::path(dir) / name).string(), scan_case, "ply");
    frame_list.push_back(
        {{"folder", name}, {"time_s", f / fps}, {"expression", nlohmann::json(weights)}});
  }
  nlohmann::json ramps_json = nlohmann::json::object();
  for (const auto& [name, keys] : ramps) ramps_json[name] = keys;
  const nlohmann::json sequence = {{"frames", frames},
                                   {"fps", fps},
                                   {"seed", seed},
                                   {"head_motion_deg", head_motion_deg},
                                   {"ramps", ramps_json},
                                   {"axis_scale", {axis_scale.x(), axis_scale.y(), axis_scale.z()}},
                                   {"frame_list", frame_list}};
  WriteFileAtomically((std::filesystem::path(dir) / "sequence.json").string(),
                      sequence.dump(2) + "\n");
}

}  // namespace facefit
