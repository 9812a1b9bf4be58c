#include "facefit/pipeline/schedule.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "facefit/util/errors.h"

namespace facefit {
namespace {

std::string Number(double value) {
  std::string text = std::to_string(value);
  text.erase(text.find_last_not_of('0') + 1);
  if (!text.empty() && text.back() == '.') text.pop_back();
  return text;
}

bool IsPositiveFinite(double value) { return value > 0.0 && std::isfinite(value); }

}  // namespace

void ScheduleOptions::Check() const {
  if (!IsPositiveFinite(ks_start)) {
    ThrowExpected("ks_start", "a positive finite number", Number(ks_start));
  }
  if (!IsPositiveFinite(ks_end))
    ThrowExpected("ks_end", "a positive finite number", Number(ks_end));
  if (ks_end > ks_start) {
    ThrowExpected("ks_end", "at most ks_start = " + Number(ks_start) + " (the schedule relaxes)",
                  Number(ks_end));
  }
  const bool no_bending = kb_start == 0.0 && kb_end == 0.0;
  if (!no_bending) {
    if (!IsPositiveFinite(kb_start)) {
      ThrowExpected("kb_start", "a positive finite number (or kb_start = kb_end = 0)",
                    Number(kb_start));
    }
    if (!IsPositiveFinite(kb_end)) {
      ThrowExpected("kb_end", "a positive finite number (or kb_start = kb_end = 0)",
                    Number(kb_end));
    }
    if (kb_end > kb_start) {
      ThrowExpected("kb_end", "at most kb_start = " + Number(kb_start) + " (the schedule relaxes)",
                    Number(kb_end));
    }
  }
  if (!IsPositiveFinite(kc)) ThrowExpected("kc", "a positive finite number", Number(kc));
  if (stages < 1 || stages > 1000) {
    ThrowExpected("stages", "an integer in [1, 1000]", std::to_string(stages));
  }
  if (iterations_per_stage < 1 || iterations_per_stage > 1000) {
    ThrowExpected("iterations_per_stage", "an integer in [1, 1000]",
                  std::to_string(iterations_per_stage));
  }
  if (!(iteration_taper >= 0.0 && iteration_taper < 1.0)) {
    ThrowExpected("iteration_taper", "a number in [0, 1)", Number(iteration_taper));
  }
}

std::vector<StageCoefficients> AnnealingSchedule(const ScheduleOptions& options) {
  options.Check();
  std::vector<StageCoefficients> schedule(options.stages);
  for (int k = 0; k < options.stages; ++k) {
    const double t = options.stages == 1 ? 1.0 : static_cast<double>(k) / (options.stages - 1);
    StageCoefficients& stage = schedule[k];
    stage.ks = options.ks_start * std::pow(options.ks_end / options.ks_start, t);
    stage.kb = options.kb_start == 0.0
                   ? 0.0
                   : options.kb_start * std::pow(options.kb_end / options.kb_start, t);
    stage.kc = options.kc;
    const double share =
        options.stages == 1 ? 1.0 : 1.0 + options.iteration_taper * (1.0 - 2.0 * t);
    stage.iterations =
        std::max(1, static_cast<int>(std::lround(options.iterations_per_stage * share)));
  }
  return schedule;
}

}  // namespace facefit
