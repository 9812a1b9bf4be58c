#pragma once
// Colour maps for per-vertex scalars (distances to the scan, errors against ground truth) and the
// colour bar that goes beside such a picture (Figure 2 of the paper).

#include <Eigen/Core>
#include <string>

#include "facefit/io/image.h"
#include "facefit/mesh/mesh.h"
#include "facefit/render/rasterizer.h"

namespace facefit {

enum class Colormap {
  kViridis,   // Perceptually uniform, dark purple (0) to yellow (1); matplotlib's viridis.
  kTurbo,     // Rainbow-like, dark blue (0) to dark red (1); Google's turbo.
  kCoolWarm,  // Diverging blue (0) - light grey (0.5) - red (1), for signed values.
};

// "viridis", "turbo", "coolwarm"; ParseColormap throws InputError naming `where` otherwise.
std::string ColormapName(Colormap colormap);
Colormap ParseColormap(const std::string& name, const std::string& where = "colormap");

// Colour at t, with t clamped to [0, 1].
Rgb MapColor(Colormap colormap, double t);

// Colour of every value mapped linearly from [lo, hi] to [0, 1] (clamped); non-finite values get
// `missing` (e.g. vertices without a match). #values by 3, usable as Material::vertex_colors.
Points MapValues(const Eigen::VectorXd& values, double lo, double hi, Colormap colormap,
                 const Rgb& missing = Rgb(0.55, 0.55, 0.55));

struct ColorBarOptions {
  // Length of the gradient along the bar, pixels, >= 16. Default 320.
  int length = 320;
  // Thickness of the gradient across the bar, pixels, >= 4. Default 22.
  int thickness = 22;
  // Approximate number of labelled ticks, >= 2. Default 5.
  int num_ticks = 5;
  // Integer text scale (1 = 12 px lines). Default 2.
  int text_scale = 2;
  // Caption printed above the bar, e.g. "distance (mm)". Default empty.
  std::string label;
  // true adds a "> hi" note above the bar, for maps clamped at `hi` (values beyond it exist).
  // Default false.
  bool mark_clamped_top = false;

  void Check() const;
};

// A vertical colour bar: `lo` at the bottom, `hi` at the top, ticks and labels at the right.
// Requires lo < hi (finite).
Image ColorBar(Colormap colormap, double lo, double hi, const ColorBarOptions& options);

}  // namespace facefit
