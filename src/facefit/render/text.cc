#include "facefit/render/text.h"

#include <glog/logging.h>

#include <algorithm>
#include <cmath>
#include <vector>

#if defined(__GNUC__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wunused-function"
#endif
#include <stb_easy_font.h>
#if defined(__GNUC__)
#pragma GCC diagnostic pop
#endif

namespace facefit {
namespace {

// stb_easy_font indexes a table by (c - 32) and has glyphs for 32..126 only.
std::string Printable(const std::string& text) {
  std::string out = text;
  for (char& c : out) {
    const unsigned char u = static_cast<unsigned char>(c);
    if (c != '\n' && (u < 32 || u > 126)) c = '?';
  }
  return out;
}

}  // namespace

int TextWidth(const std::string& text, int scale) {
  std::string printable = Printable(text);
  return stb_easy_font_width(printable.data()) * scale;
}

int TextHeight(const std::string& text, int scale) {
  const int lines = 1 + static_cast<int>(std::count(text.begin(), text.end(), '\n'));
  return 12 * lines * scale;
}

void DrawText(Image* image, int x, int y, const std::string& text, const Rgb& color, int scale) {
  CHECK(image != nullptr);
  CHECK_GE(scale, 1);
  std::string printable = Printable(text);
  // ~270 bytes per character on average (stb's estimate); allow the worst glyph's 64 * 16.
  std::vector<char> buffer(1024 * (printable.size() + 1));
  const int quads = stb_easy_font_print(0, 0, printable.data(), nullptr, buffer.data(),
                                        static_cast<int>(buffer.size()));
  std::uint8_t rgb[3];
  for (int k = 0; k < 3; ++k) {
    rgb[k] = static_cast<std::uint8_t>(std::lround(std::clamp(color[k], 0.0, 1.0) * 255));
  }
  const std::uint8_t grey = static_cast<std::uint8_t>((rgb[0] + rgb[1] + rgb[2]) / 3);
  for (int q = 0; q < quads; ++q) {
    // Each quad is 4 vertices of 16 bytes (x, y, z floats, colour); corners 0 and 2 are opposite.
    const float* v0 = reinterpret_cast<const float*>(buffer.data() + q * 64);
    const float* v2 = reinterpret_cast<const float*>(buffer.data() + q * 64 + 32);
    const int x0 = x + static_cast<int>(std::lround(v0[0])) * scale;
    const int y0 = y + static_cast<int>(std::lround(v0[1])) * scale;
    const int x1 = x + static_cast<int>(std::lround(v2[0])) * scale;
    const int y1 = y + static_cast<int>(std::lround(v2[1])) * scale;
    for (int py = std::max(0, y0); py < std::min(image->height, y1); ++py) {
      for (int px = std::max(0, x0); px < std::min(image->width, x1); ++px) {
        std::uint8_t* p = image->at(px, py);
        if (image->channels >= 3) {
          p[0] = rgb[0];
          p[1] = rgb[1];
          p[2] = rgb[2];
        } else {
          p[0] = grey;
        }
      }
    }
  }
}

}  // namespace facefit
