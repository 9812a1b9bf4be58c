#include "support/viewer_check.h"

#include <filesystem>

#include "support/test_data.h"

namespace facefit::testing {
namespace fs = std::filesystem;

ViewerCheck RunViewerCheck(const std::string& html, const std::string& out_dir,
                           const std::string& options) {
  ViewerCheck check;
  const fs::path source = SourceDir();
  check.why_not = NodeToolMissing("playwright-core");
  if (!check.why_not.empty()) return check;
  const int code = RunCommand("node '" + (source / "tests/tools/viewer_check.cjs").string() +
                                  "' --html='" + html + "' --out='" + out_dir + "' " + options,
                              &check.output);
  // The JSON line is the last line of stdout (the browser may log before it).
  const size_t start =
      check.output.rfind("\n{", check.output.size() >= 2 ? check.output.size() - 2 : 0);
  const std::string line = check.output.substr(start == std::string::npos ? 0 : start + 1);
  check.result = nlohmann::json::parse(line, nullptr, false);
  if (code == 2 || !check.result.is_object()) {
    check.why_not = check.result.is_object()
                        ? check.result.value("why_not", "")
                        : "viewer_check.cjs printed no result: " + check.output;
    return check;
  }
  check.ran = true;
  return check;
}

nlohmann::json ReadViewerScene(const std::string& path) {
  const std::string html = ReadFile(path);
  const std::string start = "window.FACEFIT_SCENE = ";
  const size_t begin = html.find(start);
  const size_t end = html.find(";</script>", begin);
  if (begin == std::string::npos || end == std::string::npos) return nlohmann::json();
  return nlohmann::json::parse(html.substr(begin + start.size(), end - begin - start.size()),
                               nullptr, false);
}

std::string DescribeChecks(const nlohmann::json& result) {
  std::string text;
  if (!result.is_object() || !result.contains("checks")) return text;
  for (const nlohmann::json& item : result["checks"]) {
    text += std::string(item.value("ok", false) ? "  pass " : "  FAIL ") + item.value("name", "?") +
            ": " + item.value("detail", "") + "\n";
  }
  return text;
}

}  // namespace facefit::testing
