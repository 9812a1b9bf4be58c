#include "facefit/render/canvas.h"

#include <glog/logging.h>

#include <algorithm>
#include <cmath>

#include "facefit/render/text.h"

namespace facefit {
namespace {

std::uint8_t ToByte(double value) {
  return static_cast<std::uint8_t>(std::lround(std::clamp(value, 0.0, 1.0) * 255.0));
}

// Blends `color` over pixel (x, y) with coverage `alpha` in [0, 1].
void BlendPixel(Image* image, int x, int y, const Rgb& color, double alpha) {
  if (x < 0 || y < 0 || x >= image->width || y >= image->height || alpha <= 0.0) return;
  std::uint8_t* p = image->at(x, y);
  for (int k = 0; k < 3; ++k) {
    p[k] = ToByte(alpha * color[k] + (1.0 - alpha) * p[k] / 255.0);
  }
}

}  // namespace

Image MakeImage(int width, int height, const Rgb& color) {
  Image image(width, height, 3);
  FillRect(&image, 0, 0, width, height, color);
  return image;
}

void FillRect(Image* image, int x0, int y0, int x1, int y1, const Rgb& color) {
  CHECK(image != nullptr && image->channels == 3);
  const std::uint8_t rgb[3] = {ToByte(color[0]), ToByte(color[1]), ToByte(color[2])};
  for (int y = std::max(0, y0); y < std::min(image->height, y1); ++y) {
    for (int x = std::max(0, x0); x < std::min(image->width, x1); ++x) {
      std::uint8_t* p = image->at(x, y);
      p[0] = rgb[0];
      p[1] = rgb[1];
      p[2] = rgb[2];
    }
  }
}

void DrawLine(Image* image, double x0, double y0, double x1, double y1, const Rgb& color,
              double width) {
  CHECK(image != nullptr && image->channels == 3);
  const double half = 0.5 * width;
  const int bx0 = static_cast<int>(std::floor(std::min(x0, x1) - half - 1));
  const int bx1 = static_cast<int>(std::ceil(std::max(x0, x1) + half + 1));
  const int by0 = static_cast<int>(std::floor(std::min(y0, y1) - half - 1));
  const int by1 = static_cast<int>(std::ceil(std::max(y0, y1) + half + 1));
  const double dx = x1 - x0, dy = y1 - y0;
  const double length2 = dx * dx + dy * dy;
  for (int y = std::max(0, by0); y < std::min(image->height, by1); ++y) {
    for (int x = std::max(0, bx0); x < std::min(image->width, bx1); ++x) {
      const double px = x + 0.5, py = y + 0.5;
      const double t =
          length2 > 0 ? std::clamp(((px - x0) * dx + (py - y0) * dy) / length2, 0.0, 1.0) : 0.0;
      const double distance = std::hypot(px - (x0 + t * dx), py - (y0 + t * dy));
      BlendPixel(image, x, y, color, std::clamp(half + 0.5 - distance, 0.0, 1.0));
    }
  }
}

void DrawDisc(Image* image, double cx, double cy, double radius, const Rgb& color) {
  DrawLine(image, cx, cy, cx, cy, color, 2.0 * radius);
}

void Blit(const Image& source, Image* target, int x, int y) {
  CHECK(target != nullptr && target->channels == 3 && source.channels == 3);
  for (int sy = std::max(0, -y); sy < source.height && y + sy < target->height; ++sy) {
    for (int sx = std::max(0, -x); sx < source.width && x + sx < target->width; ++sx) {
      const std::uint8_t* s = source.at(sx, sy);
      std::uint8_t* t = target->at(x + sx, y + sy);
      t[0] = s[0];
      t[1] = s[1];
      t[2] = s[2];
    }
  }
}

Image Tile(const std::vector<Image>& images, int columns, int gap, const Rgb& background) {
  CHECK(!images.empty());
  const int n = static_cast<int>(images.size());
  const int cols = columns <= 0 ? n : std::min(columns, n);
  const int rows = (n + cols - 1) / cols;
  int cell_w = 0, cell_h = 0;
  for (const Image& image : images) {
    cell_w = std::max(cell_w, image.width);
    cell_h = std::max(cell_h, image.height);
  }
  Image out = MakeImage(cols * cell_w + (cols + 1) * gap, rows * cell_h + (rows + 1) * gap, background);
  for (int i = 0; i < n; ++i) {
    const int r = i / cols, c = i % cols;
    const int x = gap + c * (cell_w + gap) + (cell_w - images[i].width) / 2;
    const int y = gap + r * (cell_h + gap) + (cell_h - images[i].height) / 2;
    Blit(images[i], &out, x, y);
  }
  return out;
}

Image HStack(const std::vector<Image>& images, int gap, const Rgb& background) {
  CHECK(!images.empty());
  int width = gap, height = 0;
  for (const Image& image : images) {
    width += image.width + gap;
    height = std::max(height, image.height);
  }
  Image out = MakeImage(width, height + 2 * gap, background);
  int x = gap;
  for (const Image& image : images) {
    Blit(image, &out, x, gap + (height - image.height) / 2);
    x += image.width + gap;
  }
  return out;
}

Image WithTitle(const Image& image, const std::string& title, int text_scale) {
  // Smaller text rather than a title cut off at the picture's edges.
  while (text_scale > 1 && TextWidth(title, text_scale) + 4 > image.width) --text_scale;
  const int band = TextHeight(title, text_scale) + 4 * text_scale;
  Image out = MakeImage(image.width, image.height + band, Rgb(1, 1, 1));
  DrawText(&out, std::max(0, (image.width - TextWidth(title, text_scale)) / 2), 3 * text_scale,
           title, Rgb(0, 0, 0), text_scale);
  Blit(image, &out, 0, band);
  return out;
}

Image MakeCheckerboard(int size, int squares, const Rgb& a, const Rgb& b) {
  CHECK_GT(size, 0);
  CHECK_GT(squares, 0);
  Image image(size, size, 3);
  for (int y = 0; y < size; ++y) {
    for (int x = 0; x < size; ++x) {
      const bool first = ((x * squares / size) + (y * squares / size)) % 2 == 0;
      const Rgb& c = first ? a : b;
      std::uint8_t* p = image.at(x, y);
      for (int k = 0; k < 3; ++k) p[k] = ToByte(c[k]);
    }
  }
  return image;
}

}  // namespace facefit
