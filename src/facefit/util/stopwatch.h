#pragma once
// Wall time since construction, for the timing splits the reports and benchmarks print.

#include <chrono>
#include <cmath>
#include <cstdio>
#include <string>

namespace facefit {

class Stopwatch {
 public:
  Stopwatch() : start_(std::chrono::steady_clock::now()) {}
  double Seconds() const {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  }

 private:
  std::chrono::steady_clock::time_point start_;
};

// `seconds` as H:MM:SS (progress lines' ETAs); negative counts as 0.
inline std::string FormatClock(double seconds) {
  const long long s = std::llround(seconds > 0.0 ? seconds : 0.0);
  char text[32];
  std::snprintf(text, sizeof(text), "%lld:%02lld:%02lld", s / 3600, s / 60 % 60, s % 60);
  return text;
}

}  // namespace facefit
