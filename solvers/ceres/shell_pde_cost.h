#pragma once
// The paper's shell residual (eq. 5) at one vertex i:
//
//   r_i = ((-ks L + kb L^2) d)_i = sum_{j in N2(i) + i} a_ij d_j,   a_ij = -ks L_ij + kb (L^2)_ij
//
// (3 residuals, one per coordinate; d_j the 3-vector displacement blocks of i's 2-ring and i
// itself). sum_i |r_i|^2 is the shell part of eq. 5, so Ceres' cost 1/2 sum |r|^2 is half of it.
// Linear in d: dr_i / dd_j = a_ij I3, evaluated analytically (linear_combination_cost.h).
// The functor knows nothing of meshes: it gets row i of A = -ks L + kb L^2, restricted to its
// non-zeros, in the order of the parameter blocks.

#include <vector>

#include "solvers/ceres/linear_combination_cost.h"

namespace facefit {

struct ShellPdeCost {
  // coefficients: a_ij for the blocks j of the residual, in block order (non-empty).
  static ceres::CostFunction* Create(const std::vector<double>& coefficients) {
    return new LinearCombinationCost(coefficients);
  }
};

}  // namespace facefit
