#pragma once
// Outputs are written to a temporary name beside the target and renamed when complete, so a
// failure or a kill mid-write never leaves a half file under the final name.

#include <fstream>
#include <string>
#include <vector>

namespace facefit {

class AtomicOutputFile {
 public:
  // Opens "<path>.tmp-<pid>-<n>" for writing. Throws InputError when the directory is not writable.
  explicit AtomicOutputFile(const std::string& path, bool binary = false);
  // Removes the temporary file unless Commit() succeeded.
  ~AtomicOutputFile();
  AtomicOutputFile(const AtomicOutputFile&) = delete;
  AtomicOutputFile& operator=(const AtomicOutputFile&) = delete;

  std::ostream& stream() { return stream_; }
  // Flushes, closes and renames onto the final path. Throws InputError on any I/O failure.
  void Commit();

 private:
  std::string path_;
  std::string temp_path_;
  std::ofstream stream_;
  bool committed_ = false;
};

// Writes `contents` to `path` through AtomicOutputFile.
void WriteFileAtomically(const std::string& path, const std::string& contents,
                         bool binary = false);

// Throws InputError when `output` names the same file as any of `inputs` (inputs are never
// overwritten). Compares canonical paths when the files exist, spelled paths otherwise.
void CheckOutputIsNotInput(const std::string& output, const std::vector<std::string>& inputs);

// Throws InputError when the folder `output` would be written into does not exist, so a command
// refuses before its work rather than after it.
void CheckOutputFolderExists(const std::string& output);

// Creates `dir` and its parents; throws InputError when that fails.
void MakeDirectories(const std::string& dir);

}  // namespace facefit
