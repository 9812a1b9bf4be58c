#pragma once
// Triangle frames for deformation gradients by the fourth-vertex construction (Sumner & Popovic
// 2004; method.md section 4). A triangle (v1, v2, v3) gets a fourth vertex off its plane,
//
//   v4 = v1 + n / sqrt(|n|),   n = (v2 - v1) x (v3 - v1),
//
// so that its frame V = [v2 - v1, v3 - v1, v4 - v1] (3 by 3, by columns) is invertible for every
// triangle of positive area, and the affine map taking one triangle's frame V onto another's V~
// is the deformation gradient S = V~ V^-1. Dividing by sqrt(|n|) makes |v4 - v1| = sqrt(2 area),
// a length: S does not change when both triangles are scaled by one factor (a source in cm
// transfers onto a target in mm or m), and it turns with them: (R V~)(R V)^-1 = R S R'.
#include <Eigen/Core>

namespace facefit {

// v4 of the file comment. The triangle must have a positive area.
Eigen::Vector3d FourthVertex(const Eigen::Vector3d& v1, const Eigen::Vector3d& v2,
                             const Eigen::Vector3d& v3);

// V = [v2 - v1, v3 - v1, v4 - v1]. The triangle must have a positive area.
Eigen::Matrix3d TriangleFrame(const Eigen::Vector3d& v1, const Eigen::Vector3d& v2,
                              const Eigen::Vector3d& v3);

// |(v2 - v1) x (v3 - v1)| / (longest edge)^2: 0 for a degenerate triangle, sqrt(3)/2 for an
// equilateral one, unit-free. The frame's condition number grows like its inverse.
double TriangleShapeQuality(const Eigen::Vector3d& v1, const Eigen::Vector3d& v2,
                            const Eigen::Vector3d& v3);

}  // namespace facefit
