#pragma once
// A similarity transform b_from_a: p_b = scale * rotation * p_a + translation.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

#include "facefit/mesh/mesh.h"

namespace facefit {

struct Sim3 {
  double scale = 1.0;                                      // > 0.
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();  // Proper rotation, det = +1.
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();

  static Sim3 Identity() { return Sim3(); }

  Eigen::Vector3d operator*(const Eigen::Vector3d& p) const {
    return scale * (rotation * p) + translation;
  }
  // c_from_a = c_from_b * b_from_a.
  Sim3 operator*(const Sim3& b_from_a) const {
    Sim3 c_from_a;
    c_from_a.scale = scale * b_from_a.scale;
    c_from_a.rotation = rotation * b_from_a.rotation;
    c_from_a.translation = scale * (rotation * b_from_a.translation) + translation;
    return c_from_a;
  }
  Sim3 Inverse() const {
    Sim3 a_from_b;
    a_from_b.scale = 1.0 / scale;
    a_from_b.rotation = rotation.transpose();
    a_from_b.translation = -(a_from_b.rotation * translation) / scale;
    return a_from_b;
  }
  // Applies to every row of `points` (positions in frame a, result in frame b).
  Points Apply(const Points& points) const {
    Points out = (points * rotation.transpose()) * scale;
    out.rowwise() += translation.transpose();
    return out;
  }
  // Rotates directions (normals); scale and translation do not apply.
  Points Rotate(const Points& directions) const { return directions * rotation.transpose(); }
};

// Angle in degrees of the rotation a.transpose() * b.
inline double RotationAngleDeg(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  const double c = std::clamp((((a.transpose() * b).trace()) - 1.0) / 2.0, -1.0, 1.0);
  return std::acos(c) * 180.0 / M_PI;
}

}  // namespace facefit
