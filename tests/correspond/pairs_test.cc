#include "facefit/correspond/pairs.h"

#include <gtest/gtest.h>

#include "facefit/util/errors.h"
#include "support/test_data.h"
#include "support/expect_input_error.h"

namespace facefit {
namespace {

// Closest points on a plane are exact projections up to rounding of the coordinates (~1e-15).
constexpr double kTolerance = 1e-12;

// A 10 x 10 grid over [0, 10]^2 in z = 0, normals +z.
SurfaceIndex Plane() { return SurfaceIndex(testing::MakeGrid(10, 10, 10.0, 10.0)); }

Points Rows(std::initializer_list<Eigen::RowVector3d> rows) {
  Points points(static_cast<int>(rows.size()), 3);
  int i = 0;
  for (const auto& row : rows) points.row(i++) = row;
  return points;
}

TEST(FindPairs, PairsWithTheClosestSurfacePoint) {
  const SurfaceIndex plane = Plane();
  const Points queries = Rows({{2.5, 3.25, 1.0}, {7.1, 4.9, -0.5}});
  PairOptions options;
  const Pairs pairs = FindPairs(queries, Points(), {}, plane, options);
  ASSERT_EQ(pairs.size(), 2);
  EXPECT_LT((pairs.target.row(0) - Eigen::RowVector3d(2.5, 3.25, 0.0)).norm(), kTolerance);
  EXPECT_LT((pairs.target.row(1) - Eigen::RowVector3d(7.1, 4.9, 0.0)).norm(), kTolerance);
  EXPECT_NEAR(pairs.distance(0), 1.0, kTolerance);
  EXPECT_NEAR(pairs.distance(1), 0.5, kTolerance);
  EXPECT_NEAR(std::abs(pairs.target_normal(0, 2)), 1.0, kTolerance);
  EXPECT_EQ(pairs.NumAccepted(), 2);
  EXPECT_NEAR(pairs.AcceptedRms(), std::sqrt((1.0 + 0.25) / 2.0), kTolerance);
}

TEST(FindPairs, RejectsIncompatibleNormalsBeyondTheAngle) {
  const SurfaceIndex plane = Plane();
  const Points queries = Rows({{5, 5, 1}, {5, 5, 1}, {5, 5, 1}});
  const double scan_z = plane.vertex_normals()(0, 2) > 0 ? 1.0 : -1.0;  // Orientation of the grid.
  // 0, 59 and 61 degrees away from the scan normal.
  const double a59 = 59.0 * M_PI / 180.0, a61 = 61.0 * M_PI / 180.0;
  const Points normals = Rows({{0, 0, scan_z},
                               {std::sin(a59), 0, scan_z * std::cos(a59)},
                               {std::sin(a61), 0, scan_z * std::cos(a61)}});
  PairOptions options;  // 60 degrees.
  const Pairs pairs = FindPairs(queries, normals, {}, plane, options);
  EXPECT_EQ(pairs.status[0], PairStatus::kAccepted);
  EXPECT_EQ(pairs.status[1], PairStatus::kAccepted);
  EXPECT_EQ(pairs.status[2], PairStatus::kNormalAngle);
  EXPECT_EQ(pairs.weight(2), 0.0);
  options.max_normal_angle_deg = 180.0;  // Disabled.
  EXPECT_EQ(FindPairs(queries, -normals, {}, plane, options).NumAccepted(), 3);
}

TEST(FindPairs, RejectsScanAndTemplateBoundary) {
  const SurfaceIndex plane = Plane();
  const Points queries = Rows({{-3, 5, 0.5}, {5, 5, 0.5}, {6, 6, 0.5}});
  PairOptions options;
  options.reject_template_boundary = true;
  const Pairs pairs = FindPairs(queries, Points(), {false, false, true}, plane, options);
  EXPECT_EQ(pairs.status[0], PairStatus::kScanBoundary);  // Projects onto the grid's edge.
  EXPECT_EQ(pairs.status[1], PairStatus::kAccepted);
  EXPECT_EQ(pairs.status[2], PairStatus::kTemplateBoundary);
  options.reject_scan_boundary = false;
  options.reject_template_boundary = false;
  EXPECT_EQ(FindPairs(queries, Points(), {false, false, true}, plane, options).NumAccepted(), 3);
}

TEST(FindPairs, RejectsByDistanceMedianAndTrimming) {
  const SurfaceIndex plane = Plane();
  const Points queries =
      Rows({{1, 1, 0.1}, {2, 2, 0.2}, {3, 3, 0.3}, {4, 4, 0.4}, {5, 5, 3.0}, {6, 6, 0.6}});
  PairOptions options;
  options.max_distance = 1.0;
  Pairs pairs = FindPairs(queries, Points(), {}, plane, options);
  EXPECT_EQ(pairs.status[4], PairStatus::kDistance);
  EXPECT_EQ(pairs.NumAccepted(), 5);

  options.max_distance = 0.0;
  options.max_distance_median_multiple = 2.0;  // Median 0.4 (of 6): limit 0.8.
  pairs = FindPairs(queries, Points(), {}, plane, options);
  EXPECT_EQ(pairs.status[4], PairStatus::kDistance);
  EXPECT_EQ(pairs.NumAccepted(), 5);

  options.max_distance_median_multiple = 0.0;
  options.trim_fraction = 0.34;  // floor(0.34 * 6) = 2 farthest: 3.0 and 0.6.
  pairs = FindPairs(queries, Points(), {}, plane, options);
  EXPECT_EQ(pairs.status[4], PairStatus::kTrimmed);
  EXPECT_EQ(pairs.status[5], PairStatus::kTrimmed);
  EXPECT_EQ(pairs.NumAccepted(), 4);
}

TEST(PairOptions, CheckNamesTheBadField) {
  PairOptions options;
  options.trim_fraction = 1.0;
  EXPECT_INPUT_ERROR(options.Check(), "trim_fraction");
  options = PairOptions();
  options.max_normal_angle_deg = 0.0;
  EXPECT_THROW(options.Check(), InputError);
  options = PairOptions();
  options.max_distance = -1.0;
  EXPECT_THROW(options.Check(), InputError);
  EXPECT_NO_THROW(PairOptions().Check());
}

}  // namespace
}  // namespace facefit
