#include "solvers/ceres/loss_registry.h"

#include <algorithm>
#include <cmath>

#include "facefit/util/errors.h"

namespace facefit {

const std::vector<LossEntry>& LossTable() {
#define FACEFIT_LOSS_ENTRY(name, description, factory)                              \
  LossEntry{#name, description, [](double scale) -> ceres::LossFunction* {         \
              (void)scale;                                                          \
              return factory;                                                       \
            }},
  static const std::vector<LossEntry> table = {FACEFIT_LOSS_TABLE(FACEFIT_LOSS_ENTRY)};
#undef FACEFIT_LOSS_ENTRY
  return table;
}

std::vector<std::string> LossNames() {
  std::vector<std::string> names;
  for (const LossEntry& entry : LossTable()) names.emplace_back(entry.name);
  return names;
}

bool IsLossName(const std::string& name) {
  const auto& table = LossTable();
  return std::any_of(table.begin(), table.end(),
                     [&](const LossEntry& entry) { return name == entry.name; });
}

std::unique_ptr<ceres::LossFunction> CreateLoss(const std::string& name, double scale,
                                                const std::string& where) {
  for (const LossEntry& entry : LossTable()) {
    if (name != entry.name) continue;
    if (!(scale > 0.0) || !std::isfinite(scale)) {
      ThrowExpected(where + " scale", "a positive finite number", std::to_string(scale));
    }
    return std::unique_ptr<ceres::LossFunction>(entry.create(scale));
  }
  std::string valid;
  for (const std::string& valid_name : LossNames()) valid += (valid.empty() ? "" : "|") + valid_name;
  ThrowExpected(where, "one of " + valid, "'" + name + "'");
}

double LossWeight(const ceres::LossFunction* loss, double squared_norm) {
  if (loss == nullptr) return 1.0;
  double rho[3];
  loss->Evaluate(squared_norm, rho);
  return rho[1];
}

}  // namespace facefit
