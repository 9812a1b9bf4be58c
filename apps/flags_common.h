#pragma once
#include <gflags/gflags.h>

#include <string>
#include <vector>

DECLARE_string(template);
DECLARE_string(scan);
DECLARE_string(out_mesh);
DECLARE_string(out_dir);
DECLARE_double(fps);
DECLARE_uint64(seed);

namespace facefit::app {

// The entries of a comma-separated flag value (empty entries skipped). Throws InputError naming
// `flag` for an entry not in `valid` (when `valid` is not empty) or for no entry at all.
std::vector<std::string> SplitList(const std::string& text, const std::string& flag,
                                   const std::vector<std::string>& valid);

// `relative` inside the data folder `dir` given by `flag` (e.g. --bench_fit_data_dir). Throws
// InputError naming the flag when it is not there.
std::string DataPathIn(const std::string& dir, const std::string& flag, const std::string& relative);

}  // namespace facefit::app
