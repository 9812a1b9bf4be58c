// facefit: command dispatch, flag parsing and the exit-code contract
// (0 success, 2 bad input or flags, 1 internal failure).

#include <gflags/gflags.h>
#include <glog/logging.h>
#include <malloc.h>
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <set>

#include "apps/command.h"
#include "facefit/util/errors.h"

namespace facefit::app {
namespace {

std::vector<Command>& Registry() {
  static std::vector<Command> registry;
  return registry;
}

std::string Basename(const std::string& path) {
  return std::filesystem::path(path).filename().string();
}

bool IsAppFlag(const gflags::CommandLineFlagInfo& flag) {
  const std::string dir = std::filesystem::path(flag.filename).parent_path().filename().string();
  return dir == "apps";
}

bool CommandTakesFlag(const Command& command, const gflags::CommandLineFlagInfo& flag) {
  if (!IsAppFlag(flag)) return true;  // gflags' and glog's own flags (--flagfile, --v, ...).
  const std::string file = Basename(flag.filename);
  return std::any_of(command.flags.begin(), command.flags.end(),
                     [&](const std::string& entry) { return entry == file || entry == flag.name; });
}

void PrintCommandList() {
  std::cout << "facefit: template fitting of 3D face scans (SICP alignment, thin-shell fit).\n\n"
               "Usage: facefit COMMAND [flags]\n       facefit COMMAND --help\n\nCommands:\n";
  std::vector<Command> sorted = Registry();
  std::sort(sorted.begin(), sorted.end(),
            [](const Command& a, const Command& b) { return a.name < b.name; });
  for (const Command& command : sorted) {
    std::cout << "  " << command.name << std::string(16 - std::min<size_t>(15, command.name.size()), ' ')
              << command.summary << "\n";
  }
  std::cout << "\nEvery command takes --flagfile=configs/NAME.flags and --v=1 (full solver "
               "reports).\nExit codes: 0 success, 2 bad input or flags, 1 internal failure.\n";
}

void PrintCommandHelp(const Command& command) {
  std::cout << "facefit " << command.name << ": " << command.summary << "\n\nUsage: facefit "
            << command.name << " " << command.usage << "\n\nFlags:\n";
  std::vector<gflags::CommandLineFlagInfo> flags;
  gflags::GetAllFlags(&flags);
  for (const auto& flag : flags) {
    if (!IsAppFlag(flag) || !CommandTakesFlag(command, flag)) continue;
    std::cout << "  --" << flag.name << " (" << flag.type << ", default "
              << (flag.default_value.empty() ? "\"\"" : flag.default_value) << ")\n      "
              << flag.description << "\n";
  }
  std::cout << "\nCommon: --flagfile=FILE (a preset from configs/), --v=1 (verbose reports).\n";
}

// Throws InputError naming file and line for a flag name no command defines.
void CheckFlagfileNames(const std::string& path) {
  std::ifstream in(path);
  std::string line;
  for (int number = 1; std::getline(in, line); ++number) {
    const size_t start = line.find_first_not_of(" \t");
    if (start == std::string::npos || line[start] != '-') continue;
    std::string name = line.substr(line.find_first_not_of('-', start));
    name = name.substr(0, name.find_first_of("= \t\r"));
    gflags::CommandLineFlagInfo info;
    const bool known = gflags::GetCommandLineFlagInfo(name.c_str(), &info) ||
                       (name.rfind("no", 0) == 0 &&
                        gflags::GetCommandLineFlagInfo(name.substr(2).c_str(), &info));
    if (!known) {
      throw InputError(path + ":" + std::to_string(number) + ": unknown flag --" + name);
    }
  }
}

// Parses `--name=value`, `--name value`, `--flag`, `--noflag` and `--flagfile=F`. gflags' own
// parser exits with code 1 on a bad flag; we need one message and code 2.
std::vector<std::string> ParseFlags(const Command& command, const std::vector<std::string>& args,
                                    const char* program, bool* wants_help) {
  std::vector<std::string> positional;
  for (size_t i = 0; i < args.size(); ++i) {
    const std::string& arg = args[i];
    if (arg == "--") {
      positional.insert(positional.end(), args.begin() + i + 1, args.end());
      break;
    }
    if (arg.size() < 2 || arg[0] != '-') {
      positional.push_back(arg);
      continue;
    }
    std::string body = arg.substr(arg[1] == '-' ? 2 : 1);
    std::string name = body, value;
    bool has_value = false;
    if (const size_t eq = body.find('='); eq != std::string::npos) {
      name = body.substr(0, eq);
      value = body.substr(eq + 1);
      has_value = true;
    }
    if (name == "help" || name == "helpfull" || name == "h") {
      *wants_help = true;
      continue;
    }
    gflags::CommandLineFlagInfo info;
    if (!gflags::GetCommandLineFlagInfo(name.c_str(), &info)) {
      if (!has_value && name.rfind("no", 0) == 0 &&
          gflags::GetCommandLineFlagInfo(name.substr(2).c_str(), &info) && info.type == "bool") {
        name = name.substr(2);
        value = "false";
        has_value = true;
      } else {
        throw InputError("--" + name + ": unknown flag for 'facefit " + command.name +
                         "' (see facefit " + command.name + " --help)");
      }
    }
    if (!CommandTakesFlag(command, info)) {
      throw InputError("--" + name + ": not a flag of 'facefit " + command.name + "' (see facefit " +
                       command.name + " --help)");
    }
    if (!has_value) {
      if (info.type == "bool") {
        value = "true";
      } else if (i + 1 < args.size()) {
        value = args[++i];
      } else {
        ThrowExpected("--" + name, "a " + info.type + " value", "nothing");
      }
    }
    if (name == "flagfile") {
      if (!std::filesystem::is_regular_file(value)) {
        ThrowExpected("--flagfile", "a readable flags file", "'" + value + "' (no such file)");
      }
      // Flags of other commands in a shared preset are fine; unknown names are not (gflags
      // itself skips them silently).
      CheckFlagfileNames(value);
      if (!gflags::ReadFromFlagsFile(value, program, /*errors_are_fatal=*/false)) {
        throw InputError(value + ": bad flags file (gflags' message above names the line)");
      }
      continue;
    }
    const std::string result = gflags::SetCommandLineOption(name.c_str(), value.c_str());
    if (result.empty()) {
      ThrowExpected("--" + name, "a valid " + info.type + " value (" + info.description + ")",
                    "'" + value + "'");
    }
  }
  return positional;
}

// A fit touches ~180 MB of fresh memory, and on 4 KB pages that is ~42k page faults: 0.3 s of
// kernel time in a 1.3 s `facefit fit` of a 100k-point scan (the benchmarks, warmed up, do not
// see it). glibc's malloc asks for transparent huge pages when its tunable glibc.malloc.hugetlb
// is 1 (11k faults, ~0.15 s less wall time), but reads tunables only when a process starts, so
// when the kernel grants huge pages on request ("madvise" mode) the program starts itself again
// with it. A user's own GLIBC_TUNABLES (e.g. glibc.malloc.hugetlb=0) is left alone.
void RestartWithHugePages(char** argv) {
  if (std::getenv("GLIBC_TUNABLES") != nullptr) return;
  std::ifstream mode("/sys/kernel/mm/transparent_hugepage/enabled");
  std::string modes;
  std::getline(mode, modes);
  if (modes.find("[madvise]") == std::string::npos) return;  // "always" has them; "never" not.
  setenv("GLIBC_TUNABLES", "glibc.malloc.hugetlb=1", /*overwrite=*/1);
  execv("/proc/self/exe", argv);
  unsetenv("GLIBC_TUNABLES");  // No /proc: carry on with small pages.
}

}  // namespace

bool RegisterCommand(Command command) {
  Registry().push_back(std::move(command));
  return true;
}

const std::vector<Command>& Commands() { return Registry(); }

}  // namespace facefit::app

int main(int argc, char** argv) {
  using namespace facefit::app;
  RestartWithHugePages(argv);
  google::InitGoogleLogging(argv[0]);
  FLAGS_logtostderr = true;
  // A fit allocates and frees megabyte buffers every iteration (factorisations, pair arrays).
  // glibc would hand each back to the kernel and page-fault it in again, which cost 15 % of the
  // speed benchmark's solve time; keeping them in the heap for reuse does not.
  mallopt(M_MMAP_THRESHOLD, 32 << 20);  // glibc's largest threshold on 64-bit.
  mallopt(M_TRIM_THRESHOLD, 256 << 20);
  if (argc < 2 || std::string(argv[1]) == "help" || std::string(argv[1]) == "--help" ||
      std::string(argv[1]) == "-h") {
    if (argc >= 3) {
      for (const Command& command : Commands()) {
        if (command.name == argv[2]) {
          PrintCommandHelp(command);
          return 0;
        }
      }
    }
    PrintCommandList();
    return argc < 2 ? 2 : 0;
  }
  const std::string name = argv[1];
  const Command* command = nullptr;
  for (const Command& candidate : Commands()) {
    if (candidate.name == name) command = &candidate;
  }
  if (command == nullptr) {
    std::cerr << "facefit: unknown command '" << name << "' (see facefit help)\n";
    return 2;
  }
  try {
    bool wants_help = false;
    const std::vector<std::string> positional = ParseFlags(
        *command, std::vector<std::string>(argv + 2, argv + argc), argv[0], &wants_help);
    if (wants_help) {
      PrintCommandHelp(*command);
      return 0;
    }
    const char* tunables = std::getenv("GLIBC_TUNABLES");
    VLOG(1) << "GLIBC_TUNABLES=" << (tunables != nullptr ? tunables : "(unset)");
    return command->run(positional);
  } catch (const facefit::InputError& error) {
    std::cerr << "facefit " << name << ": error: " << error.what() << "\n";
    return 2;
  } catch (const std::exception& error) {
    std::cerr << "facefit " << name << ": internal error: " << error.what() << "\n";
    return 1;
  }
}
