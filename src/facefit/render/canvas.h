#pragma once
// 2D drawing on RGB images for figures: rectangles, anti-aliased lines and discs, blits, grids of
// pictures with titles, and the checkerboard texture of Figure 3. Coordinates are pixels with
// (0, 0) the top-left corner of the top-left pixel.

#include <string>
#include <vector>

#include "facefit/io/image.h"
#include "facefit/render/rasterizer.h"

namespace facefit {

// A 3-channel image filled with `color`.
Image MakeImage(int width, int height, const Rgb& color);

// Fills pixels x0 <= x < x1, y0 <= y < y1 (clipped to the image).
void FillRect(Image* image, int x0, int y0, int x1, int y1, const Rgb& color);

// A segment `width` pixels thick with anti-aliased edges (coverage from the distance of each
// pixel centre to the segment).
void DrawLine(Image* image, double x0, double y0, double x1, double y1, const Rgb& color,
              double width = 1.0);

// A filled anti-aliased disc.
void DrawDisc(Image* image, double cx, double cy, double radius, const Rgb& color);

// Copies `source` into `target` with its top-left corner at (x, y), clipped. Both 3-channel.
void Blit(const Image& source, Image* target, int x, int y);

// `images` laid out left to right, `columns` per row (0 = all in one row), `gap` pixels between
// and around them; cells are as large as the largest image, images centred in them.
Image Tile(const std::vector<Image>& images, int columns, int gap, const Rgb& background);

// `images` side by side at their own sizes, vertically centred, `gap` pixels between and around.
Image HStack(const std::vector<Image>& images, int gap, const Rgb& background);

// `image` with a band above holding `title` centred, in black at `text_scale` (or smaller, down to
// 1, when the title would not fit the width).
Image WithTitle(const Image& image, const std::string& title, int text_scale = 2);

// A `size` by `size` RGB texture of `squares` by `squares` alternating cells, `a` at the
// top-left cell.
Image MakeCheckerboard(int size, int squares, const Rgb& a, const Rgb& b);

}  // namespace facefit
