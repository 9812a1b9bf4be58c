#pragma once
// Thin-plate (bending) residual of the variational shell at one vertex i:
//
//   r_i = sqrt(kb / M_ii) (C d)_i = sum_{j in N1(i) + i} sqrt(kb / M_ii) C_ij d_j     (3 residuals)
//
// so sum_i |r_i|^2 = kb sum_i |(C d)_i|^2 / M_ii = kb d' C M^-1 C d, the thin-plate energy
// (Botsch & Sorkine 2008) with C the cotangent matrix and M the lumped mass. Linear in d:
// dr_i / dd_j = sqrt(kb / M_ii) C_ij I3, evaluated analytically (linear_combination_cost.h).
// The functor gets the numbers only: kb, M_ii and row i of C over i's 1-ring and i.

#include <glog/logging.h>

#include <cmath>
#include <vector>

#include "solvers/ceres/linear_combination_cost.h"

namespace facefit {

struct BendCost {
  // kb >= 0; mass: M_ii > 0; cotangent_row: C_ij for the blocks j, in block order (non-empty).
  static ceres::CostFunction* Create(double kb, double mass,
                                     const std::vector<double>& cotangent_row) {
    CHECK_GE(kb, 0.0);
    CHECK_GT(mass, 0.0);
    const double scale = std::sqrt(kb / mass);
    std::vector<double> coefficients(cotangent_row.size());
    for (size_t j = 0; j < cotangent_row.size(); ++j) coefficients[j] = scale * cotangent_row[j];
    return new LinearCombinationCost(coefficients);
  }
};

}  // namespace facefit
