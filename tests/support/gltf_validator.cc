#include "support/gltf_validator.h"

#include <filesystem>

#include "support/test_data.h"

namespace facefit::testing {
namespace fs = std::filesystem;

GltfValidation ValidateGltf(const std::string& path) {
  GltfValidation result;
  const fs::path source = SourceDir();
  result.why_not = NodeToolMissing("gltf-validator");
  if (!result.why_not.empty()) return result;
  std::string output;
  const int code = RunCommand("node '" + (source / "tests/tools/validate_gltf.cjs").string() + "' '" +
                                  path + "'",
                              &output);
  if (code != 0) {
    result.why_not = "validate_gltf.cjs failed: " + output;
    return result;
  }
  result.ran = true;
  result.report = output;
  const auto number_after = [&](const std::string& key) {
    const size_t at = output.find("\"" + key + "\":");
    return at == std::string::npos ? -1 : std::atoi(output.c_str() + at + key.size() + 3);
  };
  result.errors = number_after("numErrors");
  result.warnings = number_after("numWarnings");
  return result;
}

}  // namespace facefit::testing
