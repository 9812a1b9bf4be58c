#include "facefit/render/colormap.h"

#include <glog/logging.h>

#include <algorithm>
#include <cmath>

#include "facefit/render/canvas.h"
#include "facefit/render/text.h"
#include "facefit/render/ticks.h"
#include "facefit/util/errors.h"

namespace facefit {
namespace {

// Degree-6 least-squares fit of matplotlib's viridis table (Matt Zucker, CC0); within ~1/255.
Rgb Viridis(double t) {
  static const double c[7][3] = {
      {0.2777273272234177, 0.005407344544966578, 0.3340998053353061},
      {0.1050930431085774, 1.404613529898575, 1.384590162594685},
      {-0.3308618287255563, 0.214847559468213, 0.09509516302823659},
      {-4.634230498983486, -5.799100973351585, -19.33244095627987},
      {6.228269936347081, 14.17993336680509, 56.69055260068105},
      {4.776384997670288, -13.74514537774601, -65.35303263337234},
      {-5.435455855934631, 4.645852612178535, 26.3124352495832}};
  Rgb out;
  for (int k = 0; k < 3; ++k) {
    double v = c[6][k];
    for (int i = 5; i >= 0; --i) v = v * t + c[i][k];
    out[k] = v;
  }
  return out;
}

// Google's turbo (Anton Mikhailov, Apache-2.0): every 8th entry of its 256-entry sRGB table plus
// the last, interpolated linearly (the table is smooth; the error stays below 1/255 of a step).
Rgb Turbo(double t) {
  static const double table[33][3] = {
      {0.18995, 0.07176, 0.23217}, {0.22500, 0.16354, 0.45096}, {0.25107, 0.25237, 0.63374},
      {0.26816, 0.33825, 0.78050}, {0.27628, 0.42118, 0.89123}, {0.27543, 0.50115, 0.96594},
      {0.25862, 0.57958, 0.99876}, {0.21382, 0.65886, 0.97959}, {0.15844, 0.73551, 0.92305},
      {0.11167, 0.80569, 0.84525}, {0.09267, 0.86554, 0.76230}, {0.12014, 0.91193, 0.68660},
      {0.19659, 0.94901, 0.59466}, {0.30513, 0.97697, 0.48987}, {0.42778, 0.99419, 0.38575},
      {0.54658, 0.99907, 0.29581}, {0.64362, 0.98999, 0.23356}, {0.72596, 0.96470, 0.20640},
      {0.80473, 0.92452, 0.20459}, {0.87530, 0.87267, 0.21555}, {0.93301, 0.81236, 0.22667},
      {0.97323, 0.74682, 0.22536}, {0.99314, 0.67408, 0.20348}, {0.99593, 0.58703, 0.16899},
      {0.98360, 0.49291, 0.12849}, {0.95801, 0.39958, 0.08831}, {0.92105, 0.31489, 0.05475},
      {0.87422, 0.24526, 0.03297}, {0.81608, 0.18462, 0.01809}, {0.74617, 0.13098, 0.00851},
      {0.66449, 0.08436, 0.00424}, {0.57103, 0.04474, 0.00529}, {0.47960, 0.01583, 0.01055}};
  // Entry k < 32 is table index 8k of 255; entry 32 is index 255.
  const double index = t * 255.0;
  const int k = std::min(31, static_cast<int>(index / 8.0));
  const double k_index = 8.0 * k, next_index = k == 31 ? 255.0 : 8.0 * (k + 1);
  const double f = std::clamp((index - k_index) / (next_index - k_index), 0.0, 1.0);
  Rgb out;
  for (int c = 0; c < 3; ++c) out[c] = (1 - f) * table[k][c] + f * table[k + 1][c];
  return out;
}

// Piecewise-linear through the end and middle colours of Moreland's cool-warm map.
Rgb CoolWarm(double t) {
  const Rgb cool(0.230, 0.299, 0.754), mid(0.865, 0.865, 0.865), warm(0.706, 0.016, 0.150);
  return t < 0.5 ? Rgb(cool + (mid - cool) * (2 * t)) : Rgb(mid + (warm - mid) * (2 * t - 1));
}

}  // namespace

std::string ColormapName(Colormap colormap) {
  switch (colormap) {
    case Colormap::kViridis: return "viridis";
    case Colormap::kTurbo: return "turbo";
    case Colormap::kCoolWarm: return "coolwarm";
  }
  return "viridis";
}

Colormap ParseColormap(const std::string& name, const std::string& where) {
  for (Colormap c : {Colormap::kViridis, Colormap::kTurbo, Colormap::kCoolWarm}) {
    if (ColormapName(c) == name) return c;
  }
  ThrowExpected(where, "one of viridis|turbo|coolwarm", "'" + name + "'");
}

Rgb MapColor(Colormap colormap, double t) {
  t = std::isfinite(t) ? std::clamp(t, 0.0, 1.0) : 0.0;
  Rgb color = Rgb::Zero();
  switch (colormap) {
    case Colormap::kViridis: color = Viridis(t); break;
    case Colormap::kTurbo: color = Turbo(t); break;
    case Colormap::kCoolWarm: color = CoolWarm(t); break;
  }
  return color.cwiseMax(0.0).cwiseMin(1.0);
}

Points MapValues(const Eigen::VectorXd& values, double lo, double hi, Colormap colormap,
                 const Rgb& missing) {
  CHECK(std::isfinite(lo) && std::isfinite(hi)) << lo << " " << hi;
  Points colors(values.size(), 3);
  const double range = hi - lo;
  for (Eigen::Index i = 0; i < values.size(); ++i) {
    const double v = values[i];
    const double t = range > 0 ? (v - lo) / range : 0.0;
    colors.row(i) = (std::isfinite(v) ? MapColor(colormap, t) : missing).transpose();
  }
  return colors;
}

void ColorBarOptions::Check() const {
  if (length < 16) ThrowExpected("ColorBarOptions.length", ">= 16", std::to_string(length));
  if (thickness < 4) ThrowExpected("ColorBarOptions.thickness", ">= 4", std::to_string(thickness));
  if (num_ticks < 2) ThrowExpected("ColorBarOptions.num_ticks", ">= 2", std::to_string(num_ticks));
  if (text_scale < 1 || text_scale > 8) {
    ThrowExpected("ColorBarOptions.text_scale", "1..8", std::to_string(text_scale));
  }
}

Image ColorBar(Colormap colormap, double lo, double hi, const ColorBarOptions& options) {
  options.Check();
  CHECK(std::isfinite(lo) && std::isfinite(hi) && lo < hi) << lo << " " << hi;
  const int s = options.text_scale;
  double step = 1.0;
  const std::vector<double> ticks = NiceTicks(lo, hi, options.num_ticks, &step);
  std::vector<std::string> labels;
  int label_width = 0;
  for (size_t i = 0; i < ticks.size(); ++i) {
    std::string label = FormatTick(ticks[i], step);
    labels.push_back(label);
    label_width = std::max(label_width, TextWidth(label, s));
  }
  // One more decimal than the ticks: hi itself is rarely a tick.
  const std::string top_note = options.mark_clamped_top ? "> " + FormatTick(hi, step / 10) : "";
  const int pad = 6 * s;
  const int label_band = options.label.empty() ? 0 : TextHeight(options.label, s) + 2 * s;
  const int note_band = top_note.empty() ? 0 : TextHeight(top_note, s) + s;
  const int bar_x = pad, bar_y = pad + label_band + note_band;
  const int width = std::max({bar_x + options.thickness + 5 * s + label_width + pad,
                              pad + TextWidth(options.label, s) + pad,
                              pad + TextWidth(top_note, s) + pad});
  const int height = bar_y + options.length + pad + 6 * s;
  Image image = MakeImage(width, height, Rgb(1, 1, 1));
  if (!options.label.empty()) DrawText(&image, pad, pad, options.label, Rgb(0, 0, 0), s);
  if (!top_note.empty()) DrawText(&image, bar_x, pad + label_band, top_note, Rgb(0.3, 0.3, 0.3), s);
  for (int y = 0; y < options.length; ++y) {
    const double t = 1.0 - (y + 0.5) / options.length;  // hi at the top.
    FillRect(&image, bar_x, bar_y + y, bar_x + options.thickness, bar_y + y + 1,
             MapColor(colormap, t));
  }
  const Rgb black(0, 0, 0);
  for (size_t i = 0; i < ticks.size(); ++i) {
    const double t = (ticks[i] - lo) / (hi - lo);
    const int y = bar_y + static_cast<int>(std::lround((1.0 - t) * (options.length - 1)));
    // A short tick, then the label after a clear gap (so the tick does not read as a minus).
    FillRect(&image, bar_x + options.thickness, y, bar_x + options.thickness + 2 * s, y + 1, black);
    DrawText(&image, bar_x + options.thickness + 5 * s, y - 4 * s, labels[i], black, s);
  }
  return image;
}

}  // namespace facefit
