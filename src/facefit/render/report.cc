#include "facefit/render/report.h"

#include <glog/logging.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <deque>
#include <filesystem>
#include <fstream>
#include <memory>
#include <optional>
#include <sstream>

#include "facefit/correspond/pairs.h"
#include "facefit/geometry/closest_point.h"
#include "facefit/io/gltf.h"
#include "facefit/io/image.h"
#include "facefit/io/landmarks.h"
#include "facefit/io/read_mesh.h"
#include "facefit/io/transform_json.h"
#include "facefit/render/canvas.h"
#include "facefit/render/plot.h"
#include "facefit/util/atomic_file.h"
#include "facefit/util/errors.h"

namespace facefit {
namespace fs = std::filesystem;

nlohmann::json FigureToJson(const Figure& figure) {
  return {{"section", figure.section},
          {"title", figure.title},
          {"images", figure.images},
          {"caption", figure.caption}};
}

Figure FigureFromJson(const nlohmann::json& json, const std::string& where) {
  if (!json.is_object()) ThrowExpected(where, "a figure object", json.type_name());
  Figure figure;
  auto text = [&](const char* key, bool required) -> std::string {
    if (!json.contains(key)) {
      if (required) ThrowExpected(where + ": " + key, "a string", "nothing");
      return "";
    }
    if (!json[key].is_string()) ThrowExpected(where + ": " + key, "a string", json[key].type_name());
    return json[key].get<std::string>();
  };
  figure.section = text("section", false);
  figure.title = text("title", true);
  figure.caption = text("caption", false);
  if (!json.contains("images") || !json["images"].is_array()) {
    ThrowExpected(where + ": images", "an array of paths", json.contains("images") ? json["images"].type_name() : "nothing");
  }
  for (const auto& image : json["images"]) {
    if (!image.is_string()) ThrowExpected(where + ": images", "strings", image.type_name());
    figure.images.push_back(image.get<std::string>());
  }
  return figure;
}

namespace {

nlohmann::json ReadJsonFile(const std::string& path) {
  std::ifstream in(path);
  if (!in) ThrowExpected(path, "a readable JSON file", "a file that cannot be opened");
  try {
    return nlohmann::json::parse(in);
  } catch (const nlohmann::json::exception& error) {
    throw InputError(path + ": malformed JSON (" + std::string(error.what()) + ")");
  }
}

}  // namespace

void AppendFigures(const std::string& run_dir, const std::vector<Figure>& figures) {
  const std::string path = (fs::path(run_dir) / "figures.json").string();
  nlohmann::json json = {{"figures", nlohmann::json::array()}};
  if (fs::exists(path)) {
    json = ReadJsonFile(path);
    if (!json.is_object() || !json.contains("figures") || !json["figures"].is_array()) {
      ThrowExpected(path, "{\"figures\": [...]}", "another layout");
    }
  }
  for (const Figure& figure : figures) json["figures"].push_back(FigureToJson(figure));
  MakeDirectories(run_dir);
  WriteFileAtomically(path, json.dump(2) + "\n");
}

void WriteFigures(const std::string& run_dir, const std::vector<Figure>& figures) {
  nlohmann::json json = {{"figures", nlohmann::json::array()}};
  for (const Figure& figure : figures) json["figures"].push_back(FigureToJson(figure));
  MakeDirectories(run_dir);
  WriteFileAtomically((fs::path(run_dir) / "figures.json").string(), json.dump(2) + "\n");
}

void ReportOptions::Check() const {
  pictures.Check();
  if (stage_width < 16 || stage_width > 8192) {
    ThrowExpected("ReportOptions.stage_width", "16..8192", std::to_string(stage_width));
  }
  if (stage_height < 16 || stage_height > 8192) {
    ThrowExpected("ReportOptions.stage_height", "16..8192", std::to_string(stage_height));
  }
  if (max_stage_pictures < 2) {
    ThrowExpected("ReportOptions.max_stage_pictures", ">= 2", std::to_string(max_stage_pictures));
  }
  if (!(distance_max >= 0.0) || !std::isfinite(distance_max)) {
    ThrowExpected("ReportOptions.distance_max", "a finite value >= 0 (0 = automatic)", std::to_string(distance_max));
  }
  if (!(error_max >= 0.0) || !std::isfinite(error_max)) {
    ThrowExpected("ReportOptions.error_max", "a finite value >= 0 (0 = automatic)", std::to_string(error_max));
  }
  if (checker_squares < 2 || checker_squares > 256) {
    ThrowExpected("ReportOptions.checker_squares", "2..256", std::to_string(checker_squares));
  }
  viewer_options.Check();
}

nlohmann::json RunSummaryToJson(const RunSummary& summary) {
  auto errors = [](const ErrorSummary& e) {
    return nlohmann::json{{"count", e.count}, {"mean", e.mean}, {"median", e.median}, {"p95", e.p95}, {"max", e.max}};
  };
  nlohmann::json json;
  json["face_width"] = summary.face_width;
  if (summary.has_alignment_error) {
    const SimilarityError& a = summary.alignment_error;
    json["alignment_error"] = {{"rotation_deg", a.rotation_deg},
                               {"scale_percent", a.scale_percent},
                               {"translation", a.translation},
                               {"translation_percent_of_face_width", a.translation_percent_of_face_width}};
  }
  json["unit"] = summary.unit;
  if (summary.has_vertex_error) json["vertex_error"] = errors(summary.vertex_error);
  if (summary.has_visible_vertex_error) json["visible_vertex_error"] = errors(summary.visible_vertex_error);
  if (summary.has_scan_distance) json["fitted_to_scan"] = errors(summary.fitted_to_scan);
  if (summary.has_landmark_error) {
    json["landmark_error"] = errors(summary.landmark_error);
    json["rigid_landmark_error"] = errors(summary.rigid_landmark_error);
  }
  if (summary.align_seconds >= 0) json["align_seconds"] = summary.align_seconds;
  if (summary.fit_seconds >= 0) json["fit_seconds"] = summary.fit_seconds;
  return json;
}

namespace {

const char* const kKnownSections[] = {"Summary", "Inputs", "Alignment", "Fit", "Accuracy",
                                      "Texture", "Expressions", "Tracking"};

std::string FindMeshFile(const fs::path& dir, const std::string& stem) {
  for (const std::string& extension : MeshExtensions()) {
    const fs::path path = dir / (stem + extension);
    if (fs::is_regular_file(path)) return path.string();
  }
  return "";
}

bool IsMeshFile(const fs::path& path) {
  const std::string name = path.filename().string();
  const std::string extension = MeshExtensionOf(name);
  return !extension.empty() && name.size() > extension.size();
}

// "--name=value" lines of a flags file; other non-empty lines keep an empty value.
std::vector<std::pair<std::string, std::string>> ReadFlags(const std::string& path) {
  std::vector<std::pair<std::string, std::string>> flags;
  std::ifstream in(path);
  if (!in) ThrowExpected(path, "a readable flags file", "a file that cannot be opened");
  std::string line;
  while (std::getline(in, line)) {
    while (!line.empty() && (line.back() == '\r' || line.back() == ' ')) line.pop_back();
    if (line.empty() || line[0] == '#') continue;
    const size_t eq = line.find('=');
    if (line.rfind("--", 0) == 0 && eq != std::string::npos) {
      flags.emplace_back(line.substr(2, eq - 2), line.substr(eq + 1));
    } else {
      flags.emplace_back(line, "");
    }
  }
  return flags;
}

std::optional<Sim3> TransformOf(const nlohmann::json& json, const std::string& where) {
  if (json.contains("scan_from_template")) {
    return Sim3FromJson(json["scan_from_template"], where + ": scan_from_template");
  }
  if (json.contains("rotation")) return Sim3FromJson(json, where);
  return std::nullopt;
}


std::string Number(double value, int digits = 4) {
  if (!std::isfinite(value)) return std::isnan(value) ? "nan" : (value > 0 ? "inf" : "-inf");
  char buffer[64];
  std::snprintf(buffer, sizeof(buffer), "%.*g", digits, value);
  return buffer;
}

std::string Fixed(double value, int decimals) {
  char buffer[64];
  std::snprintf(buffer, sizeof(buffer), "%.*f", decimals, value);
  return buffer;
}

std::string ScalarText(const nlohmann::json& value) {
  if (value.is_boolean()) return value.get<bool>() ? "true" : "false";
  if (value.is_number_integer()) return std::to_string(value.get<long long>());
  if (value.is_number()) return Number(value.get<double>(), 6);
  if (value.is_string()) return value.get<std::string>();
  if (value.is_null()) return "null";
  return value.dump();
}

// Scalars of `json` (nested objects one level deep as "outer.inner"), arrays summarised.
std::vector<std::pair<std::string, std::string>> ScalarRows(const nlohmann::json& json,
                                                            const std::vector<std::string>& skip) {
  std::vector<std::pair<std::string, std::string>> rows;
  if (!json.is_object()) return rows;
  for (auto it = json.begin(); it != json.end(); ++it) {
    if (std::find(skip.begin(), skip.end(), it.key()) != skip.end()) continue;
    const nlohmann::json& value = it.value();
    if (value.is_object()) {
      for (auto inner = value.begin(); inner != value.end(); ++inner) {
        if (!inner.value().is_structured()) rows.emplace_back(it.key() + "." + inner.key(), ScalarText(inner.value()));
      }
    } else if (value.is_array()) {
      std::string text = std::to_string(value.size()) + " values";
      if (!value.empty() && value.front().is_number() && value.back().is_number()) {
        text += ": " + Number(value.front().get<double>()) + " ... " + Number(value.back().get<double>());
      }
      rows.emplace_back(it.key(), text);
    } else {
      rows.emplace_back(it.key(), ScalarText(value));
    }
  }
  return rows;
}

std::string KeyValueTable(const std::vector<std::pair<std::string, std::string>>& rows) {
  std::ostringstream html;
  html << "<table>\n";
  for (const auto& [key, value] : rows) {
    html << "<tr><th>" << HtmlEscape(key) << "</th><td>" << HtmlEscape(value) << "</td></tr>\n";
  }
  html << "</table>\n";
  return html.str();
}

// One row per element of an array of objects, columns in order of first appearance.
std::string ArrayTable(const nlohmann::json& array, const std::string& index_name) {
  std::vector<std::string> columns;
  for (const auto& row : array) {
    if (!row.is_object()) continue;
    for (auto it = row.begin(); it != row.end(); ++it) {
      if (it.value().is_structured()) continue;
      if (std::find(columns.begin(), columns.end(), it.key()) == columns.end()) columns.push_back(it.key());
    }
  }
  std::ostringstream html;
  html << "<table>\n<tr><th>" << HtmlEscape(index_name) << "</th>";
  for (const std::string& c : columns) html << "<th>" << HtmlEscape(c) << "</th>";
  html << "</tr>\n";
  for (size_t i = 0; i < array.size(); ++i) {
    html << "<tr><td>" << i << "</td>";
    for (const std::string& c : columns) {
      html << "<td>" << (array[i].is_object() && array[i].contains(c) ? HtmlEscape(ScalarText(array[i][c])) : "") << "</td>";
    }
    html << "</tr>\n";
  }
  html << "</table>\n";
  return html.str();
}

std::vector<double> NumberArray(const nlohmann::json& json, const std::string& key) {
  std::vector<double> values;
  if (!json.contains(key) || !json[key].is_array()) return values;
  for (const auto& v : json[key]) values.push_back(v.is_number() ? v.get<double>() : std::nan(""));
  return values;
}

double SecondsOf(const nlohmann::json& json) {
  if (json.contains("seconds") && json["seconds"].is_number()) return json["seconds"].get<double>();
  return -1.0;
}

// Indices of at most `count` items out of `n`, first and last always included.
std::vector<int> SpreadIndices(int n, int count) {
  std::vector<int> out;
  if (n <= count) {
    for (int i = 0; i < n; ++i) out.push_back(i);
    return out;
  }
  for (int k = 0; k < count; ++k) {
    const int i = static_cast<int>(std::lround(static_cast<double>(k) * (n - 1) / (count - 1)));
    if (out.empty() || out.back() != i) out.push_back(i);
  }
  return out;
}

// The vertices whose final pair was rejected, from D/pair_status.txt (one PairStatusName per
// template vertex). Throws InputError naming the file and line.
std::vector<int> RejectedVertices(const std::string& path, int num_vertices) {
  std::ifstream in(path);
  std::vector<int> rejected;
  std::string line;
  int vertex = 0;
  for (; std::getline(in, line); ++vertex) {
    PairStatus status;
    if (!ParsePairStatus(line, &status)) {
      ThrowExpected(path + ":" + std::to_string(vertex + 1),
                    "a pair status (accepted, normal_angle, scan_boundary, template_boundary, "
                    "distance, trimmed)",
                    "'" + line + "'");
    }
    if (status != PairStatus::kAccepted && vertex < num_vertices) rejected.push_back(vertex);
  }
  if (vertex != num_vertices) {
    ThrowExpected(path, std::to_string(num_vertices) + " lines (one per template vertex)",
                  std::to_string(vertex));
  }
  return rejected;
}

struct Section {
  std::string name;
  std::vector<std::string> tables;  // HTML fragments, shown before the figures.
  std::vector<Figure> figures;
};

// Collects what a run directory holds and writes pictures into its report folder.
class ReportBuilder {
 public:
  ReportBuilder(const fs::path& run_dir, const ReportOptions& options)
      : run_dir_(run_dir), report_dir_(run_dir / "report"), options_(options) {}

  RunSummary Build();

 private:
  std::string SavePng(const std::string& name, const Image& image) {
    WritePng((report_dir_ / name).string(), image);
    return "report/" + name;
  }
  std::string SaveText(const std::string& name, const std::string& text) {
    WriteFileAtomically((report_dir_ / name).string(), text);
    return "report/" + name;
  }
  Section& SectionNamed(const std::string& name) {
    for (Section& section : sections_) {
      if (section.name == name) return section;
    }
    sections_.push_back({name, {}, {}});
    return sections_.back();
  }
  void AddFigure(Figure figure) { SectionNamed(figure.section).figures.push_back(std::move(figure)); }
  std::unique_ptr<Mesh> LoadOptional(const std::string& path) {
    if (path.empty()) return nullptr;
    files_.push_back(path);
    return std::make_unique<Mesh>(ReadMesh(path));
  }
  // Picture options of the per-stage maps.
  PictureOptions StagePictures() const {
    PictureOptions p = options_.pictures;
    p.width = options_.stage_width;
    p.height = options_.stage_height;
    return p;
  }
  Image ColorBarFor(double hi, const std::string& label, int length) const {
    ColorBarOptions bar;
    bar.label = label;
    bar.length = length;
    bar.mark_clamped_top = true;
    return ColorBar(options_.colormap, 0.0, hi, bar);
  }

  // The existing file a flag of flags.txt names, or "".
  std::string FlagFile(const std::string& name) const {
    for (const auto& [key, value] : flags_) {
      if (key == name && !value.empty() && fs::is_regular_file(value)) return value;
    }
    return "";
  }
  // D/name when it exists, else the file of --flag.
  std::string RunFileOrFlag(const std::string& name, const std::string& flag) const {
    const fs::path path = run_dir_ / name;
    return fs::is_regular_file(path) ? path.string() : FlagFile(flag);
  }
  void AddLandmarks(std::vector<std::pair<std::string, std::string>>* rows);

  void LoadRun();
  void AddInputs();
  void AddAlignment();
  void AddFit();
  void AddAccuracy();
  void AddExtraFigures();
  void AddViewer();
  std::string Html() const;

  fs::path run_dir_, report_dir_;
  const ReportOptions& options_;
  RunSummary summary_;
  std::deque<Section> sections_;  // A deque: references to sections stay valid as more are added.
  std::vector<std::string> files_;  // Run files read, for the "Files" list.
  std::vector<std::pair<std::string, std::string>> flags_;
  nlohmann::json align_, fit_, truth_;
  std::optional<Sim3> estimated_, truth_transform_;
  std::unique_ptr<Mesh> template_, scan_, aligned_, fitted_, ground_truth_;
  std::vector<std::unique_ptr<Mesh>> stages_;
  std::vector<std::string> stage_names_;
  std::unique_ptr<SurfaceIndex> scan_index_;
  // The scan's texture image, read once for the textured pictures and the 3D view (LoadRun);
  // empty when the scan has no UVs or no readable image.
  std::optional<Image> scan_texture_;
  ViewFrame scan_frame_;
  std::string units_ = "scan units";
  // The fitted template's distances to the scan and the top of their colour range (AddFit).
  Eigen::VectorXd fitted_distance_;
  double distance_hi_ = 0.0;
  std::string viewer_note_;  // Why there is no 3D view, when there is none.
};

void ReportBuilder::LoadRun() {
  const fs::path flags_path = run_dir_ / "flags.txt";
  if (fs::is_regular_file(flags_path)) {
    flags_ = ReadFlags(flags_path.string());
    files_.push_back(flags_path.string());
  }
  auto json_file = [&](const char* name) {
    const fs::path path = run_dir_ / name;
    if (!fs::is_regular_file(path)) return nlohmann::json();
    files_.push_back(path.string());
    nlohmann::json json = ReadJsonFile(path.string());
    if (!json.is_object()) ThrowExpected(path.string(), "a JSON object", json.type_name());
    return json;
  };
  align_ = json_file("align.json");
  fit_ = json_file("fit.json");
  truth_ = json_file("truth.json");
  // A synth-scan case folder (synth/synth_case.h) holds the truth as ground_truth.json.
  if (truth_.is_null()) truth_ = json_file("ground_truth.json");
  if (truth_.is_object() && truth_.contains("unit") && truth_["unit"].is_string()) {
    units_ = truth_["unit"].get<std::string>();
  }
  if (!options_.unit.empty()) units_ = options_.unit;
  summary_.unit = units_;
  if (!align_.is_null()) estimated_ = TransformOf(align_, (run_dir_ / "align.json").string());
  // `facefit fit --out_metrics` nests its alignment in the metrics.
  if (!estimated_ && fit_.is_object() && fit_.contains("alignment") && fit_["alignment"].is_object()) {
    estimated_ = TransformOf(fit_["alignment"], (run_dir_ / "fit.json").string() + ": alignment");
  }
  if (!truth_.is_null()) truth_transform_ = TransformOf(truth_, (run_dir_ / "truth.json").string());

  auto flag = [&](const std::string& name) { return FlagFile(name); };
  // `facefit fit --out_metrics` records its inputs' paths.
  auto recorded = [&](const char* key) {
    if (fit_.is_object() && fit_.contains(key) && fit_[key].is_string() &&
        fs::is_regular_file(fit_[key].get<std::string>())) {
      return fit_[key].get<std::string>();
    }
    return std::string();
  };
  std::string template_path = FindMeshFile(run_dir_, "template");
  if (template_path.empty()) template_path = flag("template");
  if (template_path.empty()) template_path = recorded("template");
  std::string scan_path = FindMeshFile(run_dir_, "scan");
  if (scan_path.empty()) scan_path = flag("scan");
  if (scan_path.empty()) scan_path = recorded("scan");
  template_ = LoadOptional(template_path);
  scan_ = LoadOptional(scan_path);
  if (scan_ != nullptr && scan_->has_uvs() && !scan_->texture_path.empty() &&
      fs::is_regular_file(scan_->texture_path)) {
    scan_texture_ = ReadImage(scan_->texture_path);
  }
  aligned_ = LoadOptional(FindMeshFile(run_dir_, "aligned"));
  fitted_ = LoadOptional(FindMeshFile(run_dir_, "fitted"));
  ground_truth_ = LoadOptional(FindMeshFile(run_dir_, "ground_truth"));
  // The aligned and fitted meshes are the template moved and deformed: its vertices, its order.
  auto check_template_vertices = [&](const auto& mesh, const char* name) {
    if (template_ != nullptr && mesh != nullptr && mesh->num_vertices() != template_->num_vertices()) {
      ThrowExpected((run_dir_ / name).string(),
                    std::to_string(template_->num_vertices()) + " vertices (the template's)",
                    std::to_string(mesh->num_vertices()));
    }
  };
  check_template_vertices(aligned_, "aligned");
  check_template_vertices(fitted_, "fitted");
  const fs::path stage_dir = run_dir_ / "stages";
  if (fs::is_directory(stage_dir)) {
    std::vector<fs::path> paths;
    for (const auto& entry : fs::directory_iterator(stage_dir)) {
      if (entry.is_regular_file() && IsMeshFile(entry.path())) paths.push_back(entry.path());
    }
    std::sort(paths.begin(), paths.end());
    for (const fs::path& path : paths) {
      stages_.push_back(LoadOptional(path.string()));
      stage_names_.push_back(path.stem().string());
    }
  }
  if (scan_ != nullptr && scan_->num_triangles() > 0) scan_index_ = std::make_unique<SurfaceIndex>(*scan_);

  // The scan shows the face in the orientation the alignment found (or the true one).
  const std::optional<Sim3>& pose = estimated_ ? estimated_ : truth_transform_;
  scan_frame_ = pose ? options_.template_frame.Rotated(pose->rotation) : options_.template_frame;

  if (!truth_.is_null() && truth_.contains("face_width") && truth_["face_width"].is_number()) {
    summary_.face_width = truth_["face_width"].get<double>();
  } else if (ground_truth_ != nullptr) {
    summary_.face_width = FaceWidth(ground_truth_->positions, scan_frame_);
  } else if (aligned_ != nullptr) {
    summary_.face_width = FaceWidth(aligned_->positions, scan_frame_);
  } else if (fitted_ != nullptr) {
    summary_.face_width = FaceWidth(fitted_->positions, scan_frame_);
  }
  summary_.align_seconds = align_.is_null() ? -1.0 : SecondsOf(align_);
  summary_.fit_seconds = fit_.is_null() ? -1.0 : SecondsOf(fit_);
}

void ReportBuilder::AddInputs() {
  const PictureOptions& p = options_.pictures;
  if (scan_ != nullptr) {
    Figure shaded{"Inputs", "Scan, shaded", {}, "The range scan in its own frame and units (" +
                  std::to_string(scan_->num_vertices()) + " vertices, " +
                  std::to_string(scan_->num_triangles()) + " triangles), front, three-quarter and profile views."};
    for (View view : AllViews()) {
      shaded.images.push_back(SavePng("scan_" + ViewName(view) + ".png", ShadedPicture(*scan_, scan_frame_, view, p)));
    }
    AddFigure(shaded);
    const std::optional<Image>& texture = scan_texture_;
    if (texture || scan_->has_colors()) {
      Figure textured{"Inputs", texture ? "Scan, textured" : "Scan, vertex colours", {},
                      texture ? "The scan with its texture image." : "The scan with its per-vertex colours."};
      for (View view : {View::kFront, View::kThreeQuarter}) {
        const Image image = texture ? TexturedPicture(*scan_, *texture, scan_frame_, view, p)
                                    : ShadedPicture(*scan_, scan_frame_, view, p, /*use_vertex_colors=*/true);
        textured.images.push_back(SavePng("scan_textured_" + ViewName(view) + ".png", image));
      }
      AddFigure(textured);
    }
  }
  if (template_ != nullptr) {
    Figure figure{"Inputs", "Template", {}, "The template in its own frame (" +
                  std::to_string(template_->num_vertices()) + " vertices)."};
    for (View view : {View::kFront, View::kThreeQuarter}) {
      figure.images.push_back(SavePng("template_" + ViewName(view) + ".png",
                                      ShadedPicture(*template_, options_.template_frame, view, options_.pictures)));
    }
    AddFigure(figure);
  }
}

void ReportBuilder::AddAlignment() {
  Section& section = SectionNamed("Alignment");
  if (!align_.is_null()) {
    std::vector<std::pair<std::string, std::string>> rows;
    if (estimated_) {
      const Eigen::AngleAxisd angle_axis(estimated_->rotation);
      rows.emplace_back("scale", Number(estimated_->scale, 6));
      rows.emplace_back("rotation angle (deg)", Number(angle_axis.angle() * 180.0 / M_PI, 5));
      rows.emplace_back("rotation axis", Number(angle_axis.axis().x(), 3) + ", " +
                                             Number(angle_axis.axis().y(), 3) + ", " + Number(angle_axis.axis().z(), 3));
      rows.emplace_back("translation", Number(estimated_->translation.x(), 6) + ", " +
                                           Number(estimated_->translation.y(), 6) + ", " +
                                           Number(estimated_->translation.z(), 6));
    }
    for (auto& row : ScalarRows(align_, {"scale", "rotation", "translation", "scan_from_template", "transform_history"})) {
      rows.push_back(row);
    }
    section.tables.push_back("<h3>align.json</h3>\n" + KeyValueTable(rows));
  }
  const std::vector<double> rms = NumberArray(align_, "rms_history");
  if (!rms.empty()) {
    PlotSeries series;
    series.label = "SICP";
    for (size_t i = 0; i < rms.size(); ++i) {
      series.x.push_back(static_cast<double>(i));
      series.y.push_back(rms[i]);
    }
    PlotOptions plot;
    plot.title = "SICP: RMS of accepted pairs per iteration";
    plot.x_label = "iteration";
    plot.y_label = "RMS (" + units_ + ")";
    plot.integer_x = true;
    Figure figure{"Alignment", "SICP convergence (Figure 1)",
                  {SavePng("align_rms.png", PlotImage({series}, plot))},
                  "RMS distance between the moved template and its closest scan points, per iteration (" +
                      std::to_string(rms.size()) + " values, " + Number(rms.front()) + " to " + Number(rms.back()) + ")."};
    figure.images.push_back(SaveText("align_rms.svg", PlotSvg({series}, plot)));
    AddFigure(figure);
  }
  // Insets of Figure 1: the template over the scan at a few iterations.
  if (template_ != nullptr && scan_ != nullptr && align_.contains("transform_history") &&
      align_["transform_history"].is_array() && !align_["transform_history"].empty()) {
    const nlohmann::json& history = align_["transform_history"];
    Figure figure{"Alignment", "Alignment progress", {}, "The template (blue) over the scan (grey) at iterations"};
    PictureOptions p = StagePictures();
    for (int i : SpreadIndices(static_cast<int>(history.size()), 4)) {
      const Sim3 pose = Sim3FromJson(history[i], (run_dir_ / "align.json").string() + ": transform_history[" + std::to_string(i) + "]");
      Mesh moved = *template_;
      moved.positions = pose.Apply(template_->positions);
      moved.normals.resize(0, 3);
      figure.images.push_back(SavePng("align_iteration_" + std::to_string(i) + ".png",
                                      WithTitle(OverlayPicture(*scan_, moved, scan_frame_, View::kFront, p),
                                                "iteration " + std::to_string(i))));
      figure.caption += " " + std::to_string(i);
    }
    figure.caption += ".";
    AddFigure(figure);
  }
  if (scan_ != nullptr && aligned_ != nullptr) {
    Figure figure{"Alignment", "Rigid registration (Figure 5, third column)", {},
                  "The aligned template (blue) over the scan (grey), one z-buffer: a fine blue-grey mottle means the two surfaces coincide."};
    for (View view : AllViews()) {
      figure.images.push_back(SavePng("overlay_rigid_" + ViewName(view) + ".png",
                                      OverlayPicture(*scan_, *aligned_, scan_frame_, view, options_.pictures)));
    }
    AddFigure(figure);
  }
}

void ReportBuilder::AddFit() {
  Section& section = SectionNamed("Fit");
  if (!fit_.is_null()) {
    if (fit_.contains("verdict") && fit_["verdict"].is_object() &&
        fit_["verdict"].contains("status") && fit_["verdict"]["status"].is_string()) {
      // The verdict first: it says whether the rest of the page needs a closer look.
      const nlohmann::json& verdict = fit_["verdict"];
      std::string html = "<h3>Verdict: " + HtmlEscape(verdict["status"].get<std::string>()) + "</h3>\n";
      if (verdict.contains("reasons") && verdict["reasons"].is_array() && !verdict["reasons"].empty()) {
        html += "<ul>\n";
        for (const nlohmann::json& reason : verdict["reasons"]) {
          if (reason.is_string()) html += "<li>" + HtmlEscape(reason.get<std::string>()) + "</li>\n";
        }
        html += "</ul>\n";
      }
      if (verdict.contains("measures") && verdict["measures"].is_object()) {
        html += KeyValueTable(ScalarRows(verdict["measures"], {}));
      }
      section.tables.push_back(html);
    }
    section.tables.push_back("<h3>fit.json</h3>\n" +
                             KeyValueTable(ScalarRows(fit_, {"stages", "verdict"})));
    if (fit_.contains("stages") && fit_["stages"].is_array() && !fit_["stages"].empty()) {
      section.tables.push_back("<h3>Stages</h3>\n" + ArrayTable(fit_["stages"], "#"));
      PlotSeries series;
      series.label = "fit";
      for (size_t i = 0; i < fit_["stages"].size(); ++i) {
        const nlohmann::json& stage = fit_["stages"][i];
        if (stage.is_object() && stage.contains("rms") && stage["rms"].is_number()) {
          series.x.push_back(static_cast<double>(i));
          series.y.push_back(stage["rms"].get<double>());
        }
      }
      if (!series.x.empty()) {
        PlotOptions plot;
        plot.title = "Fit: RMS of accepted pairs per stage";
        plot.x_label = "stage";
        plot.y_label = "RMS (" + units_ + ")";
        plot.integer_x = true;
        Figure figure{"Fit", "Fit RMS per stage", {SavePng("fit_rms.png", PlotImage({series}, plot))},
                      "RMS distance of the accepted template-scan pairs at the end of each annealing stage."};
        figure.images.push_back(SaveText("fit_rms.svg", PlotSvg({series}, plot)));
        AddFigure(figure);
      }
    }
  }
  // Figure 2: distance to the scan, one picture per stage, one colour range for all.
  if (scan_index_ != nullptr) {
    std::vector<const Mesh*> meshes;
    std::vector<std::string> titles;
    if (aligned_ != nullptr) {
      meshes.push_back(aligned_.get());
      titles.push_back("aligned");
    }
    const nlohmann::json stages_json = fit_.is_object() && fit_.contains("stages") ? fit_["stages"] : nlohmann::json();
    for (size_t i = 0; i < stages_.size(); ++i) {
      meshes.push_back(stages_[i].get());
      std::string title = "stage " + std::to_string(i);
      if (stages_json.is_array() && i < stages_json.size() && stages_json[i].is_object() &&
          stages_json[i].contains("ks") && stages_json[i]["ks"].is_number()) {
        title += " (ks " + Number(stages_json[i]["ks"].get<double>(), 3) + ")";
      }
      titles.push_back(title);
    }
    if (fitted_ != nullptr) {
      meshes.push_back(fitted_.get());
      titles.push_back("fitted");
    }
    if (!meshes.empty()) {
      std::vector<Eigen::VectorXd> distances;
      for (const Mesh* mesh : meshes) distances.push_back(DistancesToSurface(mesh->positions, *scan_index_));
      double hi = options_.distance_max;
      // Three times the starting median misfit: the fit's progress spans the colours, while
      // regions the scan does not cover (far from it at any stage) clamp at the top.
      if (hi <= 0.0) hi = std::min(3.0 * Summarize(distances.front()).median, Summarize(distances.front()).p95);
      if (!(hi > 0.0)) hi = std::max(Summarize(distances.back()).max, 1e-12);
      Figure figure{"Fit", "Distance to the scan per stage (Figure 2)", {},
                    "Distance from every template vertex to the scan surface, 0 to " + Number(hi) + " " + units_ +
                        " (clamped above). Regions the scan does not cover stay red: that is expected, the shell fills them."};
      const PictureOptions p = StagePictures();
      for (int i : SpreadIndices(static_cast<int>(meshes.size()), options_.max_stage_pictures)) {
        char name[64];
        std::snprintf(name, sizeof(name), "distance_%02d.png", i);
        const ErrorSummary stats = Summarize(distances[i]);
        figure.images.push_back(SavePng(name, WithTitle(ScalarPicture(*meshes[i], distances[i], 0.0, hi, options_.colormap,
                                                                      scan_frame_, View::kFront, p),
                                                        titles[i] + "\nmedian " + Number(stats.median, 3))));
      }
      figure.images.push_back(SavePng("distance_colorbar.png", ColorBarFor(hi, "distance (" + units_ + ")", p.height - 80)));
      AddFigure(figure);
      if (fitted_ != nullptr) {
        fitted_distance_ = distances.back();
        distance_hi_ = hi;
      }
    }
    if (fitted_ != nullptr) {
      summary_.has_scan_distance = true;
      summary_.fitted_to_scan = Summarize(DistancesToSurface(fitted_->positions, *scan_index_));
    }
  }
  if (fitted_ != nullptr) {
    if (scan_ != nullptr) {
      Figure figure{"Fit", "Non-rigid registration (Figure 5, fourth column)", {},
                    "The fitted template (blue) over the scan (grey)."};
      for (View view : AllViews()) {
        figure.images.push_back(SavePng("overlay_nonrigid_" + ViewName(view) + ".png",
                                        OverlayPicture(*scan_, *fitted_, scan_frame_, view, options_.pictures)));
      }
      AddFigure(figure);
    }
    Figure shaded{"Fit", "Fitted face (Figure 5, fifth column)", {},
                  "The fitted template, shaded: the template's topology on the scan's shape (" +
                      std::to_string(fitted_->num_vertices()) + " vertices)."};
    for (View view : AllViews()) {
      shaded.images.push_back(SavePng("fitted_" + ViewName(view) + ".png", ShadedPicture(*fitted_, scan_frame_, view, options_.pictures)));
    }
    AddFigure(shaded);
    if (fitted_->has_uvs()) {
      Figure checker{"Fit", "Checkerboard through the UVs (Figure 3)", {},
                     "A " + std::to_string(options_.checker_squares) + "x" + std::to_string(options_.checker_squares) +
                         " checkerboard mapped through the template's texture coordinates: the same squares land on the same facial features in every fit."};
      if (scan_ != nullptr && scan_->has_uvs()) {
        checker.images.push_back(SavePng("scan_checker_front.png",
                                         CheckerPicture(*scan_, options_.checker_squares, scan_frame_, View::kFront, options_.pictures)));
      }
      for (View view : {View::kFront, View::kThreeQuarter}) {
        checker.images.push_back(SavePng("fitted_checker_" + ViewName(view) + ".png",
                                         CheckerPicture(*fitted_, options_.checker_squares, scan_frame_, view, options_.pictures)));
      }
      AddFigure(checker);
    }
  }
}

void ReportBuilder::AddAccuracy() {
  // The headline numbers go first on the page; the accuracy pictures stay after the fit.
  Section& section = SectionNamed("Summary");
  SectionNamed("Accuracy");
  std::vector<std::pair<std::string, std::string>> rows;
  const double width = summary_.face_width;
  auto percent = [&](double value) { return width > 0 ? " (" + Fixed(100.0 * value / width, 2) + " % of face width)" : std::string(); };
  if (estimated_ && truth_transform_) {
    Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
    if (template_ != nullptr) {
      centroid = template_->positions.colwise().mean().transpose();
    } else if (aligned_ != nullptr) {
      centroid = estimated_->Inverse() * Eigen::Vector3d(aligned_->positions.colwise().mean().transpose());
    }
    if (width > 0) {
      summary_.has_alignment_error = true;
      summary_.alignment_error = CompareSimilarity(*estimated_, *truth_transform_, centroid, width);
      const SimilarityError& e = summary_.alignment_error;
      rows.emplace_back("alignment rotation error", Fixed(e.rotation_deg, 3) + " deg");
      rows.emplace_back("alignment scale error", Fixed(e.scale_percent, 3) + " %");
      rows.emplace_back("alignment translation error (at the template centroid)",
                        Number(e.translation) + " " + units_ + percent(e.translation));
    }
  }
  if (ground_truth_ != nullptr && fitted_ != nullptr) {
    if (ground_truth_->num_vertices() != fitted_->num_vertices()) {
      ThrowExpected((run_dir_ / "ground_truth").string(), std::to_string(fitted_->num_vertices()) + " vertices (the fitted template's)",
                    std::to_string(ground_truth_->num_vertices()));
    }
    const Eigen::VectorXd errors = VertexDistances(fitted_->positions, ground_truth_->positions);
    summary_.has_vertex_error = true;
    summary_.vertex_error = Summarize(errors);
    const ErrorSummary& e = summary_.vertex_error;
    rows.emplace_back("vertex error mean", Number(e.mean) + " " + units_ + percent(e.mean));
    rows.emplace_back("vertex error median", Number(e.median) + " " + units_ + percent(e.median));
    rows.emplace_back("vertex error 95th percentile", Number(e.p95) + " " + units_ + percent(e.p95));
    rows.emplace_back("vertex error max", Number(e.max) + " " + units_ + percent(e.max));
    const fs::path visible_path = run_dir_ / "ground_truth_visible.txt";
    if (fs::is_regular_file(visible_path)) {
      files_.push_back(visible_path.string());
      std::ifstream in(visible_path);
      std::vector<double> visible_errors;
      int flag = 0, count = 0;
      while (in >> flag) {
        if (count < errors.size() && flag != 0) visible_errors.push_back(errors[count]);
        ++count;
      }
      if (count != errors.size()) {
        ThrowExpected(visible_path.string(), std::to_string(errors.size()) + " 0/1 values (one per template vertex)",
                      std::to_string(count));
      }
      summary_.has_visible_vertex_error = true;
      summary_.visible_vertex_error = Summarize(visible_errors);
      const ErrorSummary& v = summary_.visible_vertex_error;
      rows.emplace_back("vertex error mean, measured vertices (" + std::to_string(v.count) + ")",
                        Number(v.mean) + " " + units_ + percent(v.mean));
      rows.emplace_back("vertex error 95th percentile, measured vertices", Number(v.p95) + " " + units_ + percent(v.p95));
    }
    const double hi = options_.error_max > 0 ? options_.error_max : std::max(e.p95, 1e-12);
    Figure figure{"Accuracy", "Error against ground truth", {},
                  "Distance from every fitted vertex to its true position (same vertex of the true face), 0 to " + Number(hi) +
                      " " + units_ + ". This, not the distance to the scan, says whether vertices landed on the right anatomy."};
    for (View view : AllViews()) {
      figure.images.push_back(SavePng("error_" + ViewName(view) + ".png",
                                      ScalarPicture(*fitted_, errors, 0.0, hi, options_.colormap, scan_frame_, view, options_.pictures)));
    }
    figure.images.push_back(SavePng("error_colorbar.png", ColorBarFor(hi, "error (" + units_ + ")", options_.pictures.height - 80)));
    AddFigure(figure);
    // Error per stage, when the stage meshes are kept.
    if (!stages_.empty()) {
      PlotSeries mean_series, p95_series;
      mean_series.label = "mean";
      p95_series.label = "95th percentile";
      for (size_t i = 0; i < stages_.size(); ++i) {
        if (stages_[i]->num_vertices() != ground_truth_->num_vertices()) continue;
        const ErrorSummary s = Summarize(VertexDistances(stages_[i]->positions, ground_truth_->positions));
        mean_series.x.push_back(static_cast<double>(i));
        mean_series.y.push_back(s.mean);
        p95_series.x.push_back(static_cast<double>(i));
        p95_series.y.push_back(s.p95);
      }
      if (!mean_series.x.empty()) {
        PlotOptions plot;
        plot.title = "Vertex error against ground truth per stage";
        plot.x_label = "stage";
        plot.y_label = "error (" + units_ + ")";
        plot.integer_x = true;
        Figure curve{"Accuracy", "Error per stage", {SavePng("error_per_stage.png", PlotImage({mean_series, p95_series}, plot))},
                     "Mean and 95th percentile of the vertex error after each stage."};
        curve.images.push_back(SaveText("error_per_stage.svg", PlotSvg({mean_series, p95_series}, plot)));
        AddFigure(curve);
      }
    }
  }
  AddLandmarks(&rows);
  if (summary_.has_scan_distance) {
    const ErrorSummary& e = summary_.fitted_to_scan;
    rows.emplace_back("fitted to scan distance median", Number(e.median) + " " + units_ + percent(e.median));
    rows.emplace_back("fitted to scan distance 95th percentile", Number(e.p95) + " " + units_ + percent(e.p95));
  }
  if (width > 0) rows.emplace_back("face width", Number(width) + " " + units_);
  if (summary_.align_seconds >= 0) rows.emplace_back("align time", Fixed(summary_.align_seconds, 3) + " s");
  if (summary_.fit_seconds >= 0) rows.emplace_back("fit time", Fixed(summary_.fit_seconds, 3) + " s");
  if (!rows.empty()) section.tables.insert(section.tables.begin(), KeyValueTable(rows));
}

void ReportBuilder::AddLandmarks(std::vector<std::pair<std::string, std::string>>* rows) {
  const std::string template_path = RunFileOrFlag("template_landmarks.csv", "template_landmarks");
  const std::string scan_path = RunFileOrFlag("scan_landmarks.csv", "scan_landmarks");
  if (template_path.empty() || scan_path.empty() || template_ == nullptr || fitted_ == nullptr ||
      template_->num_triangles() == 0) {
    return;
  }
  files_.push_back(template_path);
  files_.push_back(scan_path);
  const Points on_template = ReadLandmarkPositions(template_path);
  const Points on_scan = ReadLandmarkPositions(scan_path);
  if (on_template.rows() != on_scan.rows()) {
    ThrowExpected(scan_path, std::to_string(on_template.rows()) + " landmarks (as " + template_path + ")",
                  std::to_string(on_scan.rows()));
  }
  if (fitted_->num_vertices() != template_->num_vertices()) {
    ThrowExpected("fitted mesh", std::to_string(template_->num_vertices()) + " vertices (the template's)",
                  std::to_string(fitted_->num_vertices()));
  }
  // A landmark is a point of the template's surface: its triangle and barycentrics say where it
  // is on any mesh of the template's topology.
  const SurfaceIndex template_index(*template_);
  auto carried = [&](const Mesh& mesh, const SurfacePoint& at) -> Eigen::Vector3d {
    Eigen::Vector3d p = Eigen::Vector3d::Zero();
    for (int k = 0; k < 3; ++k) {
      p += at.barycentric[k] * mesh.positions.row(template_->triangles(at.triangle, k)).transpose();
    }
    return p;
  };
  std::vector<double> fitted_errors, rigid_errors;
  std::vector<std::string> per_landmark;
  for (Eigen::Index i = 0; i < on_template.rows(); ++i) {
    const SurfacePoint at = template_index.Closest(on_template.row(i).transpose());
    const Eigen::Vector3d target = on_scan.row(i).transpose();
    fitted_errors.push_back((carried(*fitted_, at) - target).norm());
    if (aligned_ != nullptr && aligned_->num_vertices() == template_->num_vertices()) {
      rigid_errors.push_back((carried(*aligned_, at) - target).norm());
    }
    per_landmark.push_back(Number(fitted_errors.back(), 3));
  }
  summary_.has_landmark_error = true;
  summary_.landmark_error = Summarize(fitted_errors);
  summary_.rigid_landmark_error = Summarize(rigid_errors);
  const double width = summary_.face_width;
  auto percent = [&](double value) { return width > 0 ? " (" + Fixed(100.0 * value / width, 2) + " % of face width)" : std::string(); };
  if (!rigid_errors.empty()) {
    rows->emplace_back("landmark error after alignment, mean (" + std::to_string(rigid_errors.size()) + ")",
                       Number(summary_.rigid_landmark_error.mean) + " " + units_ + percent(summary_.rigid_landmark_error.mean));
  }
  rows->emplace_back("landmark error after fit, mean (" + std::to_string(fitted_errors.size()) + ")",
                     Number(summary_.landmark_error.mean) + " " + units_ + percent(summary_.landmark_error.mean));
  std::string list;
  for (size_t i = 0; i < per_landmark.size(); ++i) list += (i ? ", " : "") + per_landmark[i];
  rows->emplace_back("landmark errors after fit, in file order", list);
  // Landmarks given in another frame than the meshes' make these numbers meaningless: show how
  // far they lie from the surfaces they should be on.
  double template_offset = 0.0, scan_offset = 0.0;
  for (Eigen::Index i = 0; i < on_template.rows(); ++i) {
    template_offset = std::max(template_offset, template_index.Closest(on_template.row(i).transpose()).distance);
    if (scan_index_ != nullptr) {
      scan_offset = std::max(scan_offset, scan_index_->Closest(on_scan.row(i).transpose()).distance);
    }
  }
  rows->emplace_back("landmarks' largest distance to their surface (template, scan)",
                     Number(template_offset, 3) + ", " + (scan_index_ != nullptr ? Number(scan_offset, 3) : std::string("no scan")) +
                         " " + units_);
}

void ReportBuilder::AddExtraFigures() {
  const fs::path path = run_dir_ / "figures.json";
  std::vector<Figure> extra;
  if (fs::is_regular_file(path)) {
    files_.push_back(path.string());
    const nlohmann::json json = ReadJsonFile(path.string());
    if (!json.is_object() || !json.contains("figures") || !json["figures"].is_array()) {
      ThrowExpected(path.string(), "{\"figures\": [...]}", "another layout");
    }
    for (size_t i = 0; i < json["figures"].size(); ++i) {
      extra.push_back(FigureFromJson(json["figures"][i], path.string() + ": figures[" + std::to_string(i) + "]"));
    }
  }
  extra.insert(extra.end(), options_.extra_figures.begin(), options_.extra_figures.end());
  for (Figure& figure : extra) {
    for (const std::string& image : figure.images) {
      if (!fs::is_regular_file(run_dir_ / image)) {
        ThrowExpected(path.string() + ": figure '" + figure.title + "'", "existing images (relative to the run directory)",
                      "'" + image + "' (no such file)");
      }
    }
    if (figure.section.empty()) figure.section = "More figures";
    AddFigure(figure);
  }
}

void ReportBuilder::AddViewer() {
  if (!options_.viewer) return;
  if (!ViewerBuilt()) {
    viewer_note_ = ViewerBuildNote();
    return;
  }
  ViewerScene scene;
  scene.title = options_.title;
  scene.unit = units_;
  // The template alone is in its own frame; everything else is in the scan's.
  const bool scan_side = fitted_ != nullptr || aligned_ != nullptr || scan_ != nullptr;
  const Mesh* framed = fitted_    ? fitted_.get()
                       : aligned_ ? aligned_.get()
                       : scan_    ? scan_.get()
                                  : template_.get();
  if (framed == nullptr) {
    viewer_note_ = "the run directory has no mesh to show";
    return;
  }
  scene.views = ReportViewerCameras(
      framed->positions, scan_side ? scan_frame_ : options_.template_frame, options_.pictures);
  const PictureOptions& p = options_.pictures;
  if (scan_ != nullptr) {
    ViewerLayer layer;
    layer.id = "scan";
    layer.name = "Scan";
    layer.kind = scan_->num_triangles() > 0 ? ViewerLayer::Kind::kMesh : ViewerLayer::Kind::kPoints;
    layer.color = p.scan_color;
    layer.mesh = *scan_;
    if (scan_texture_) layer.texture = *scan_texture_;
    scene.layers.push_back(std::move(layer));
  }
  if (aligned_ != nullptr) {
    ViewerLayer layer;
    layer.id = "aligned";
    layer.name = "Aligned template";
    layer.visible = fitted_ == nullptr;
    layer.color = p.template_color;
    layer.mesh = *aligned_;
    layer.mesh.colors.resize(0, 3);
    scene.layers.push_back(std::move(layer));
  }
  if (fitted_ != nullptr) {
    ViewerLayer layer;
    layer.id = "fitted";
    layer.mesh = *fitted_;
    if (fitted_distance_.size() == fitted_->num_vertices()) {
      layer.name = "Fitted face, distance to the scan";
      layer.mesh.colors = MapValues(fitted_distance_, 0.0, distance_hi_, options_.colormap);
      scene.colorbar_image = "distance_colorbar.png";
      scene.colorbar_caption = "distance to the scan, 0 to " + Number(distance_hi_) + " " + units_;
      scene.colorbar_layer = layer.id;
    } else {
      layer.name = "Fitted face";
      layer.color = p.template_color;
      layer.mesh.colors.resize(0, 3);
    }
    scene.layers.push_back(std::move(layer));
    // D/texture/ (the demo), else the --texture_dir of `fit --report --texture_dir=...`.
    fs::path colored = run_dir_ / "texture" / "colors.ply";
    for (const auto& [key, value] : flags_) {
      if (key == "texture_dir" && !fs::is_regular_file(colored))
        colored = fs::path(value) / "colors.ply";
    }
    if (fs::is_regular_file(colored)) {
      ViewerLayer textured;
      textured.id = "fitted_texture";
      textured.name = "Fitted face, textured (texture/)";
      textured.visible = false;
      textured.mesh = *LoadOptional(colored.string());
      if (textured.mesh.num_vertices() == fitted_->num_vertices())
        scene.layers.push_back(std::move(textured));
    }
    // `facefit rig --report` names its rig by --out.
    std::string rig_path = RunFileOrFlag("rig.glb", "out");
    if (fs::path(rig_path).extension() != ".glb") rig_path.clear();
    if (!rig_path.empty()) {
      files_.push_back(rig_path);
      MorphRig rig = ReadRigGlb(rig_path);
      if (rig.base.num_vertices() == fitted_->num_vertices()) {
        ViewerLayer layer;
        layer.id = "rig";
        layer.name = "Rig (rig.glb), " + std::to_string(rig.target_names.size()) + " expressions";
        layer.visible = false;
        layer.mesh = std::move(rig.base);
        // The rig is the fit's topology: its texture maps through the fit's (the template's) UVs.
        if (!rig.texture.empty() && fitted_->has_uvs()) {
          layer.mesh.uvs = fitted_->uvs;
          layer.mesh.uv_triangles = fitted_->uv_triangles;
          layer.texture = std::move(rig.texture);
        }
        layer.morph_names = std::move(rig.target_names);
        layer.morph_positions = std::move(rig.targets);
        scene.layers.push_back(std::move(layer));
      }
    }
    const fs::path status_path = run_dir_ / "pair_status.txt";
    if (fs::is_regular_file(status_path)) {
      files_.push_back(status_path.string());
      const std::vector<int> rejected = RejectedVertices(status_path.string(), fitted_->num_vertices());
      if (!rejected.empty()) {
        ViewerLayer layer;
        layer.id = "rejected";
        layer.name = "Rejected vertices (" + std::to_string(rejected.size()) + ")";
        layer.kind = ViewerLayer::Kind::kPoints;
        layer.color = Rgb(1.0, 0.0, 1.0);
        layer.mesh.positions.resize(static_cast<Eigen::Index>(rejected.size()), 3);
        for (size_t i = 0; i < rejected.size(); ++i)
          layer.mesh.positions.row(i) = fitted_->positions.row(rejected[i]);
        scene.layers.push_back(std::move(layer));
      }
    }
  }
  if (!scan_side) {
    ViewerLayer layer;
    layer.id = "template";
    layer.name = "Template";
    layer.color = p.mesh_color;
    layer.mesh = *template_;
    scene.layers.push_back(std::move(layer));
  }
  const fs::path path = report_dir_ / "viewer.html";
  WriteViewerHtml(path.string(), scene, options_.viewer_options);
  summary_.viewer_path = path.string();
}

std::string ReportBuilder::Html() const {
  std::ostringstream html;
  const std::time_t now = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
  char when[64];
  std::strftime(when, sizeof(when), "%Y-%m-%d %H:%M UTC", std::gmtime(&now));
  html << HtmlPageStart(options_.title);
  html << "<h1>" << HtmlEscape(options_.title) << "</h1>\n<p>Run directory <code>"
       << HtmlEscape(run_dir_.string()) << "</code>, report written " << when << ".</p>\n";
  if (!summary_.viewer_path.empty()) {
    html << "<p><a href=\"viewer.html\"><b>Interactive 3D view</b></a>: turn the scan, the aligned "
         << "template and the fit in your hands (opens offline, in any browser with WebGL).</p>\n";
  } else if (!viewer_note_.empty()) {
    html << "<p>No 3D view: " << HtmlEscape(viewer_note_) << ".</p>\n";
  }
  html << "<nav>";
  std::vector<const Section*> ordered;
  for (const char* known : kKnownSections) {
    for (const Section& section : sections_) {
      if (section.name == known) ordered.push_back(&section);
    }
  }
  for (const Section& section : sections_) {
    if (std::find(std::begin(kKnownSections), std::end(kKnownSections), section.name) == std::end(kKnownSections)) {
      ordered.push_back(&section);
    }
  }
  int anchor = 0;
  for (const Section* section : ordered) {
    if (section->figures.empty() && section->tables.empty()) continue;
    html << "<a href=\"#s" << anchor++ << "\">" << HtmlEscape(section->name) << "</a>";
  }
  if (!flags_.empty()) html << "<a href=\"#flags\">Flags</a>";
  html << "<a href=\"#files\">Files</a></nav>\n";
  anchor = 0;
  for (const Section* section : ordered) {
    if (section->figures.empty() && section->tables.empty()) continue;
    html << "<h2 id=\"s" << anchor++ << "\">" << HtmlEscape(section->name) << "</h2>\n";
    for (const std::string& table : section->tables) html << table;
    for (const Figure& figure : section->figures) {
      html << "<figure>\n<h3>" << HtmlEscape(figure.title) << "</h3>\n<div class=\"row\">\n";
      for (const std::string& image : figure.images) {
        const std::string link = fs::path(image).lexically_relative("report").generic_string();
        if (fs::path(image).extension() == ".svg") {
          html << "<a href=\"" << HtmlEscape(link) << "\">SVG</a>\n";
        } else {
          html << "<a href=\"" << HtmlEscape(link) << "\"><img src=\"" << HtmlEscape(link) << "\" alt=\""
               << HtmlEscape(figure.title) << "\"></a>\n";
        }
      }
      html << "</div>\n<figcaption>" << HtmlEscape(figure.caption) << "</figcaption>\n</figure>\n";
    }
  }
  if (!flags_.empty()) {
    html << "<h2 id=\"flags\">Flags</h2>\n<p>From <code>flags.txt</code>; rerun with "
         << "<code>--flagfile=flags.txt</code>.</p>\n"
         << KeyValueTable(flags_);
  }
  html << "<h2 id=\"files\">Files</h2>\n<ul>\n";
  for (const std::string& file : files_) {
    const fs::path relative = fs::path(file).lexically_relative(run_dir_);
    const bool inside = !relative.empty() && *relative.begin() != "..";
    if (inside) {
      const std::string link = (fs::path("..") / relative).generic_string();
      html << "<li><a href=\"" << HtmlEscape(link) << "\">" << HtmlEscape(relative.generic_string()) << "</a></li>\n";
    } else {
      html << "<li><code>" << HtmlEscape(file) << "</code> (outside the run directory)</li>\n";
    }
  }
  html << "<li><a href=\"metrics.json\">report/metrics.json</a> (the numbers above)</li>\n</ul>\n"
       << HtmlPageEnd();
  return html.str();
}

RunSummary ReportBuilder::Build() {
  if (!fs::is_directory(run_dir_)) ThrowExpected("--run_dir", "an existing run directory", "'" + run_dir_.string() + "'");
  MakeDirectories(report_dir_.string());
  LoadRun();
  AddInputs();
  AddAlignment();
  AddFit();
  AddAccuracy();
  AddExtraFigures();
  AddViewer();
  summary_.report_path = (report_dir_ / "index.html").string();
  SaveText("metrics.json", RunSummaryToJson(summary_).dump(2) + "\n");
  SaveText("index.html", Html());
  for (const char* known : kKnownSections) {
    for (const Section& section : sections_) {
      if (section.name == known) summary_.figures.insert(summary_.figures.end(), section.figures.begin(), section.figures.end());
    }
  }
  for (const Section& section : sections_) {
    if (std::find(std::begin(kKnownSections), std::end(kKnownSections), section.name) == std::end(kKnownSections)) {
      summary_.figures.insert(summary_.figures.end(), section.figures.begin(), section.figures.end());
    }
  }
  return summary_;
}

}  // namespace

std::string FormatRunSummary(const RunSummary& summary) {
  std::ostringstream out;
  const double width = summary.face_width;
  const std::string& unit = summary.unit;
  auto pct = [&](double value) { return width > 0 ? Fixed(100.0 * value / width, 2) : std::string("?"); };
  out << "report: " << summary.report_path << " (" << summary.figures.size() << " figures)\n";
  if (!summary.viewer_path.empty()) out << "3D view: " << summary.viewer_path << "\n";
  if (summary.has_alignment_error) {
    const SimilarityError& e = summary.alignment_error;
    out << "alignment vs truth: rotation " << Fixed(e.rotation_deg, 3) << " deg, scale "
        << Fixed(e.scale_percent, 3) << " %, translation " << Number(e.translation, 3) << " " << unit
        << " (" << pct(e.translation) << " % of face width)\n";
  }
  auto errors = [&](const char* what, const ErrorSummary& e) {
    out << what << " (" << e.count << " vertices): mean " << Number(e.mean, 3) << ", median "
        << Number(e.median, 3) << ", p95 " << Number(e.p95, 3) << " " << unit << " = " << pct(e.mean)
        << " / " << pct(e.median) << " / " << pct(e.p95) << " % of face width\n";
  };
  if (summary.has_vertex_error) errors("fit vs ground truth, all", summary.vertex_error);
  if (summary.has_visible_vertex_error) errors("fit vs ground truth, measured", summary.visible_vertex_error);
  if (summary.has_landmark_error) {
    out << "landmarks (" << summary.landmark_error.count << "): mean error " << Number(summary.rigid_landmark_error.mean, 3)
        << " after alignment, " << Number(summary.landmark_error.mean, 3) << " " << unit << " (" << pct(summary.landmark_error.mean)
        << " % of face width) after fit\n";
  }
  if (summary.has_scan_distance) {
    const ErrorSummary& e = summary.fitted_to_scan;
    out << "fitted to scan surface: median " << Number(e.median, 3) << ", p95 " << Number(e.p95, 3) << " "
        << unit << "\n";
  }
  if (width > 0) out << "face width: " << Number(width, 4) << " " << unit << "\n";
  if (summary.align_seconds >= 0 || summary.fit_seconds >= 0) {
    out << "times:";
    if (summary.align_seconds >= 0) out << " align " << Fixed(summary.align_seconds, 2) << " s";
    if (summary.fit_seconds >= 0) out << " fit " << Fixed(summary.fit_seconds, 2) << " s";
    out << "\n";
  }
  return out.str();
}

RunSummary WriteRunReport(const std::string& run_dir, const ReportOptions& options) {
  options.Check();
  ReportBuilder builder(fs::path(run_dir), options);
  return builder.Build();
}

}  // namespace facefit
