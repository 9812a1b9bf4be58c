#include "facefit/render/ticks.h"

#include <glog/logging.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace facefit {

std::vector<double> NiceTicks(double lo, double hi, int target_count, double* step_out) {
  CHECK(std::isfinite(lo) && std::isfinite(hi)) << lo << " " << hi;
  CHECK_GE(target_count, 2);
  if (hi < lo) std::swap(lo, hi);
  if (hi == lo) {
    if (step_out != nullptr) *step_out = std::abs(lo) > 0 ? std::abs(lo) : 1.0;
    return {lo};
  }
  const double raw = (hi - lo) / (target_count - 1);
  const double power = std::pow(10.0, std::floor(std::log10(raw)));
  double best_step = power;
  double best_error = 1e300;
  for (double m : {1.0, 2.0, 5.0, 10.0}) {
    const double step = m * power;
    const double count = std::floor(hi / step + 1e-9) - std::ceil(lo / step - 1e-9) + 1;
    const double error = std::abs(count - target_count);
    if (error < best_error) {
      best_error = error;
      best_step = step;
    }
  }
  std::vector<double> ticks;
  const double tolerance = 1e-9 * (hi - lo);
  for (double k = std::ceil((lo - tolerance) / best_step); k * best_step <= hi + tolerance; ++k) {
    ticks.push_back(k * best_step);
  }
  if (step_out != nullptr) *step_out = best_step;
  return ticks;
}

std::string FormatTick(double value, double step) {
  char buffer[64];
  if (std::abs(value) < 1e-12 * std::max(1.0, std::abs(step))) value = 0.0;
  if (std::abs(value) >= 1e6 || (step > 0 && step < 1e-4)) {
    std::snprintf(buffer, sizeof(buffer), "%.3g", value);
    return buffer;
  }
  int decimals = 0;
  if (step > 0) decimals = std::clamp(static_cast<int>(std::ceil(-std::log10(step) - 1e-9)), 0, 6);
  std::snprintf(buffer, sizeof(buffer), "%.*f", decimals, value);
  std::string text = buffer;
  if (text == "-0") text = "0";
  return text;
}

}  // namespace facefit
