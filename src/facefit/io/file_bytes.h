#pragma once
// Whole-file reading for the mesh parsers, with gzip detection, and the number scanner they share.
// Every failure throws InputError naming the file.

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

namespace facefit {

// The bytes of `path`. Throws InputError when it cannot be opened or read.
std::string ReadFileBytes(const std::string& path);

// The bytes of `path`, decompressed when they start with the gzip magic bytes (1f 8b). A path
// ending in ".gz" (any case) whose bytes are not gzip is an InputError, and so is a corrupt or
// truncated gzip stream. Decompressed output is capped at `max_bytes`.
std::string ReadFileMaybeGzip(const std::string& path,
                              std::size_t max_bytes = std::size_t{1} << 32);

// gzip-compressed (RFC 1952) copy of `bytes`.
std::string GzipCompress(std::string_view bytes);

// true when `path` ends with `suffix`, ignoring ASCII case.
bool EndsWithNoCase(const std::string& path, const std::string& suffix);

// `name` (as a mesh file refers to its texture) resolved against the folder of `file`; absolute
// names are returned unchanged.
std::string ResolveBeside(const std::string& file, const std::string& name);

// How a mesh written at `file` should refer to `target`: relative to the folder of `file` when
// possible, else absolute.
std::string RelativeToFolderOf(const std::string& file, const std::string& target);

// Walks whitespace-separated tokens of a text buffer, tracking the 1-based line number for
// messages. `Next` returns false at the end of the buffer.
class TokenScanner {
 public:
  // `first_line` is the line number of text[0] in the file.
  TokenScanner(std::string_view text, std::string file, int first_line = 1)
      : text_(text), file_(std::move(file)), line_(first_line) {}

  bool Next(std::string_view* token);
  // Next token parsed as a finite double / an int; throws InputError ("file:line: expected
  // <what>, found '<token>'" or "... found end of file") otherwise.
  double NextDouble(const char* what);
  long long NextInt(const char* what);
  bool AtEnd();  // Skips whitespace; true when nothing remains.
  void SkipLine();  // Moves past the next line break (the rest of the current line).
  int line() const { return line_; }
  std::string Where() const { return file_ + ":" + std::to_string(line_); }
  const std::string& file() const { return file_; }

 private:
  void SkipSpace();
  std::string_view text_;
  std::string file_;
  std::size_t pos_ = 0;
  int line_;
};

// Parses the whole token as a double / an integer; false when it is not one (or out of range).
// A parsed double may be NaN or infinite; callers check finiteness where they need it.
bool ParseDouble(std::string_view token, double* value);
bool ParseInt(std::string_view token, long long* value);

// `token` shortened for a message (at most 40 characters, non-printable bytes escaped).
std::string Quote(std::string_view token);

}  // namespace facefit
