#include "facefit/util/atomic_file.h"

#include <unistd.h>

#include <atomic>
#include <cstdio>
#include <filesystem>
#include <system_error>

#include "facefit/util/errors.h"

namespace facefit {
namespace fs = std::filesystem;

namespace {
std::atomic<int> temp_counter{0};
}  // namespace

AtomicOutputFile::AtomicOutputFile(const std::string& path, bool binary) : path_(path) {
  temp_path_ = path + ".tmp-" + std::to_string(::getpid()) + "-" + std::to_string(temp_counter++);
  stream_.open(temp_path_, binary ? std::ios::out | std::ios::binary : std::ios::out);
  if (!stream_) {
    throw InputError(path + ": cannot write (directory missing or not writable)");
  }
}

AtomicOutputFile::~AtomicOutputFile() {
  if (!committed_) {
    stream_.close();
    std::remove(temp_path_.c_str());
  }
}

void AtomicOutputFile::Commit() {
  stream_.flush();
  const bool ok = static_cast<bool>(stream_);
  stream_.close();
  if (!ok || stream_.fail()) {
    throw InputError(path_ + ": write failed (disk full or not writable)");
  }
  if (std::rename(temp_path_.c_str(), path_.c_str()) != 0) {
    throw InputError(path_ + ": cannot rename the finished temporary file onto it");
  }
  committed_ = true;
}

void WriteFileAtomically(const std::string& path, const std::string& contents, bool binary) {
  AtomicOutputFile out(path, binary);
  out.stream() << contents;
  out.Commit();
}

void CheckOutputIsNotInput(const std::string& output, const std::vector<std::string>& inputs) {
  std::error_code ec;
  for (const std::string& input : inputs) {
    if (input.empty()) continue;
    bool same = fs::path(output).lexically_normal() == fs::path(input).lexically_normal();
    if (!same && fs::exists(output, ec) && fs::exists(input, ec)) {
      same = fs::equivalent(output, input, ec);
    }
    if (same) {
      throw InputError(output + ": output path is also an input; refusing to overwrite an input");
    }
  }
}

void CheckOutputFolderExists(const std::string& output) {
  const fs::path folder = fs::path(output).parent_path();
  std::error_code ec;
  if (!folder.empty() && !fs::is_directory(folder, ec)) {
    throw InputError(output + ": cannot write (folder '" + folder.string() + "' does not exist)");
  }
}

void MakeDirectories(const std::string& dir) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec || !fs::is_directory(dir)) {
    throw InputError(dir + ": cannot create directory (" + ec.message() + ")");
  }
}

}  // namespace facefit
