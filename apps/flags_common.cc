// Flags shared by several commands. A command lists the ones it takes in its Command::flags.
#include "apps/flags_common.h"

#include <algorithm>
#include <filesystem>
#include <sstream>

#include "facefit/util/errors.h"

DEFINE_string(template, "", "Template mesh (.obj, .ply): a clean open face; its vertex order is kept.");
DEFINE_string(scan, "", "Range scan (.obj, .ply, .abs, .abs.gz, .wrl), any unit.");
DEFINE_string(out_mesh, "", "Output mesh path (.obj or .ply); written atomically.");
DEFINE_string(out_dir, "", "Output directory; created when missing.");
DEFINE_double(fps, 25.0,
              "Frame rate of a sequence (frames per second), in (0, 10000]: synth-sequence's "
              "frame times; track's sequence.glb animation.");
DEFINE_uint64(seed, 1, "Random seed (any non-negative integer); the same seed gives the same bytes.");

namespace facefit::app {

std::vector<std::string> SplitList(const std::string& text, const std::string& flag,
                                   const std::vector<std::string>& valid) {
  std::vector<std::string> items;
  std::stringstream stream(text);
  std::string item;
  while (std::getline(stream, item, ',')) {
    if (item.empty()) continue;
    if (!valid.empty() && std::find(valid.begin(), valid.end(), item) == valid.end()) {
      std::string options;
      for (const std::string& v : valid) options += (options.empty() ? "" : "|") + v;
      ThrowExpected(flag, "a comma-separated list of " + options, "'" + item + "'");
    }
    items.push_back(item);
  }
  if (items.empty()) ThrowExpected(flag, "at least one entry", "an empty list");
  return items;
}

std::string DataPathIn(const std::string& dir, const std::string& flag, const std::string& relative) {
  const std::string path = (std::filesystem::path(dir) / relative).string();
  if (!std::filesystem::exists(path)) {
    ThrowExpected(flag, "a folder holding " + relative, "'" + dir + "' without it");
  }
  return path;
}

}  // namespace facefit::app
