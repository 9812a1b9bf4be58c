#include "facefit/pipeline/mirror_plane.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>

#include "facefit/geometry/closest_point.h"
#include "facefit/geometry/sim3.h"
#include "facefit/mesh/normals.h"
#include "facefit/synth/face_model.h"

#include "support/face_template.h"

namespace facefit {
namespace {

// The synthetic template is mirror symmetric about x = 0 by construction up to its
// triangulation: its plane is found to a small fraction of a degree and of its radius.
constexpr double kNormalToleranceDeg = 0.2;
constexpr double kOffsetTolerance = 2e-3;  // Of the template's RMS radius.

double Radius(const Mesh& mesh) {
  const Eigen::RowVector3d centroid = mesh.positions.colwise().mean();
  return std::sqrt((mesh.positions.rowwise() - centroid).rowwise().squaredNorm().mean());
}

double AngleDeg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::acos(std::clamp(std::abs(a.dot(b)), 0.0, 1.0)) * 180.0 / M_PI;
}

TEST(TemplateMirrorPlane, FindsTheSyntheticFacesPlane) {
  const Mesh& mesh = testing::SmallFaceTemplate();
  const MirrorPlaneResult result = TemplateMirrorPlane(mesh, SurfaceIndex(mesh), 1000);
  ASSERT_TRUE(result.usable);
  EXPECT_GT(result.accepted_fraction, 0.9);
  EXPECT_LT(AngleDeg(result.plane.normal, Eigen::Vector3d::UnitX()), kNormalToleranceDeg);
  EXPECT_LT(std::abs(result.plane.offset), kOffsetTolerance * Radius(mesh));
}

// The plane of a moved face is the moved plane (recovery of a known similarity), in any unit.
TEST(TemplateMirrorPlane, FollowsASimilarityOfTheMesh) {
  for (const double scale : {1e-3, 1e3}) {
    Sim3 motion;
    motion.scale = scale;
    motion.rotation = Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
    motion.translation = Eigen::Vector3d(10, -20, 30) * scale;
    Mesh moved = testing::SmallFaceTemplate();
    moved.positions = motion.Apply(moved.positions);
    moved.normals.resize(0, 3);
    const MirrorPlaneResult result = TemplateMirrorPlane(moved, SurfaceIndex(moved), 1000);
    ASSERT_TRUE(result.usable);
    const Eigen::Vector3d expected_normal = motion.rotation * Eigen::Vector3d::UnitX();
    EXPECT_LT(AngleDeg(result.plane.normal, expected_normal), kNormalToleranceDeg);
    // The moved face's centre lies on the moved plane.
    const Eigen::Vector3d centre = motion * Eigen::Vector3d::Zero();
    EXPECT_LT(std::abs(result.plane.normal.dot(centre) - result.plane.offset),
              kOffsetTolerance * Radius(moved));
  }
}

// Mirrored ICP from a plane turned by 8 degrees and shifted by 5 % of the radius comes back.
TEST(FitMirrorPlane, ConvergesFromAPerturbedStart) {
  const Mesh& mesh = testing::SmallFaceTemplate();
  const SurfaceIndex surface(mesh);
  MirrorPlane start;
  start.normal = Eigen::AngleAxisd(8.0 * M_PI / 180.0, Eigen::Vector3d::UnitY()) * Eigen::Vector3d::UnitX();
  start.offset = 0.05 * Radius(mesh);
  MirrorPlaneOptions options;
  options.max_distance = 0.1 * Radius(mesh);
  options.max_iterations = 30;
  const MirrorPlaneResult result = FitMirrorPlane(
      surface, mesh.positions, VertexNormals(mesh.positions, mesh.triangles), start, options);
  ASSERT_TRUE(result.usable);
  EXPECT_LT(AngleDeg(result.plane.normal, Eigen::Vector3d::UnitX()), kNormalToleranceDeg);
  EXPECT_LT(std::abs(result.plane.offset), kOffsetTolerance * Radius(mesh));
}

TEST(MirrorPlane, ReflectsPointsAndDirections) {
  MirrorPlane plane;
  plane.normal = Eigen::Vector3d(0, 0, 1);
  plane.offset = 2.0;
  EXPECT_TRUE(plane.Reflect(Eigen::Vector3d(1, 2, 3)).isApprox(Eigen::Vector3d(1, 2, 1)));
  Points points(1, 3);
  points << 1, 2, 3;
  EXPECT_TRUE(plane.Reflect(points).isApprox(Points(Eigen::RowVector3d(1, 2, 1))));
  EXPECT_TRUE(plane.ReflectDirections(points).isApprox(Points(Eigen::RowVector3d(1, 2, -3))));
}

TEST(MirrorPlaneOptions, RefusesANonPositiveDistance) {
  MirrorPlaneOptions options;
  EXPECT_THROW(options.Check(), std::exception);
}

}  // namespace
}  // namespace facefit
