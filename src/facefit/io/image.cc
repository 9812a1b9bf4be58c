#include "facefit/io/image.h"

#include <glog/logging.h>
#include <stb_image.h>
#include <stb_image_write.h>

#include <climits>

#include "facefit/io/file_bytes.h"
#include "facefit/util/atomic_file.h"
#include "facefit/util/errors.h"

namespace facefit {
namespace {

// Debian 12's stb (git 2022-09-08) mishandles two kinds of corrupt JPEG: a DHT segment whose 16
// code counts sum to more than 256 makes it write past its Huffman table (stb_image 2.28 added
// the check), and a scan that uses a Huffman table no DHT defined makes it decode with the
// uninitialised table, indexing arrays with garbage. So the segments are checked first, wherever
// stb could reach them: stb skips a segment by its length, skips stray bytes between markers,
// and takes any 0xFF xx (xx not 0) inside entropy-coded data as a marker; scanning every 0xFF
// outside skipped segments covers all three. Like stb, a table is read even where it runs past
// its segment or the file (missing bytes read as 0). Returns what is wrong, or "".
std::string UnsafeJpegReason(const std::string& bytes) {
  const size_t size = bytes.size();
  const auto byte = [&](size_t i) -> size_t {
    return i < size ? static_cast<unsigned char>(bytes[i]) : 0;
  };
  // stb takes fill bytes before the start-of-image marker too (FF FF D8 is a JPEG).
  size_t pos = 0;
  if (byte(pos++) != 0xFF) return "";
  while (pos < size && byte(pos) == 0xFF) ++pos;
  if (byte(pos++) != 0xD8) return "";
  bool progressive = false;
  bool defined[2][4] = {};  // [DC, AC][table id]
  while (pos < size) {
    if (byte(pos) != 0xFF) {
      ++pos;
      continue;
    }
    while (pos < size && byte(pos) == 0xFF) ++pos;  // Fill bytes.
    if (pos >= size) break;
    const size_t marker = byte(pos++);
    // Stuffed zero, TEM, restart, SOI and EOI carry no length.
    if (marker == 0x00 || marker == 0x01 || (marker >= 0xD0 && marker <= 0xD9)) continue;
    const size_t length = (byte(pos) << 8) | byte(pos + 1);
    if (marker == 0xC2) progressive = true;
    if (marker == 0xC4) {
      for (size_t table = pos + 2; table < pos + length && table < size;) {
        const size_t kind = byte(table) >> 4, id = byte(table) & 15;
        if (kind > 1 || id > 3) break;  // stb refuses the file.
        size_t codes = 0;
        for (size_t i = 1; i <= 16; ++i) codes += byte(table + i);
        if (codes > 256) return "a Huffman table of " + std::to_string(codes) + " codes";
        defined[kind][id] = true;
        table += 17 + codes;
      }
    }
    if (marker == 0xDA) {
      // Components (id, DC table << 4 | AC table), then spectral start, end and approximation.
      const size_t components = byte(pos + 2);
      const size_t after = pos + 3 + 2 * components;
      const size_t spectral_start = byte(after), approximation_high = byte(after + 2) >> 4;
      // Baseline scans use both tables; a progressive scan the DC table for a first DC pass
      // and the AC table for an AC pass.
      const bool uses_dc = !progressive || (spectral_start == 0 && approximation_high == 0);
      const bool uses_ac = !progressive || spectral_start > 0;
      for (size_t k = 0; k < components; ++k) {
        const size_t dc = byte(pos + 4 + 2 * k) >> 4, ac = byte(pos + 4 + 2 * k) & 15;
        if ((uses_dc && dc <= 3 && !defined[0][dc]) || (uses_ac && ac <= 3 && !defined[1][ac])) {
          return "a scan using an undefined Huffman table";
        }
      }
    }
    pos += length < 2 ? 2 : length;
  }
  return "";
}

// The same stb reads a binary PNM's width, height and maxval into an int without an overflow
// check (undefined behaviour past 2^31 - 1; stb_image 2.28 refuses those). Its header reading is
// repeated here: "P5" or "P6", then three numbers, each after whitespace and '#' comments.
bool HasOverflowingPnmNumber(const std::string& bytes) {
  const size_t size = bytes.size();
  if (size < 2 || bytes[0] != 'P' || (bytes[1] != '5' && bytes[1] != '6')) return false;
  const auto space = [](char c) {
    return c == ' ' || c == '\t' || c == '\n' || c == '\v' || c == '\f' || c == '\r';
  };
  size_t pos = 2;
  for (int number = 0; number < 3; ++number) {
    while (pos < size && (space(bytes[pos]) || bytes[pos] == '#')) {
      while (pos < size && space(bytes[pos])) ++pos;
      if (pos < size && bytes[pos] == '#') {
        while (pos < size && bytes[pos] != '\n' && bytes[pos] != '\r') ++pos;
      }
    }
    long long value = 0;
    for (; pos < size && bytes[pos] >= '0' && bytes[pos] <= '9'; ++pos) {
      value = value * 10 + (bytes[pos] - '0');
      if (value > INT_MAX) return true;
    }
  }
  return false;
}

// stb allocates a PNG chunk's declared length before reading it: 73 bytes claiming a 1.6 GB
// IDAT chunk cost a 1.6 GB allocation. A chunk longer than the rest of the file cannot be read
// anyway, so that is refused first.
bool HasPngChunkPastTheEnd(const std::string& bytes) {
  static constexpr char kSignature[] = "\x89PNG\r\n\x1a\n";
  if (bytes.compare(0, 8, kSignature, 8) != 0) return false;
  const auto byte = [&](size_t i) -> size_t { return static_cast<unsigned char>(bytes[i]); };
  for (size_t pos = 8; pos + 8 <= bytes.size();) {
    const size_t length = byte(pos) << 24 | byte(pos + 1) << 16 | byte(pos + 2) << 8 | byte(pos + 3);
    if (length > bytes.size() - (pos + 8)) return true;
    if (bytes.compare(pos + 4, 4, "IEND") == 0) break;
    pos += 12 + length;  // Length, type, data, CRC.
  }
  return false;
}

// The file's bytes, refused when stb cannot take them safely.
std::string ReadImageBytes(const std::string& path) {
  std::string bytes = ReadFileBytes(path);
  if (bytes.size() > static_cast<size_t>(INT_MAX)) {
    ThrowExpected(path, "an image file of at most " + std::to_string(INT_MAX) + " bytes",
                  std::to_string(bytes.size()) + " bytes");
  }
  const std::string jpeg_problem = UnsafeJpegReason(bytes);
  if (!jpeg_problem.empty()) {
    ThrowExpected(path, "a JPEG whose Huffman tables are defined before use, of at most 256 codes",
                  jpeg_problem + " (corrupt JPEG)");
  }
  if (HasPngChunkPastTheEnd(bytes)) {
    ThrowExpected(path, "PNG chunks within the file", "a chunk longer than the rest of the file");
  }
  if (HasOverflowingPnmNumber(bytes)) {
    ThrowExpected(path, "PNM header numbers of at most " + std::to_string(INT_MAX),
                  "a larger one (corrupt header)");
  }
  return bytes;
}

// stb's reason for a failed decode; it leaves the reason empty for some corrupt files.
std::string StbReason() {
  const char* reason = stbi_failure_reason();
  return reason != nullptr && reason[0] != '\0' ? reason : "corrupt or unsupported data";
}

const stbi_uc* Data(const std::string& bytes) {
  return reinterpret_cast<const stbi_uc*>(bytes.data());
}

}  // namespace

Image ReadImage(const std::string& path) {
  const std::string bytes = ReadImageBytes(path);
  const int size = static_cast<int>(bytes.size());
  int width = 0, height = 0, channels = 0;
  // The header alone first, so a corrupt size is refused before stb allocates for it.
  if (stbi_info_from_memory(Data(bytes), size, &width, &height, &channels) == 0) {
    throw InputError(path + ": cannot read image (" + StbReason() + ")");
  }
  // stb's PNM header reader takes a non-digit where the width belongs as a width of 0.
  if (width <= 0 || height <= 0) {
    ThrowExpected(path, "an image of at least 1 x 1 pixels",
                  std::to_string(width) + " x " + std::to_string(height) + " in its header");
  }
  if (static_cast<long long>(width) * height > kMaxImagePixels) {
    ThrowExpected(path, "an image of at most " + std::to_string(kMaxImagePixels) + " pixels",
                  std::to_string(width) + " x " + std::to_string(height) + " in its header");
  }
  std::uint8_t* data = stbi_load_from_memory(Data(bytes), size, &width, &height, &channels, 0);
  if (data == nullptr) {
    throw InputError(path + ": cannot read image (" + StbReason() + ")");
  }
  Image image;
  image.width = width;
  image.height = height;
  image.channels = channels;
  image.pixels.assign(data, data + static_cast<size_t>(width) * height * channels);
  stbi_image_free(data);
  return image;
}

bool ReadImageInfo(const std::string& path, int* width, int* height, int* channels) {
  try {
    const std::string bytes = ReadImageBytes(path);
    return stbi_info_from_memory(Data(bytes), static_cast<int>(bytes.size()), width, height,
                                 channels) != 0;
  } catch (const InputError&) {
    return false;
  }
}

namespace {

// stb's write callback: appends to the std::vector<std::uint8_t> behind `context`.
void AppendBytes(void* context, void* data, int size) {
  auto* out = static_cast<std::vector<std::uint8_t>*>(context);
  const auto* begin = static_cast<const std::uint8_t*>(data);
  out->insert(out->end(), begin, begin + size);
}

}  // namespace

std::vector<std::uint8_t> EncodePng(const Image& image) {
  CHECK(!image.empty());
  CHECK_EQ(image.pixels.size(), static_cast<size_t>(image.width) * image.height * image.channels);
  std::vector<std::uint8_t> bytes;
  const int ok =
      stbi_write_png_to_func(AppendBytes, &bytes, image.width, image.height, image.channels,
                             image.pixels.data(), image.width * image.channels);
  CHECK(ok) << "stb failed to encode a PNG";
  return bytes;
}

std::vector<std::uint8_t> EncodeJpeg(const Image& image, int quality) {
  CHECK(!image.empty());
  CHECK(quality >= 1 && quality <= 100) << quality;
  CHECK_EQ(image.pixels.size(), static_cast<size_t>(image.width) * image.height * image.channels);
  std::vector<std::uint8_t> bytes;
  // stb's JPEG writer takes 1 to 4 channels and ignores alpha.
  const int ok = stbi_write_jpg_to_func(AppendBytes, &bytes, image.width, image.height,
                                        image.channels, image.pixels.data(), quality);
  CHECK(ok) << "stb failed to encode a JPEG";
  return bytes;
}

void WritePng(const std::string& path, const Image& image) {
  const std::vector<std::uint8_t> bytes = EncodePng(image);
  WriteFileAtomically(path, std::string(bytes.begin(), bytes.end()), /*binary=*/true);
}

}  // namespace facefit
