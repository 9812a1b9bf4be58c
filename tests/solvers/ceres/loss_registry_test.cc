#include "solvers/ceres/loss_registry.h"

#include <gtest/gtest.h>

#include <string>

#include "facefit/util/errors.h"

namespace facefit {
namespace {

TEST(LossRegistry, HoldsTheDocumentedLossesInOrder) {
  const std::vector<std::string> expected = {"none",    "huber",  "cauchy",
                                             "soft_l1", "arctan", "tukey"};
  EXPECT_EQ(LossNames(), expected);
}

TEST(LossRegistry, NoneIsPlainLeastSquaresAndOthersAreLosses) {
  EXPECT_EQ(CreateLoss("none", 1.0), nullptr);
  for (const std::string& name : LossNames()) {
    if (name == "none") continue;
    EXPECT_NE(CreateLoss(name, 0.5), nullptr) << name;
  }
}

TEST(LossRegistry, UnknownNameListsTheValidOnes) {
  try {
    CreateLoss("l2", 1.0, "--loss");
    FAIL() << "no InputError";
  } catch (const InputError& error) {
    const std::string message = error.what();
    EXPECT_NE(message.find("--loss"), std::string::npos) << message;
    EXPECT_NE(message.find("none|huber|cauchy|soft_l1|arctan|tukey"), std::string::npos)
        << message;
  }
  EXPECT_THROW(CreateLoss("huber", 0.0), InputError);
  EXPECT_THROW(CreateLoss("huber", -1.0), InputError);
}

TEST(LossRegistry, FlagHelpListsEveryName) {
  const std::string help = kLossFlagHelp.data();
  EXPECT_NE(help.find("Options are: none|huber|cauchy|soft_l1|arctan|tukey"), std::string::npos)
      << help;
  EXPECT_EQ(help.back(), 'y');  // Ends with the last name: no dangling separator.
}

TEST(LossRegistry, EveryLossIsLeastSquaresNearZeroAndBendsAtItsScale) {
  constexpr double kScale = 0.3;
  for (const std::string& name : LossNames()) {
    const auto loss = CreateLoss(name, kScale);
    // rho'(0) = 1: small residuals count as in least squares.
    EXPECT_NEAR(LossWeight(loss.get(), 0.0), 1.0, 1e-12) << name;
    // Residuals well beyond the scale (10 a) are down-weighted by every robust loss.
    const double far = LossWeight(loss.get(), 100.0 * kScale * kScale);
    if (name == "none") {
      EXPECT_EQ(far, 1.0);
    } else {
      EXPECT_LT(far, 0.2) << name;
    }
  }
}

TEST(LossRegistry, WeightIsTheLossDerivative) {
  // Central difference of rho in s; rho is smooth where we probe (away from Huber's/Tukey's knee).
  constexpr double kStep = 1e-6;
  constexpr double kTolerance = 1e-6;  // O(step^2) truncation plus rounding of rho / step.
  for (const std::string& name : LossNames()) {
    const auto loss = CreateLoss(name, 1.0);
    for (const double s : {0.25, 0.5, 2.0, 4.0}) {
      double plus[3], minus[3];
      if (loss == nullptr) {
        plus[0] = s + kStep;
        minus[0] = s - kStep;
      } else {
        loss->Evaluate(s + kStep, plus);
        loss->Evaluate(s - kStep, minus);
      }
      EXPECT_NEAR(LossWeight(loss.get(), s), (plus[0] - minus[0]) / (2.0 * kStep), kTolerance)
          << name << " at s = " << s;
    }
  }
}

}  // namespace
}  // namespace facefit
