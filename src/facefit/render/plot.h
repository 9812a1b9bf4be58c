#pragma once
// Line plots as SVG text and as raster images from one shared layout: the SICP RMS curve per
// iteration and the fit's RMS per stage (Figure 1 of the paper), or any other y(x) series.

#include <string>
#include <vector>

#include "facefit/io/image.h"
#include "facefit/render/rasterizer.h"

namespace facefit {

// `text` with &, <, > and " escaped for HTML and SVG text and attribute values.
std::string HtmlEscape(const std::string& text);

// The head of facefit's HTML pages (reports, the batch index, the demo index): doctype, UTF-8,
// the title (escaped), the shared style sheet plus `extra_css`, and the opening <body>. End the
// page with HtmlPageEnd().
std::string HtmlPageStart(const std::string& title, const std::string& extra_css = "");
std::string HtmlPageEnd();

struct PlotSeries {
  // Legend entry; empty keeps the series out of the legend. Default empty.
  std::string label;
  // Points (x[i], y[i]); same sizes. Non-finite points (and y <= 0 on a log axis) are skipped.
  std::vector<double> x, y;
  // Line colour; any negative component picks the next colour of a fixed palette. Default auto.
  Rgb color = Rgb(-1, -1, -1);
  // Draw a dot at every point. Default true.
  bool markers = true;
};

struct PlotOptions {
  // Title above the plot and axis labels (include units, e.g. "RMS (mm)"). Default empty.
  std::string title, x_label, y_label;
  // Output size in pixels (the SVG's view box too), each 160..8192. Defaults 640 by 400.
  int width = 640;
  int height = 400;
  // Logarithmic y axis (base 10). Default false.
  bool log_y = false;
  // Linear y axis starts at 0 when every y is >= 0. Default true.
  bool y_from_zero = true;
  // x ticks at integers only (iterations, stages). Default false.
  bool integer_x = false;
  // Integer scale of the raster text (12 * scale pixel lines); the SVG uses 6 * scale pt fonts
  // of the same size. 1..4. Default 2.
  int text_scale = 2;

  void Check() const;
};

// Throws InputError when no series has a drawable point or sizes of x and y differ.
std::string PlotSvg(const std::vector<PlotSeries>& series, const PlotOptions& options);
Image PlotImage(const std::vector<PlotSeries>& series, const PlotOptions& options);

}  // namespace facefit
