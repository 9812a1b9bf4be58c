#include "facefit/io/file_bytes.h"

#include <zlib.h>

#include <cctype>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <memory>

#include "facefit/util/errors.h"

namespace facefit {

std::string ReadFileBytes(const std::string& path) {
  std::unique_ptr<FILE, int (*)(FILE*)> file(std::fopen(path.c_str(), "rb"), &std::fclose);
  if (!file) throw InputError(path + ": cannot open for reading (" + std::strerror(errno) + ")");
  std::string bytes;
  char buffer[1 << 16];
  size_t n;
  while ((n = std::fread(buffer, 1, sizeof(buffer), file.get())) > 0) bytes.append(buffer, n);
  if (std::ferror(file.get())) throw InputError(path + ": read error");
  return bytes;
}

bool EndsWithNoCase(const std::string& path, const std::string& suffix) {
  if (path.size() < suffix.size()) return false;
  for (size_t i = 0; i < suffix.size(); ++i) {
    const unsigned char a = path[path.size() - suffix.size() + i];
    const unsigned char b = suffix[i];
    if (std::tolower(a) != std::tolower(b)) return false;
  }
  return true;
}

std::string ReadFileMaybeGzip(const std::string& path, std::size_t max_bytes) {
  std::string bytes = ReadFileBytes(path);
  const bool is_gzip = bytes.size() >= 2 && static_cast<unsigned char>(bytes[0]) == 0x1f &&
                       static_cast<unsigned char>(bytes[1]) == 0x8b;
  if (!is_gzip) {
    if (EndsWithNoCase(path, ".gz")) {
      ThrowExpected(path + ":0", "gzip data (magic bytes 1f 8b) for a .gz name",
                    bytes.size() < 2 ? std::string("a file of ") + std::to_string(bytes.size()) +
                                           " bytes"
                                     : "other bytes");
    }
    return bytes;
  }
  z_stream stream{};
  // 16 + MAX_WBITS: gzip wrapper only.
  if (inflateInit2(&stream, 16 + MAX_WBITS) != Z_OK) throw InputError(path + ": zlib init failed");
  std::string out;
  stream.next_in = reinterpret_cast<Bytef*>(bytes.data());
  stream.avail_in = static_cast<uInt>(bytes.size());
  char buffer[1 << 16];
  int status = Z_OK;
  while (status != Z_STREAM_END) {
    stream.next_out = reinterpret_cast<Bytef*>(buffer);
    stream.avail_out = sizeof(buffer);
    status = inflate(&stream, Z_NO_FLUSH);
    if (status == Z_STREAM_END && stream.avail_in > 0 &&
        static_cast<unsigned char>(stream.next_in[0]) == 0x1f) {
      // A concatenated gzip member (as `cat a.gz b.gz` makes): keep going.
      out.append(buffer, sizeof(buffer) - stream.avail_out);
      inflateReset(&stream);
      status = Z_OK;
      continue;
    }
    if (status != Z_OK && status != Z_STREAM_END) {
      const std::string reason = stream.msg ? stream.msg : "truncated stream";
      const size_t offset = stream.total_in;
      inflateEnd(&stream);
      ThrowExpected(path + ": byte " + std::to_string(offset), "a complete gzip stream",
                    "corrupt data (" + reason + ")");
    }
    out.append(buffer, sizeof(buffer) - stream.avail_out);
    if (out.size() > max_bytes) {
      inflateEnd(&stream);
      ThrowExpected(path, "at most " + std::to_string(max_bytes) + " decompressed bytes",
                    "more");
    }
    if (status == Z_OK && stream.avail_in == 0 && stream.avail_out != 0) {
      inflateEnd(&stream);
      ThrowExpected(path + ": byte " + std::to_string(bytes.size()), "a complete gzip stream",
                    "end of file (truncated)");
    }
  }
  inflateEnd(&stream);
  return out;
}

std::string GzipCompress(std::string_view bytes) {
  z_stream stream{};
  if (deflateInit2(&stream, Z_DEFAULT_COMPRESSION, Z_DEFLATED, 16 + MAX_WBITS, 8,
                   Z_DEFAULT_STRATEGY) != Z_OK) {
    throw std::runtime_error("zlib deflateInit2 failed");
  }
  std::string out;
  out.resize(deflateBound(&stream, bytes.size()));
  stream.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(bytes.data()));
  stream.avail_in = static_cast<uInt>(bytes.size());
  stream.next_out = reinterpret_cast<Bytef*>(out.data());
  stream.avail_out = static_cast<uInt>(out.size());
  const int status = deflate(&stream, Z_FINISH);
  deflateEnd(&stream);
  if (status != Z_STREAM_END) throw std::runtime_error("zlib deflate failed");
  out.resize(stream.total_out);
  return out;
}

std::string ResolveBeside(const std::string& file, const std::string& name) {
  namespace fs = std::filesystem;
  const fs::path target(name);
  if (name.empty() || target.is_absolute()) return name;
  return (fs::path(file).parent_path() / target).lexically_normal().string();
}

std::string RelativeToFolderOf(const std::string& file, const std::string& target) {
  namespace fs = std::filesystem;
  if (target.empty()) return target;
  std::error_code error;
  const fs::path folder = fs::absolute(fs::path(file), error).parent_path();
  const fs::path absolute_target = fs::absolute(fs::path(target), error);
  if (error) return target;
  const fs::path relative = absolute_target.lexically_relative(folder);
  return relative.empty() ? absolute_target.string() : relative.generic_string();
}

void TokenScanner::SkipSpace() {
  while (pos_ < text_.size()) {
    const char c = text_[pos_];
    if (c == '\n') {
      ++line_;
    } else if (c != ' ' && c != '\t' && c != '\r' && c != '\f' && c != '\v') {
      break;
    }
    ++pos_;
  }
}

bool TokenScanner::AtEnd() {
  SkipSpace();
  return pos_ >= text_.size();
}

void TokenScanner::SkipLine() {
  while (pos_ < text_.size() && text_[pos_] != '\n') ++pos_;
  if (pos_ < text_.size()) {
    ++pos_;
    ++line_;
  }
}

bool TokenScanner::Next(std::string_view* token) {
  SkipSpace();
  if (pos_ >= text_.size()) return false;
  const size_t start = pos_;
  while (pos_ < text_.size()) {
    const char c = text_[pos_];
    if (c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '\f' || c == '\v') break;
    ++pos_;
  }
  *token = text_.substr(start, pos_ - start);
  return true;
}

double TokenScanner::NextDouble(const char* what) {
  std::string_view token;
  if (!Next(&token)) ThrowExpected(Where(), what, "end of file");
  double value;
  if (!ParseDouble(token, &value) || !std::isfinite(value)) {
    ThrowExpected(Where(), std::string(what) + " (a finite number)", "'" + Quote(token) + "'");
  }
  return value;
}

long long TokenScanner::NextInt(const char* what) {
  std::string_view token;
  if (!Next(&token)) ThrowExpected(Where(), what, "end of file");
  long long value;
  if (!ParseInt(token, &value)) {
    ThrowExpected(Where(), std::string(what) + " (an integer)", "'" + Quote(token) + "'");
  }
  return value;
}

bool ParseDouble(std::string_view token, double* value) {
  const char* begin = token.data();
  const char* end = token.data() + token.size();
  if (begin != end && *begin == '+') ++begin;  // from_chars refuses a leading '+'.
  if (begin == end) return false;
  const auto result = std::from_chars(begin, end, *value);
  if (result.ec == std::errc::result_out_of_range) {
    // Subnormal underflow is fine (value set to ~0); overflow is reported as infinite.
    *value = std::strtod(std::string(begin, end).c_str(), nullptr);
    return result.ptr == end;
  }
  return result.ec == std::errc() && result.ptr == end;
}

bool ParseInt(std::string_view token, long long* value) {
  const char* begin = token.data();
  const char* end = token.data() + token.size();
  if (begin != end && *begin == '+') ++begin;
  if (begin == end) return false;
  const auto result = std::from_chars(begin, end, *value);
  return result.ec == std::errc() && result.ptr == end;
}

std::string Quote(std::string_view token) {
  std::string out;
  for (size_t i = 0; i < token.size() && out.size() < 40; ++i) {
    const unsigned char c = token[i];
    if (std::isprint(c)) {
      out += static_cast<char>(c);
    } else {
      char hex[8];
      std::snprintf(hex, sizeof(hex), "\\x%02x", c);
      out += hex;
    }
  }
  if (out.size() >= 40 && token.size() > 40) out += "...";
  return out;
}

}  // namespace facefit
