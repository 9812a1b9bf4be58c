#pragma once
// Meshes and expressions for the deformation transfer tests (closed form and Ceres twin): a
// bumpy face-sized patch (mm) with a mouth-like opening, optionally a second component beside
// it, a jaw-opening expression, and a target of another shape in another frame.
#include <Eigen/Geometry>
#include <cmath>

#include "facefit/geometry/sim3.h"
#include "facefit/mesh/mesh.h"
#include "tests/support/test_data.h"

namespace facefit::testing {

// Cells of the opening (the "mouth"): columns 5..8 of rows 3..4 of a 14 x 10 grid; the vertices
// strictly inside it belong to no triangle.
inline Mesh TransferSurface(bool second_component) {
  const int nx = 14, ny = 10;
  const Mesh grid = MakeGrid(nx, ny, 140.0, 100.0);
  Mesh mesh;
  mesh.positions = grid.positions;
  for (int i = 0; i < mesh.num_vertices(); ++i) {
    const double x = mesh.positions(i, 0), y = mesh.positions(i, 1);
    mesh.positions(i, 2) = 25.0 * std::exp(-((x - 70) * (x - 70) + (y - 55) * (y - 55)) / 1500.0) +
                           3.0 * std::sin(x / 17.0) * std::cos(y / 13.0);
  }
  std::vector<Eigen::RowVector3i> kept;
  for (int f = 0; f < grid.num_triangles(); ++f) {
    const int cell = f / 2, cx = cell % nx, cy = cell / nx;
    if (cx >= 5 && cx <= 8 && cy >= 3 && cy <= 4) continue;
    kept.push_back(grid.triangles.row(f));
  }
  if (second_component) {
    // A 4 x 4 patch 30 mm to the right (an eye or a tooth row: its own component).
    const Mesh patch = MakeGrid(4, 4, 20.0, 20.0);
    const int offset = mesh.num_vertices();
    mesh.positions.conservativeResize(offset + patch.num_vertices(), 3);
    for (int i = 0; i < patch.num_vertices(); ++i) {
      const double x = patch.positions(i, 0), y = patch.positions(i, 1);
      mesh.positions.row(offset + i) =
          Eigen::RowVector3d(170.0 + x, 40.0 + y, 5.0 + 0.02 * (x - 10) * (x - 10) + 0.01 * x * y);
    }
    for (int f = 0; f < patch.num_triangles(); ++f) {
      kept.push_back(patch.triangles.row(f) + Eigen::RowVector3i::Constant(offset));
    }
  }
  mesh.triangles.resize(kept.size(), 3);
  for (size_t f = 0; f < kept.size(); ++f) mesh.triangles.row(f) = kept[f];
  return mesh;
}

// The jaw opens: points below the opening turn 12 degrees about a hinge line behind it, the
// cheeks bulge a little; the second component (x > 160) slides 4 mm up and 2 mm forward.
inline Points OpenJaw(const Points& neutral) {
  Points expression = neutral;
  const Eigen::Matrix3d hinge = Eigen::AngleAxisd(0.21, Eigen::Vector3d::UnitX()).toRotationMatrix();
  const Eigen::Vector3d pivot(70.0, 45.0, -40.0);
  for (int i = 0; i < neutral.rows(); ++i) {
    const Eigen::Vector3d p = neutral.row(i).transpose();
    if (p.x() > 160.0) {
      expression.row(i) += Eigen::RowVector3d(0.0, 4.0, 2.0);
      continue;
    }
    const double below = std::clamp((45.0 - p.y()) / 10.0, 0.0, 1.0);  // 0 above, 1 under it.
    const Eigen::Vector3d turned = pivot + hinge * (p - pivot);
    Eigen::Vector3d q = (1.0 - below) * p + below * turned;
    q.z() += 2.0 * std::exp(-((p.x() - 30) * (p.x() - 30) + (p.y() - 50) * (p.y() - 50)) / 300.0);
    expression.row(i) = q.transpose();
  }
  return expression;
}

// Another face: the neutral with a wider nose and a flatter chin, then moved into another frame
// and unit by `target_from_source`.
inline Mesh OtherFace(const Mesh& neutral, const Sim3& target_from_source) {
  Mesh other = neutral;
  for (int i = 0; i < other.num_vertices(); ++i) {
    const double x = other.positions(i, 0), y = other.positions(i, 1);
    other.positions(i, 2) += 6.0 * std::exp(-((x - 70) * (x - 70) + (y - 60) * (y - 60)) / 600.0);
    other.positions(i, 1) *= 1.0 + 0.08 * std::exp(-y / 30.0);
  }
  other.positions = target_from_source.Apply(other.positions);
  return other;
}

inline Sim3 SomeFrame(double scale) {
  Sim3 sim;
  sim.scale = scale;
  sim.rotation = Eigen::AngleAxisd(0.7, Eigen::Vector3d(0.3, -1.0, 0.2).normalized()).toRotationMatrix();
  sim.translation = Eigen::Vector3d(12.0, -340.0, 85.0) * scale;
  return sim;
}

inline double Diagonal(const Points& points) {
  return (points.colwise().maxCoeff() - points.colwise().minCoeff()).norm();
}

}  // namespace facefit::testing
