#pragma once
// Runs of this facefit executable as child processes, for the benchmarks that compare whole
// command runs (bench-batch) or need the synthetic data commands (bench-track).

#include <string>
#include <vector>

namespace facefit::app {

// Runs `facefit <arguments>` for every entry of `runs`, `jobs` at a time, their output appended
// to `log`. Exit codes 0 and 3 (batch's "some scans suspect") pass; any other throws
// std::runtime_error naming `log`. Returns the wall seconds.
double RunSelf(const std::vector<std::vector<std::string>>& runs, int jobs, const std::string& log);

}  // namespace facefit::app
