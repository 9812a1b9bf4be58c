#pragma once
// The one table of robust losses, by name. Everything else is derived from it: CreateLoss(),
// LossNames(), the --loss flag's list of valid values (at compile time), and the IRLS weight the
// closed-form solvers use (rho'(s) from the same ceres::LossFunction, no second table).
//
// To add a loss, add ONE line to FACEFIT_LOSS_TABLE below:
//     X(my_loss, "what rho(s) is", new MyLoss(scale))
// `scale` is the residual size where the loss starts to bend (the --loss_scale value); the
// expression may be any ceres::LossFunction* (or nullptr for plain least squares). The name must
// be a C identifier: it becomes a --loss value as written.
//
// Ceres' convention: a residual vector r contributes rho(s) / 2 with s = |r|^2; rho(s) = s is
// plain least squares. All losses below are parameterised so that `scale` is a residual length
// `a` (ceres::ArctanLoss takes a squared residual, hence scale * scale there).

#include <ceres/loss_function.h>

#include <array>
#include <cstddef>
#include <memory>
#include <string>
#include <vector>

// X(name, description, factory expression of `scale`).
#define FACEFIT_LOSS_TABLE(X)                                                                   \
  X(none, "plain least squares: rho(s) = s", nullptr)                                            \
  X(huber, "rho(s) = s for |r| <= a, 2 a |r| - a^2 beyond", new ceres::HuberLoss(scale))         \
  X(cauchy, "rho(s) = a^2 log(1 + s / a^2)", new ceres::CauchyLoss(scale))                       \
  X(soft_l1, "rho(s) = 2 a^2 (sqrt(1 + s / a^2) - 1)", new ceres::SoftLOneLoss(scale))           \
  X(arctan, "rho(s) = a^2 atan(s / a^2)", new ceres::ArctanLoss(scale * scale))                  \
  X(tukey, "rho(s) = a^2 / 3 (1 - (1 - s / a^2)^3) for |r| <= a, a^2 / 3 beyond (weight 0)",     \
    new ceres::TukeyLoss(scale))

namespace facefit {

struct LossEntry {
  const char* name;
  const char* description;
  // Returns a new loss (caller owns it), or nullptr for plain least squares. `scale` > 0.
  ceres::LossFunction* (*create)(double scale);
};

// The table, in FACEFIT_LOSS_TABLE order.
const std::vector<LossEntry>& LossTable();

// Every valid name, in table order ("none" first).
std::vector<std::string> LossNames();

// The loss called `name` with parameter `scale` (a residual length, > 0); nullptr for "none".
// Throws InputError naming `where` (e.g. "--loss") and the valid names when `name` is unknown or
// `scale` is not a positive finite number.
std::unique_ptr<ceres::LossFunction> CreateLoss(const std::string& name, double scale,
                                                const std::string& where = "loss");

// true when `name` is in the table.
bool IsLossName(const std::string& name);

// IRLS weight of a residual with squared norm `squared_norm`: rho'(squared_norm) from
// loss->Evaluate, or 1 for plain least squares (loss == nullptr). Reweighting every pair by it and
// solving the weighted least-squares problem again has the same fixed points as minimising
// sum rho(s_i) directly, which is how the closed-form solvers take any loss of the table.
double LossWeight(const ceres::LossFunction* loss, double squared_norm);

namespace internal {
// Concatenates `prefix` with `list` minus its first character, at compile time.
template <std::size_t N, std::size_t M>
constexpr std::array<char, N + M - 2> JoinDroppingFirst(const char (&prefix)[N],
                                                        const char (&list)[M]) {
  std::array<char, N + M - 2> out{};
  for (std::size_t i = 0; i + 1 < N; ++i) out[i] = prefix[i];
  for (std::size_t j = 1; j < M; ++j) out[N - 1 + j - 1] = list[j];
  return out;
}
}  // namespace internal

#define FACEFIT_LOSS_BAR_NAME(name, description, factory) "|" #name
// The --loss flag's help, listing every name of the table: "... Options are: none|huber|...".
inline constexpr auto kLossFlagHelp = internal::JoinDroppingFirst(
    "Robust loss on every alignment (and fit) residual; --loss_scale sets where it bends. "
    "Options are: ",
    FACEFIT_LOSS_TABLE(FACEFIT_LOSS_BAR_NAME));
#undef FACEFIT_LOSS_BAR_NAME

}  // namespace facefit
