#include "facefit/synth/head_case.h"

#include <algorithm>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "facefit/io/file_bytes.h"
#include "facefit/io/read_mesh.h"
#include "facefit/synth/random.h"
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
}

HeadCase MakeHeadCase(const HeadModel& model, const Mesh& template_mesh, std::uint64_t seed,
                      const HeadCaseOptions& options) {
  options.Check();
  const int template_vertices = template_mesh.num_vertices();
  if (template_vertices > model.neutral.num_vertices()) {
    ThrowExpected("template", "at most the head's " + std::to_string(model.neutral.num_vertices()) +
                                  " vertices (a prefix of the head)",
                  std::to_string(template_vertices));
  }
  Random person(seed, kPersonStream);
  Mesh head = model.neutral;
  for (const Points& mode : model.identity_modes) {
    head.positions += (options.identity_sigma * person.Normal()) * mode;
  }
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
  Eigen::Vector3d axis_scale;
  for (int c = 0; c < 3; ++c) {
    axis_scale(c) = person.Uniform(1.0 - options.max_anisotropy, 1.0 + options.max_anisotropy);
  }
  head.positions = head.positions * axis_scale.asDiagonal();
  description << ", axis scales " << axis_scale.x() << " " << axis_scale.y() << " " << axis_scale.z();

  MeshFrameOptions frame;
  frame.unit = options.model_unit;
  frame.frame = "axes";
  const FaceScene scene = MeshFaceScene(head, frame, FaceColorMode::kSkin, SynthSkin(seed));
  CaseOptions case_options;
  // The head has its own scalp, ears and neck; hair and shoulders would float off it.
  case_options.distractors.scalp = false;
  case_options.distractors.hair = false;
  case_options.distractors.ears = false;
  case_options.distractors.neck = false;
  case_options.distractors.shoulders = false;
  case_options.max_rotation_deg = 0.0;
  case_options.max_yaw_deg = options.max_yaw_deg;
  case_options.max_pitch_deg = options.max_pitch_deg;
  case_options.max_roll_deg = options.max_roll_deg;
  Random unit_random(seed, kUnitStream);
  const char* units[] = {"mm", "cm", "m"};
  case_options.unit = units[unit_random.UniformInt(3)];

  HeadCase result;
  result.head = head.positions;
  result.axis_scale = axis_scale;
  result.scan_case = MakeScanCase(scene, case_options, seed);
  Mesh& truth = result.scan_case.ground_truth;
  truth.positions.conservativeResize(template_vertices, 3);
  truth.colors.conservativeResize(template_vertices, 3);
  if (truth.has_uvs()) truth.uvs.conservativeResize(template_vertices, 2);
  truth.triangles = template_mesh.triangles;
  result.scan_case.ground_truth_visible.resize(template_vertices);
  const auto& turn = result.scan_case.parameters["pose"]["yaw_pitch_roll_deg"];
  description << ", yaw/pitch/roll " << turn[0].get<double>() << " " << turn[1].get<double>() << " "
              << turn[2].get<double>() << " deg, " << case_options.unit;
  result.description = description.str();
  result.scan_case.parameters["face"]["head"] = result.description;
  return result;
}

}  // namespace facefit
