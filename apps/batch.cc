#include "apps/batch.h"

#include <glob.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "facefit/io/file_bytes.h"
#include "facefit/io/read_mesh.h"
#include "facefit/render/plot.h"
#include "facefit/util/atomic_file.h"
#include "facefit/util/errors.h"
#include "facefit/util/natural_order.h"

namespace facefit::app {
namespace {

namespace fs = std::filesystem;

std::string SafeName(const std::string& name) {
  std::string safe = name;
  for (char& c : safe) {
    const bool ok = std::isalnum(static_cast<unsigned char>(c)) || c == '.' || c == '_' || c == '-';
    if (!ok) c = '_';
  }
  if (!safe.empty() && safe[0] == '.') safe[0] = '_';  // No hidden folders, no "..".
  return safe;
}

bool IsSafeId(const std::string& id) { return !id.empty() && SafeName(id) == id; }

bool HasWildcard(const std::string& component) {
  return component.find_first_of("*?[") != std::string::npos;
}

void SortAndCheckIds(std::vector<BatchScan>* scans, const std::string& where) {
  std::sort(scans->begin(), scans->end(),
            [](const BatchScan& a, const BatchScan& b) { return NaturalLess(a.id, b.id); });
  for (size_t i = 1; i < scans->size(); ++i) {
    if ((*scans)[i].id == (*scans)[i - 1].id) {
      ThrowExpected(where, "one scan per id",
                    "'" + (*scans)[i - 1].input + "' and '" + (*scans)[i].input + "' both as id '" +
                        (*scans)[i].id + "'");
    }
  }
}

// The fields of one CSV line (RFC 4180 quotes; no line breaks inside fields).
std::vector<std::string> SplitCsvLine(const std::string& line) {
  std::vector<std::string> fields(1);
  bool quoted = false;
  for (size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (quoted) {
      if (c == '"' && i + 1 < line.size() && line[i + 1] == '"') {
        fields.back() += '"';
        ++i;
      } else if (c == '"') {
        quoted = false;
      } else {
        fields.back() += c;
      }
    } else if (c == '"') {
      quoted = true;
    } else if (c == ',') {
      fields.emplace_back();
    } else if (c != '\r') {
      fields.back() += c;
    }
  }
  return fields;
}

std::string CsvField(const std::string& text) {
  if (text.find_first_of(",\"\n") == std::string::npos) return text;
  std::string quoted = "\"";
  for (char c : text)
    quoted += c == '"' ? std::string("\"\"") : std::string(1, c == '\n' ? ' ' : c);
  return quoted + "\"";
}

std::string Number(double value, const char* format = "%.6g") {
  char text[32];
  std::snprintf(text, sizeof(text), format, value);
  return text;
}

int StatusRank(const std::string& status) {
  return status == "failed" ? 0 : status == "suspect" ? 1 : 2;
}

std::string Explanation(const BatchRecord& record) {
  if (record.status == "failed") return record.error;
  std::string reasons;
  for (const std::string& reason : record.reasons)
    reasons += (reasons.empty() ? "" : "; ") + reason;
  return reasons;
}

}  // namespace

std::vector<std::string> GlobFiles(const std::string& pattern) {
  glob_t matches{};
  std::vector<std::string> files;
  if (glob(pattern.c_str(), GLOB_MARK, nullptr, &matches) == 0) {
    for (size_t i = 0; i < matches.gl_pathc; ++i) {
      const std::string path = matches.gl_pathv[i];
      if (path.back() != '/') files.push_back(path);  // GLOB_MARK ends folders with '/'.
    }
  }
  globfree(&matches);
  std::sort(files.begin(), files.end(), NaturalLess);
  return files;
}

std::vector<BatchScan> ScansFromGlob(const std::string& pattern, int* ignored) {
  *ignored = 0;
  fs::path root;
  for (const fs::path& component : fs::path(pattern).parent_path()) {
    if (HasWildcard(component.string())) break;
    root /= component;
  }
  std::vector<BatchScan> scans;
  for (const std::string& path : GlobFiles(pattern)) {
    const std::string extension = MeshExtensionOf(path);
    if (extension.empty()) {
      ++*ignored;
      continue;
    }
    const fs::path relative =
        root.empty() ? fs::path(path) : fs::path(path).lexically_relative(root);
    std::string id;
    for (const fs::path& component : relative) {
      std::string name = component.string();
      if (name == "." || name == "/") continue;
      id += (id.empty() ? "" : "-") + SafeName(name);
    }
    id.resize(id.size() - extension.size());
    scans.push_back({id.empty() ? "_" : id, path});
  }
  SortAndCheckIds(&scans, "--inputs='" + pattern + "'");
  return scans;
}

std::vector<BatchScan> ScansFromManifest(const std::string& path) {
  std::istringstream text(ReadFileBytes(path));
  std::string line;
  int number = 0, id_column = -1, input_column = -1;
  while (id_column < 0 && std::getline(text, line)) {
    ++number;
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    const std::vector<std::string> header = SplitCsvLine(line);
    for (size_t c = 0; c < header.size(); ++c) {
      if (header[c] == "id") id_column = static_cast<int>(c);
      if (header[c] == "input") input_column = static_cast<int>(c);
    }
    if (id_column < 0 || input_column < 0) {
      ThrowExpected(path + ":" + std::to_string(number), "a header naming the columns id and input",
                    "'" + line + "'");
    }
  }
  std::vector<BatchScan> scans;
  const fs::path folder = fs::path(path).parent_path();
  while (std::getline(text, line)) {
    ++number;
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    const std::vector<std::string> fields = SplitCsvLine(line);
    const std::string where = path + ":" + std::to_string(number);
    if (static_cast<int>(fields.size()) <= std::max(id_column, input_column)) {
      ThrowExpected(where, "an id and an input", std::to_string(fields.size()) + " fields");
    }
    const std::string& id = fields[id_column];
    if (!IsSafeId(id)) {
      ThrowExpected(where, "an id of letters, digits, '.', '_' and '-', not starting with '.'",
                    "'" + id + "'");
    }
    if (fields[input_column].empty()) ThrowExpected(where, "an input path", "an empty field");
    const fs::path input(fields[input_column]);
    scans.push_back({id, (input.is_absolute() ? input : folder / input).string()});
  }
  SortAndCheckIds(&scans, path);
  return scans;
}

Shard ParseShard(const std::string& text, const std::string& flag) {
  Shard shard;
  char slash = 0, rest = 0;
  if (std::sscanf(text.c_str(), "%d%c%d%c", &shard.index, &slash, &shard.count, &rest) != 3 ||
      slash != '/' || shard.count < 1 || shard.index < 0 || shard.index >= shard.count) {
    ThrowExpected(flag, "K/N with 0 <= K < N (e.g. 0/4)", "'" + text + "'");
  }
  return shard;
}

std::optional<Shard> SlurmArrayShard(const std::map<std::string, std::string>& env) {
  const auto value = [&](const char* name, long long fallback) {
    const auto it = env.find(name);
    if (it == env.end() || it->second.empty()) return fallback;
    long long number = 0;
    if (!ParseInt(it->second, &number)) ThrowExpected(name, "an integer", "'" + it->second + "'");
    return number;
  };
  if (env.count("SLURM_ARRAY_TASK_ID") == 0) return std::nullopt;
  const long long id = value("SLURM_ARRAY_TASK_ID", 0);
  const long long min = value("SLURM_ARRAY_TASK_MIN", 0);
  const long long max = value("SLURM_ARRAY_TASK_MAX", id);
  const long long step = std::max(1LL, value("SLURM_ARRAY_TASK_STEP", 1));
  const long long count = value("SLURM_ARRAY_TASK_COUNT", (max - min) / step + 1);
  Shard shard;
  shard.index = static_cast<int>((id - min) / step);
  shard.count = static_cast<int>(count);
  if (id < min || (id - min) % step != 0 || shard.count < 1 || shard.index >= shard.count) {
    ThrowExpected("SLURM_ARRAY_TASK_ID", "a task of the array's min, max, step and count",
                  std::to_string(id) + " (min " + std::to_string(min) + ", max " +
                      std::to_string(max) + ", step " + std::to_string(step) + ", count " +
                      std::to_string(count) + ")");
  }
  return shard;
}

std::vector<BatchScan> ShardOf(const std::vector<BatchScan>& scans, const Shard& shard) {
  std::vector<BatchScan> mine;
  for (size_t i = shard.index; i < scans.size(); i += shard.count) mine.push_back(scans[i]);
  return mine;
}

nlohmann::json BatchRecordToJson(const BatchRecord& r) {
  return {{"id", r.id},
          {"input", r.input},
          {"status", r.status},
          {"reasons", r.reasons},
          {"error", r.error},
          {"crashed", r.crashed},
          {"input_hash", r.input_hash},
          {"template_hash", r.template_hash},
          {"flags_hash", r.flags_hash},
          {"flags", r.flags},
          {"rms", r.rms},
          {"accepted_fraction", r.accepted_fraction},
          {"scale", r.scale},
          {"seconds", r.seconds},
          {"fit_seconds", r.fit_seconds},
          {"peak_memory_mb", r.peak_memory_mb},
          {"units", "rms in scan units, times in seconds"}};
}

std::optional<BatchRecord> ReadBatchRecord(const std::string& dir) {
  const std::string path = (fs::path(dir) / "done.json").string();
  std::ifstream in(path);
  if (!in) return std::nullopt;
  const nlohmann::json json = nlohmann::json::parse(in, nullptr, /*allow_exceptions=*/false);
  if (!json.is_object()) return std::nullopt;
  try {
    BatchRecord r;
    r.id = json.at("id").get<std::string>();
    r.input = json.at("input").get<std::string>();
    r.status = json.at("status").get<std::string>();
    r.reasons = json.at("reasons").get<std::vector<std::string>>();
    r.error = json.at("error").get<std::string>();
    r.crashed = json.at("crashed").get<bool>();
    r.input_hash = json.at("input_hash").get<std::string>();
    r.template_hash = json.at("template_hash").get<std::string>();
    r.flags_hash = json.at("flags_hash").get<std::string>();
    r.flags = json.at("flags").get<std::map<std::string, std::string>>();
    r.rms = json.at("rms").get<double>();
    r.accepted_fraction = json.at("accepted_fraction").get<double>();
    r.scale = json.at("scale").get<double>();
    r.seconds = json.at("seconds").get<double>();
    r.fit_seconds = json.at("fit_seconds").get<double>();
    r.peak_memory_mb = json.at("peak_memory_mb").get<double>();
    return r;
  } catch (const nlohmann::json::exception&) {
    return std::nullopt;  // A record of another version, or edited: redo the scan.
  }
}

void RemoveStrayTemporaries(const std::string& dir) {
  std::error_code error;
  for (const fs::directory_entry& entry : fs::directory_iterator(dir, error)) {
    // Only files: a scan's folder may itself be named "x.tmp-1".
    if (entry.is_regular_file() &&
        entry.path().filename().string().find(".tmp-") != std::string::npos) {
      fs::remove(entry.path(), error);
    }
  }
}

void WriteBatchSummary(const std::string& out_dir, std::vector<BatchRecord> records) {
  std::sort(records.begin(), records.end(),
            [](const BatchRecord& a, const BatchRecord& b) { return NaturalLess(a.id, b.id); });
  std::ostringstream csv;
  csv << "id,input,status,reasons,rms,accepted_fraction,scale,seconds,peak_mb\n";
  for (const BatchRecord& r : records) {
    const bool fitted = r.status != "failed";
    csv << CsvField(r.id) << ',' << CsvField(r.input) << ',' << r.status << ','
        << CsvField(Explanation(r)) << ',' << (fitted ? Number(r.rms) : "") << ','
        << (fitted ? Number(r.accepted_fraction, "%.4f") : "") << ','
        << (fitted ? Number(r.scale) : "") << ',' << Number(r.seconds, "%.3f") << ','
        << Number(r.peak_memory_mb, "%.0f") << '\n';
  }
  WriteFileAtomically((fs::path(out_dir) / "summary.csv").string(), csv.str());

  std::stable_sort(records.begin(), records.end(), [](const BatchRecord& a, const BatchRecord& b) {
    return StatusRank(a.status) < StatusRank(b.status);
  });
  int counts[3] = {0, 0, 0};
  for (const BatchRecord& r : records) ++counts[StatusRank(r.status)];
  std::ostringstream html;
  html << HtmlPageStart("facefit batch",
                        "td{vertical-align:top}img{width:160px}.failed{color:#b00}"
                        ".suspect{color:#b60}.ok{color:#070}")
       << "<h1>facefit batch</h1>\n<p>" << records.size() << " scans: " << counts[2] << " ok, "
       << counts[1] << " suspect, " << counts[0]
       << " failed (failed and suspect first; summary.csv has every row).</p>\n"
       << "<table>\n<tr><th>fit over scan</th><th>id</th><th>status</th><th>why</th><th>rms</th>"
          "<th>accepted</th><th>scale</th><th>seconds</th></tr>\n";
  for (const BatchRecord& r : records) {
    const std::string id = HtmlEscape(r.id);
    html << "<tr><td>";
    if (r.status != "failed")
      html << "<img src=\"" << id << "/thumbnail.png\" alt=\"" << id << "\">";
    html << "</td><td><a href=\"" << id << "/\">" << id << "</a><br><small>" << HtmlEscape(r.input)
         << "</small></td><td class=\"" << r.status << "\">" << r.status << "</td><td>"
         << HtmlEscape(Explanation(r)) << "</td>";
    if (r.status == "failed") {
      html << "<td></td><td></td><td></td>";
    } else {
      html << "<td>" << Number(r.rms, "%.4g") << "</td><td>"
           << Number(100.0 * r.accepted_fraction, "%.1f") << " %</td><td>"
           << Number(r.scale, "%.5g") << "</td>";
    }
    html << "<td>" << Number(r.seconds, "%.2f") << "</td></tr>\n";
  }
  html << "</table>\n" << HtmlPageEnd();
  WriteFileAtomically((fs::path(out_dir) / "index.html").string(), html.str());
}

std::vector<BatchRecord> ReadAllBatchRecords(const std::string& out_dir) {
  std::vector<BatchRecord> records;
  std::error_code error;
  for (const fs::directory_entry& entry : fs::directory_iterator(out_dir, error)) {
    if (!entry.is_directory()) continue;
    if (std::optional<BatchRecord> record = ReadBatchRecord(entry.path().string())) {
      records.push_back(*record);
    }
  }
  std::sort(records.begin(), records.end(),
            [](const BatchRecord& a, const BatchRecord& b) { return NaturalLess(a.id, b.id); });
  return records;
}

}  // namespace facefit::app
