#pragma once
// 8-bit images through stb (PNG, JPEG, BMP, PPM/PGM, TGA read; PNG written).

#include <cstdint>
#include <string>
#include <vector>

namespace facefit {

struct Image {
  int width = 0;
  int height = 0;
  int channels = 0;                 // 1 grey, 3 RGB, 4 RGBA.
  std::vector<std::uint8_t> pixels;  // Row-major from the top row, channels interleaved.

  Image() = default;
  Image(int width, int height, int channels, std::uint8_t fill = 0)
      : width(width), height(height), channels(channels),
        pixels(static_cast<size_t>(width) * height * channels, fill) {}
  bool empty() const { return pixels.empty(); }
  std::uint8_t* at(int x, int y) { return &pixels[(static_cast<size_t>(y) * width + x) * channels]; }
  const std::uint8_t* at(int x, int y) const {
    return &pixels[(static_cast<size_t>(y) * width + x) * channels];
  }
};

// Images with more pixels than this are refused before decoding: a corrupt header (63 bytes of a
// TGA claiming 25963 x 13322 pixels) would otherwise allocate gigabytes and decode for minutes.
// 2^27 pixels is 16384 x 8192, above any face texture or scanner photo.
constexpr long long kMaxImagePixels = 1LL << 27;

// Reads any format stb knows; throws InputError naming the file and stb's reason, or the size
// when it exceeds kMaxImagePixels.
Image ReadImage(const std::string& path);

// Image dimensions without decoding; false when the file is not a readable image.
bool ReadImageInfo(const std::string& path, int* width, int* height, int* channels);

// Writes a PNG atomically. Throws InputError when the path cannot be written.
void WritePng(const std::string& path, const Image& image);

// PNG bytes in memory (for embedding or tests).
std::vector<std::uint8_t> EncodePng(const Image& image);

// JPEG bytes in memory at `quality` (1..100), for photos embedded in a page (the 3D view's
// textures), where PNG would be several times larger. Alpha is dropped.
std::vector<std::uint8_t> EncodeJpeg(const Image& image, int quality);

}  // namespace facefit
