#pragma once
// Text in raster images: stb_easy_font's segment font (ASCII 32..126; other bytes draw as '?'),
// scaled by an integer factor. Line height is 12 * scale pixels; capitals are 7 * scale tall.

#include <string>

#include "facefit/io/image.h"
#include "facefit/render/rasterizer.h"

namespace facefit {

// Width and height in pixels of `text` (which may hold '\n') at `scale` >= 1.
int TextWidth(const std::string& text, int scale = 1);
int TextHeight(const std::string& text, int scale = 1);

// Draws `text` with its top-left corner at pixel (x, y) of an RGB or grey `image`; pixels
// outside the image are skipped.
void DrawText(Image* image, int x, int y, const std::string& text, const Rgb& color,
              int scale = 1);

}  // namespace facefit
