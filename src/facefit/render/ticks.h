#pragma once
// Axis ticks at "nice" values (1, 2 or 5 times a power of ten), shared by plots and colour bars.

#include <string>
#include <vector>

namespace facefit {

// Ticks inside [lo, hi] (inclusive, with a tolerance of 1e-9 of the range) spaced by the nice
// step giving closest to `target_count` ticks (>= 2). lo == hi gives {lo}. Sets *step if given.
std::vector<double> NiceTicks(double lo, double hi, int target_count, double* step = nullptr);

// `value` with as many decimals as `step` needs (at most 6), "-0" printed as "0"; scientific
// notation for magnitudes >= 1e6 or steps < 1e-4.
std::string FormatTick(double value, double step);

}  // namespace facefit
