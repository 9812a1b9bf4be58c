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

// A similarity whose scale differs along three orthonormal axes of frame a (another person's
// face is wider, longer or deeper than a template by different amounts):
//   p_b = rotation * axes * diag(stretch) * axes^T * p_a + translation.
struct StretchedSimilarity {
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();  // Proper rotation, det = +1.
  Eigen::Matrix3d axes = Eigen::Matrix3d::Identity();      // Columns: orthonormal, frame a.
  Eigen::Vector3d stretch = Eigen::Vector3d::Ones();       // Scale along each axis, > 0.
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();

  // The similarity as a stretched one with equal stretches along `axes`.
  static StretchedSimilarity FromSim3(const Sim3& pose,
                                      const Eigen::Matrix3d& axes = Eigen::Matrix3d::Identity()) {
    StretchedSimilarity stretched;
    stretched.rotation = pose.rotation;
    stretched.axes = axes;
    stretched.stretch = Eigen::Vector3d::Constant(pose.scale);
    stretched.translation = pose.translation;
    return stretched;
  }
  Eigen::Matrix3d Linear() const {
    return rotation * axes * stretch.asDiagonal() * axes.transpose();
  }
  // The geometric mean of the stretches: the scale the lengths of rejection rules follow.
  double MeanScale() const { return std::cbrt(stretch.prod()); }
  Points Apply(const Points& points) const {
    Points out = points * Linear().transpose();
    out.rowwise() += translation.transpose();
    return out;
  }
  // Normals map by the inverse transpose of the linear part, then have unit length again.
  Points ApplyToNormals(const Points& normals) const {
    const Eigen::Matrix3d inverse_transpose =
        rotation * axes * stretch.cwiseInverse().asDiagonal() * axes.transpose();
    return (normals * inverse_transpose.transpose()).rowwise().normalized();
  }
};

// Angle in degrees of the rotation a.transpose() * b.
inline double RotationAngleDeg(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  const double c = std::clamp((((a.transpose() * b).trace()) - 1.0) / 2.0, -1.0, 1.0);
  return std::acos(c) * 180.0 / M_PI;
}

}  // namespace facefit
