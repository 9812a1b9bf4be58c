#include "apps/run_self.h"

#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <stdexcept>

#include "facefit/util/stopwatch.h"

namespace facefit::app {

double RunSelf(const std::vector<std::vector<std::string>>& runs, int jobs,
               const std::string& log) {
  const Stopwatch clock;
  size_t next = 0;
  int running = 0;
  std::fflush(stdout);
  while (next < runs.size() || running > 0) {
    while (running < jobs && next < runs.size()) {
      const std::vector<std::string>& arguments = runs[next++];
      const pid_t pid = fork();
      if (pid < 0) throw std::runtime_error("fork failed");
      if (pid == 0) {
        std::FILE* out = std::freopen(log.c_str(), "a", stdout);
        if (out != nullptr) dup2(fileno(stdout), STDERR_FILENO);
        std::vector<char*> argv;
        const std::string self = std::filesystem::read_symlink("/proc/self/exe").string();
        argv.push_back(const_cast<char*>(self.c_str()));
        for (const std::string& a : arguments) argv.push_back(const_cast<char*>(a.c_str()));
        argv.push_back(nullptr);
        execv(self.c_str(), argv.data());
        _exit(127);
      }
      ++running;
    }
    int status = 0;
    if (wait(&status) < 0) throw std::runtime_error("wait failed");
    --running;
    // Exit 3 is batch's "some scans suspect"; the timing stands.
    if (!WIFEXITED(status) || (WEXITSTATUS(status) != 0 && WEXITSTATUS(status) != 3)) {
      throw std::runtime_error("a facefit run failed; its output is in " + log);
    }
  }
  return clock.Seconds();
}

}  // namespace facefit::app
