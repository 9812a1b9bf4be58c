#pragma once
// The `facefit` command dispatch: each apps/cmd_*.cc registers one command with
// FACEFIT_REGISTER_COMMAND; flags are gflags defined in the cmd file (or a shared flags_*.cc file).

#include <functional>
#include <string>
#include <vector>

namespace facefit::app {

struct Command {
  std::string name;     // e.g. "align".
  std::string summary;  // One line for `facefit help`.
  std::string usage;    // Argument synopsis, e.g. "--template=T.obj --scan=S.ply [flags]".
  // Which flags the command takes: an entry ending in ".cc" takes every flag defined in that file
  // of apps/, any other entry names one flag. Flags outside this set are refused on the command
  // line and ignored (with a note under --v=1) when they come from a shared --flagfile preset.
  std::vector<std::string> flags;
  // Runs with the positional (non-flag) arguments; returns the exit code. Throws InputError for
  // bad input (exit 2).
  std::function<int(const std::vector<std::string>& positional)> run;
};

bool RegisterCommand(Command command);
const std::vector<Command>& Commands();

}  // namespace facefit::app

#define FACEFIT_CONCAT_INNER(a, b) a##b
#define FACEFIT_CONCAT(a, b) FACEFIT_CONCAT_INNER(a, b)
#define FACEFIT_REGISTER_COMMAND(...)                                                      \
  static const bool FACEFIT_CONCAT(facefit_registered_command_, __LINE__) =                \
      ::facefit::app::RegisterCommand(::facefit::app::Command{__VA_ARGS__})
