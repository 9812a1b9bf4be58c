#include "facefit/render/plot.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include "facefit/render/canvas.h"
#include "facefit/render/text.h"
#include "facefit/render/ticks.h"
#include "facefit/util/errors.h"

namespace facefit {

void PlotOptions::Check() const {
  if (width < 160 || width > 8192) ThrowExpected("PlotOptions.width", "160..8192", std::to_string(width));
  if (height < 160 || height > 8192) {
    ThrowExpected("PlotOptions.height", "160..8192", std::to_string(height));
  }
  if (text_scale < 1 || text_scale > 4) {
    ThrowExpected("PlotOptions.text_scale", "1..4", std::to_string(text_scale));
  }
}

std::string HtmlPageStart(const std::string& title, const std::string& extra_css) {
  return "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>" +
         HtmlEscape(title) +
         "</title>\n<style>\n"
         "body{font-family:sans-serif;margin:1.5em;color:#222;max-width:1600px}\n"
         "h1{margin-bottom:0.2em}h2{border-bottom:1px solid #ccc;padding-bottom:0.2em;"
         "margin-top:1.6em}\n"
         "table{border-collapse:collapse;margin:0.5em 0 1em 0}th,td{border:1px solid #ddd;"
         "padding:3px 8px;text-align:left;font-size:0.92em}\n"
         "th{background:#f4f4f4}figure{margin:0.8em 0 1.4em 0}figcaption{color:#444;"
         "max-width:70em}\n"
         ".row{display:flex;flex-wrap:wrap;gap:6px;align-items:center}.row img{max-width:100%;"
         "border:1px solid #eee}\n"
         "nav a{margin-right:1em}code{background:#f4f4f4;padding:0 3px}\n" +
         extra_css + (extra_css.empty() ? "" : "\n") + "</style>\n</head>\n<body>\n";
}

std::string HtmlPageEnd() { return "</body>\n</html>\n"; }

std::string HtmlEscape(const std::string& text) {
  std::string out;
  for (char c : text) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      default: out += c;
    }
  }
  return out;
}

namespace {

Rgb PaletteColor(int index) {
  static const Rgb palette[] = {Rgb(0.122, 0.467, 0.706), Rgb(1.000, 0.498, 0.055),
                                Rgb(0.173, 0.627, 0.173), Rgb(0.839, 0.153, 0.157),
                                Rgb(0.580, 0.404, 0.741), Rgb(0.549, 0.337, 0.294)};
  return palette[index % 6];
}

struct Tick {
  double position;  // In axis units (log10 y on a log axis).
  std::string label;
};

// Everything both back ends draw, in output pixels.
struct Layout {
  double left = 0, right = 0, top = 0, bottom = 0;  // Plot area.
  double x_lo = 0, x_hi = 1, y_lo = 0, y_hi = 1;    // Axis ranges (y in log10 when log_y).
  std::vector<Tick> x_ticks, y_ticks;
  std::vector<std::vector<Eigen::Vector2d>> polylines;  // Per series, pixel points.
  std::vector<Rgb> colors;
  std::vector<std::string> legend;  // Per series; empty = not listed.
  double legend_top = 0;            // y of the first legend row (top or bottom right corner).
  int text_scale = 2;

  double X(double x) const { return left + (x - x_lo) / (x_hi - x_lo) * (right - left); }
  double Y(double y) const { return bottom - (y - y_lo) / (y_hi - y_lo) * (bottom - top); }
};

std::vector<Tick> LinearTicks(double lo, double hi, int target, bool integers) {
  double step = 1.0;
  std::vector<double> values = NiceTicks(lo, hi, target, &step);
  if (integers && step < 1.0) {
    values.clear();
    for (double v = std::ceil(lo); v <= hi; v += 1.0) values.push_back(v);
    step = 1.0;
  }
  std::vector<Tick> ticks;
  for (double v : values) ticks.push_back({v, FormatTick(v, step)});
  return ticks;
}

std::vector<Tick> LogTicks(double lo, double hi) {
  std::vector<Tick> ticks;
  const bool few_decades = hi - lo < 2.5;
  for (double e = std::floor(lo); e <= std::ceil(hi); e += 1.0) {
    for (double m : {1.0, 2.0, 5.0}) {
      if (m != 1.0 && !few_decades) continue;
      const double position = e + std::log10(m);
      if (position < lo - 1e-9 || position > hi + 1e-9) continue;
      std::ostringstream label;
      label << m * std::pow(10.0, e);
      ticks.push_back({position, label.str()});
    }
  }
  return ticks;
}

Layout MakeLayout(const std::vector<PlotSeries>& series, const PlotOptions& options) {
  options.Check();
  Layout layout;
  layout.text_scale = options.text_scale;
  const int s = options.text_scale;
  double x_lo = std::numeric_limits<double>::infinity(), x_hi = -x_lo;
  double y_lo = x_lo, y_hi = -x_lo;
  bool all_nonnegative = true;
  int points = 0;
  for (size_t i = 0; i < series.size(); ++i) {
    if (series[i].x.size() != series[i].y.size()) {
      ThrowExpected("plot series " + std::to_string(i) + " '" + series[i].label + "'",
                    std::to_string(series[i].x.size()) + " y values",
                    std::to_string(series[i].y.size()));
    }
    for (size_t k = 0; k < series[i].x.size(); ++k) {
      double y = series[i].y[k];
      if (!std::isfinite(series[i].x[k]) || !std::isfinite(y)) continue;
      if (options.log_y) {
        if (y <= 0) continue;
        y = std::log10(y);
      }
      all_nonnegative = all_nonnegative && series[i].y[k] >= 0;
      x_lo = std::min(x_lo, series[i].x[k]);
      x_hi = std::max(x_hi, series[i].x[k]);
      y_lo = std::min(y_lo, y);
      y_hi = std::max(y_hi, y);
      ++points;
    }
  }
  if (points == 0) ThrowExpected("plot '" + options.title + "'", "at least one finite point", "none");
  if (!options.log_y && options.y_from_zero && all_nonnegative) y_lo = 0.0;
  if (x_hi == x_lo) {
    x_lo -= 0.5 * std::max(1.0, std::abs(x_lo));
    x_hi += 0.5 * std::max(1.0, std::abs(x_hi));
  }
  if (y_hi == y_lo) {
    const double pad = options.log_y ? 0.5 : 0.5 * std::max(std::abs(y_hi), 1e-12);
    y_lo = (!options.log_y && options.y_from_zero && y_lo == 0.0) ? 0.0 : y_lo - pad;
    y_hi += pad;
  } else {
    const double pad = 0.05 * (y_hi - y_lo);
    if (!(!options.log_y && options.y_from_zero && y_lo == 0.0)) y_lo -= pad;
    y_hi += pad;
  }
  layout.x_lo = x_lo;
  layout.x_hi = x_hi;
  layout.y_lo = y_lo;
  layout.y_hi = y_hi;
  layout.x_ticks = LinearTicks(x_lo, x_hi, 6, options.integer_x);
  layout.y_ticks = options.log_y ? LogTicks(y_lo, y_hi) : LinearTicks(y_lo, y_hi, 6, false);

  int y_label_width = 0;
  for (const Tick& tick : layout.y_ticks) y_label_width = std::max(y_label_width, TextWidth(tick.label, s));
  const int line = TextHeight("0", s);
  layout.left = 6 * s + (options.y_label.empty() ? 0 : line + 2 * s) + y_label_width + 4 * s;
  layout.right = options.width - 10 * s;
  layout.top = 6 * s + (options.title.empty() ? 0 : line + 2 * s);
  layout.bottom = options.height - (4 * s + line + (options.x_label.empty() ? 0 : line + 2 * s));

  int palette_index = 0;
  for (const PlotSeries& one : series) {
    std::vector<Eigen::Vector2d> polyline;
    for (size_t k = 0; k < one.x.size(); ++k) {
      double y = one.y[k];
      if (!std::isfinite(one.x[k]) || !std::isfinite(y) || (options.log_y && y <= 0)) continue;
      if (options.log_y) y = std::log10(y);
      polyline.emplace_back(layout.X(one.x[k]), layout.Y(y));
    }
    layout.polylines.push_back(polyline);
    layout.colors.push_back(one.color.minCoeff() < 0 ? PaletteColor(palette_index++) : one.color);
    layout.legend.push_back(one.label);
  }
  // A legend only when it tells series apart; in the top-right corner unless the curves pass
  // there, else the bottom-right one.
  int labelled = 0;
  int legend_width = 0;
  for (const std::string& label : layout.legend) {
    labelled += !label.empty();
    legend_width = std::max(legend_width, TextWidth(label, s) + 22 * s);
  }
  if (labelled < 2) {
    for (std::string& label : layout.legend) label.clear();
  }
  const double legend_height = 12.0 * s * labelled + 4 * s;
  auto crowded = [&](double top) {
    for (const auto& polyline : layout.polylines) {
      for (const Eigen::Vector2d& p : polyline) {
        if (p.x() >= layout.right - 8 * s - legend_width && p.y() >= top - 6 * s && p.y() <= top + legend_height) return true;
      }
    }
    return false;
  };
  layout.legend_top = layout.top + 8 * s;
  const double bottom_top = layout.bottom - 4 * s - legend_height;
  if (crowded(layout.legend_top) && !crowded(bottom_top)) layout.legend_top = bottom_top;
  return layout;
}

std::string SvgColor(const Rgb& c) {
  char buffer[16];
  std::snprintf(buffer, sizeof(buffer), "#%02x%02x%02x", static_cast<int>(std::lround(c[0] * 255)),
                static_cast<int>(std::lround(c[1] * 255)), static_cast<int>(std::lround(c[2] * 255)));
  return buffer;
}

}  // namespace

std::string PlotSvg(const std::vector<PlotSeries>& series, const PlotOptions& options) {
  const Layout l = MakeLayout(series, options);
  const int s = l.text_scale;
  const int font = 10 * s;  // Pixel size of the raster font's 12 px line box at this scale.
  std::ostringstream svg;
  svg.precision(6);
  svg << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << options.width << "\" height=\""
      << options.height << "\" viewBox=\"0 0 " << options.width << " " << options.height
      << "\" font-family=\"sans-serif\" font-size=\"" << font << "\">\n";
  svg << "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n";
  for (const Tick& tick : l.y_ticks) {
    const double y = l.Y(tick.position);
    svg << "<line x1=\"" << l.left << "\" y1=\"" << y << "\" x2=\"" << l.right << "\" y2=\"" << y
        << "\" stroke=\"#e0e0e0\"/>\n<text x=\"" << l.left - 3 * s << "\" y=\"" << y + 0.35 * font
        << "\" text-anchor=\"end\">" << HtmlEscape(tick.label) << "</text>\n";
  }
  for (const Tick& tick : l.x_ticks) {
    const double x = l.X(tick.position);
    svg << "<line x1=\"" << x << "\" y1=\"" << l.bottom << "\" x2=\"" << x << "\" y2=\""
        << l.bottom + 2 * s << "\" stroke=\"black\"/>\n<text x=\"" << x << "\" y=\""
        << l.bottom + 3 * s + font << "\" text-anchor=\"middle\">" << HtmlEscape(tick.label)
        << "</text>\n";
  }
  svg << "<rect x=\"" << l.left << "\" y=\"" << l.top << "\" width=\"" << l.right - l.left
      << "\" height=\"" << l.bottom - l.top << "\" fill=\"none\" stroke=\"black\"/>\n";
  for (size_t i = 0; i < l.polylines.size(); ++i) {
    const std::string color = SvgColor(l.colors[i]);
    svg << "<polyline fill=\"none\" stroke=\"" << color << "\" stroke-width=\"" << s
        << "\" points=\"";
    for (const Eigen::Vector2d& p : l.polylines[i]) svg << p.x() << "," << p.y() << " ";
    svg << "\"/>\n";
    if (series[i].markers) {
      for (const Eigen::Vector2d& p : l.polylines[i]) {
        svg << "<circle cx=\"" << p.x() << "\" cy=\"" << p.y() << "\" r=\"" << 1.5 * s
            << "\" fill=\"" << color << "\"/>\n";
      }
    }
  }
  int legend_row = 0;
  for (size_t i = 0; i < l.legend.size(); ++i) {
    if (l.legend[i].empty()) continue;
    const double y = l.legend_top + legend_row++ * 12 * s;
    const double x = l.right - 8 * s - 0.6 * font * l.legend[i].size() - 14 * s;
    svg << "<line x1=\"" << x << "\" y1=\"" << y << "\" x2=\"" << x + 10 * s << "\" y2=\"" << y
        << "\" stroke=\"" << SvgColor(l.colors[i]) << "\" stroke-width=\"" << s
        << "\"/>\n<text x=\"" << x + 13 * s << "\" y=\"" << y + 0.35 * font << "\">"
        << HtmlEscape(l.legend[i]) << "</text>\n";
  }
  if (!options.title.empty()) {
    svg << "<text x=\"" << options.width / 2 << "\" y=\"" << 6 * s + font
        << "\" text-anchor=\"middle\" font-weight=\"bold\">" << HtmlEscape(options.title) << "</text>\n";
  }
  if (!options.x_label.empty()) {
    svg << "<text x=\"" << 0.5 * (l.left + l.right) << "\" y=\"" << options.height - 4 * s
        << "\" text-anchor=\"middle\">" << HtmlEscape(options.x_label) << "</text>\n";
  }
  if (!options.y_label.empty()) {
    const double cy = 0.5 * (l.top + l.bottom);
    svg << "<text x=\"" << 6 * s + font << "\" y=\"" << cy << "\" text-anchor=\"middle\" "
        << "transform=\"rotate(-90 " << 6 * s + font << " " << cy << ")\">"
        << HtmlEscape(options.y_label) << "</text>\n";
  }
  svg << "</svg>\n";
  return svg.str();
}

Image PlotImage(const std::vector<PlotSeries>& series, const PlotOptions& options) {
  const Layout l = MakeLayout(series, options);
  const int s = l.text_scale;
  const Rgb black(0, 0, 0), grid(0.88, 0.88, 0.88);
  Image image = MakeImage(options.width, options.height, Rgb(1, 1, 1));
  const int left = static_cast<int>(std::lround(l.left)), right = static_cast<int>(std::lround(l.right));
  const int top = static_cast<int>(std::lround(l.top)), bottom = static_cast<int>(std::lround(l.bottom));
  for (const Tick& tick : l.y_ticks) {
    const int y = static_cast<int>(std::lround(l.Y(tick.position)));
    FillRect(&image, left, y, right, y + 1, grid);
    DrawText(&image, left - 3 * s - TextWidth(tick.label, s), y - 4 * s, tick.label, black, s);
  }
  for (const Tick& tick : l.x_ticks) {
    const int x = static_cast<int>(std::lround(l.X(tick.position)));
    FillRect(&image, x, bottom, x + 1, bottom + 2 * s, black);
    DrawText(&image, x - TextWidth(tick.label, s) / 2, bottom + 3 * s, tick.label, black, s);
  }
  FillRect(&image, left, top, right + 1, top + 1, black);
  FillRect(&image, left, bottom, right + 1, bottom + 1, black);
  FillRect(&image, left, top, left + 1, bottom + 1, black);
  FillRect(&image, right, top, right + 1, bottom + 1, black);
  for (size_t i = 0; i < l.polylines.size(); ++i) {
    const auto& points = l.polylines[i];
    for (size_t k = 1; k < points.size(); ++k) {
      DrawLine(&image, points[k - 1].x(), points[k - 1].y(), points[k].x(), points[k].y(),
               l.colors[i], s);
    }
    if (series[i].markers || points.size() == 1) {
      for (const Eigen::Vector2d& p : points) DrawDisc(&image, p.x(), p.y(), 1.5 * s, l.colors[i]);
    }
  }
  int legend_row = 0;
  for (size_t i = 0; i < l.legend.size(); ++i) {
    if (l.legend[i].empty()) continue;
    const int y = static_cast<int>(std::lround(l.legend_top)) + legend_row++ * 12 * s;
    const int x = right - 8 * s - TextWidth(l.legend[i], s) - 14 * s;
    DrawLine(&image, x, y, x + 10 * s, y, l.colors[i], s);
    DrawText(&image, x + 13 * s, y - 4 * s, l.legend[i], black, s);
  }
  if (!options.title.empty()) {
    DrawText(&image, (options.width - TextWidth(options.title, s)) / 2, 6 * s, options.title, black, s);
  }
  if (!options.x_label.empty()) {
    DrawText(&image, static_cast<int>(0.5 * (l.left + l.right)) - TextWidth(options.x_label, s) / 2,
             options.height - 4 * s - TextHeight(options.x_label, s) + 2 * s, options.x_label, black, s);
  }
  if (!options.y_label.empty()) {
    // The raster font has no rotation: draw the label on a strip and rotate it by 90 degrees.
    const int w = TextWidth(options.y_label, s), h = TextHeight(options.y_label, s);
    Image strip = MakeImage(w, h, Rgb(1, 1, 1));
    DrawText(&strip, 0, 0, options.y_label, black, s);
    Image rotated(h, w, 3);
    for (int y = 0; y < h; ++y) {
      for (int x = 0; x < w; ++x) {
        std::copy(strip.at(x, y), strip.at(x, y) + 3, rotated.at(y, w - 1 - x));
      }
    }
    Blit(rotated, &image, 6 * s, static_cast<int>(0.5 * (l.top + l.bottom)) - w / 2);
  }
  return image;
}

}  // namespace facefit
