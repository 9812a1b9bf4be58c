#include "facefit/synth/scanner.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>

#include "facefit/util/errors.h"
#include "support/test_data.h"
#include "support/expect_input_error.h"

namespace facefit {
namespace {

// Double-precision ray casting: depths agree with the analytic ones to rounding, ~1e-15
// relative per operation; 1e-9 leaves room for the few hundred operations of a hit.
constexpr double kExactRelative = 1e-9;

ScannerOptions SmallScanner() {
  ScannerOptions options;
  options.rows = 120;
  options.cols = 160;
  options.pixel_size_mm = 2.8;  // The same 336 x 448 mm view as the default 480 x 640 at 0.7.
  options.distance_mm = 1000.0;
  options.noise_sigma_mm = 0.0;
  options.hole_count = 0;
  options.grazing_angle_deg = 90.0;
  return options;
}

// A tilted plane through (0, 0, -1000) with normal n, as two large triangles.
SceneSurface TiltedPlane(const Eigen::Vector3d& normal) {
  const Eigen::Vector3d n = normal.normalized();
  const Eigen::Vector3d u = n.cross(Eigen::Vector3d::UnitY()).normalized();
  const Eigen::Vector3d v = n.cross(u);
  const Eigen::Vector3d centre(0, 0, -1000);
  SceneSurface plane;
  plane.mesh.positions.resize(4, 3);
  plane.mesh.positions.row(0) = (centre - 2000 * u - 2000 * v).transpose();
  plane.mesh.positions.row(1) = (centre + 2000 * u - 2000 * v).transpose();
  plane.mesh.positions.row(2) = (centre + 2000 * u + 2000 * v).transpose();
  plane.mesh.positions.row(3) = (centre - 2000 * u + 2000 * v).transpose();
  plane.mesh.triangles.resize(2, 3);
  plane.mesh.triangles << 0, 1, 2, 0, 2, 3;
  plane.receives_holes = true;
  return plane;
}

SceneSurface SphereAt(double radius, const Eigen::Vector3d& centre, int stacks, int slices) {
  SceneSurface sphere;
  sphere.mesh = testing::MakeSphere(stacks, slices, radius);
  sphere.mesh.positions.rowwise() += centre.transpose();
  return sphere;
}

// First intersection over every triangle (Moller-Trumbore): the reference for CastRays.
double BruteForceDepth(const Mesh& mesh, const Eigen::Vector3d& ray) {
  double best = std::numeric_limits<double>::infinity();
  for (int f = 0; f < mesh.num_triangles(); ++f) {
    const Eigen::Vector3d a = mesh.positions.row(mesh.triangles(f, 0)).transpose();
    const Eigen::Vector3d e1 = mesh.positions.row(mesh.triangles(f, 1)).transpose() - a;
    const Eigen::Vector3d e2 = mesh.positions.row(mesh.triangles(f, 2)).transpose() - a;
    const Eigen::Vector3d p = ray.cross(e2);
    const double det = e1.dot(p);
    if (det == 0.0) continue;
    const double u = -a.dot(p) / det;
    const Eigen::Vector3d q = (-a).cross(e1);
    const double v = ray.dot(q) / det;
    if (u < -1e-12 || v < -1e-12 || u + v > 1 + 1e-12) continue;
    const double t = e2.dot(q) / det;
    if (t > 0.0 && t < best) best = t;
  }
  return best;
}

TEST(CastRays, PlaneDepthsAreAnalytic) {
  const ScannerOptions options = SmallScanner();
  const RangeCamera camera = options.Camera();
  const Eigen::Vector3d normal = Eigen::Vector3d(0.3, -0.2, 1.0).normalized();
  const RayHits hits = CastRays({TiltedPlane(normal)}, camera);
  const double offset = normal.dot(Eigen::Vector3d(0, 0, -1000));
  for (int r = 0; r < camera.rows; ++r) {
    for (int c = 0; c < camera.cols; ++c) {
      const int pixel = r * camera.cols + c;
      ASSERT_EQ(hits.surface[pixel], 0) << "crack at " << r << ", " << c;
      const Eigen::Vector3d ray = camera.RayDirection(r, c);
      const double analytic = offset / normal.dot(ray);
      ASSERT_NEAR(hits.depth[pixel], analytic, kExactRelative * analytic);
      ASSERT_NEAR(hits.normal.row(pixel).dot(normal.transpose()), 1.0, 1e-12);
    }
  }
}

TEST(CastRays, SphereDepthsAreTheFirstExactHits) {
  const ScannerOptions options = SmallScanner();
  const RangeCamera camera = options.Camera();
  constexpr double kRadius = 100.0;
  const Eigen::Vector3d centre(10, -5, -900);
  const SceneSurface sphere = SphereAt(kRadius, centre, 40, 80);
  const RayHits hits = CastRays({sphere}, camera);
  // The tessellation lies within its sagitta of the true sphere: r (1 - cos(pi / stacks)).
  const double sagitta = kRadius * (1.0 - std::cos(M_PI / 40));
  int hit_count = 0;
  for (int pixel = 0; pixel < hits.num_pixels(); pixel += 7) {
    const Eigen::Vector3d ray = camera.RayDirection(pixel / camera.cols, pixel % camera.cols);
    const double reference = BruteForceDepth(sphere.mesh, ray);
    if (std::isinf(reference)) {
      EXPECT_LT(hits.surface[pixel], 0);
      continue;
    }
    ++hit_count;
    ASSERT_EQ(hits.surface[pixel], 0);
    ASSERT_NEAR(hits.depth[pixel], reference, kExactRelative * reference);
    const double distance = (hits.depth[pixel] * ray - centre).norm();
    EXPECT_LE(distance, kRadius + 1e-9);
    EXPECT_GE(distance, kRadius - sagitta - 1e-9);
  }
  EXPECT_GT(hit_count, 100);
  // The ray through the sphere's centre: the analytic depth |c| - r, up to the sagitta.
  const Eigen::Vector2d pixel = camera.Project(centre);
  const int r = static_cast<int>(pixel.y()), c = static_cast<int>(pixel.x());
  const Eigen::Vector3d ray = camera.RayDirection(r, c);
  const double b = ray.dot(centre);
  const double analytic = b - std::sqrt(b * b - centre.squaredNorm() + kRadius * kRadius);
  EXPECT_NEAR(hits.depth[r * camera.cols + c], analytic, sagitta);
}

TEST(CastRays, NearestSurfaceWinsAndBehindCameraIsIgnored) {
  const ScannerOptions options = SmallScanner();
  const RangeCamera camera = options.Camera();
  SceneSurface far = TiltedPlane(Eigen::Vector3d::UnitZ());
  far.label = 1;
  SceneSurface near = SphereAt(50.0, Eigen::Vector3d(0, 0, -700), 20, 40);
  near.label = 2;
  SceneSurface behind = SphereAt(50.0, Eigen::Vector3d(0, 0, 200), 20, 40);
  const RayHits hits = CastRays({far, near, behind}, camera);
  const int centre = (camera.rows / 2) * camera.cols + camera.cols / 2;
  EXPECT_EQ(hits.surface[centre], 1);
  EXPECT_NEAR(hits.depth[centre], 650.0, 1.0);
  EXPECT_EQ(hits.surface[0], 0);
}

TEST(ScanScene, NoiseAlongTheRayHasTheRequestedSigma) {
  ScannerOptions options = SmallScanner();
  options.noise_sigma_mm = 0.5;
  const Eigen::Vector3d normal = Eigen::Vector3d(0.1, 0.2, 1.0).normalized();
  Random random(3);
  const RangeScan scan = ScanScene({TiltedPlane(normal)}, options, &random);
  const RangeCamera camera = options.Camera();
  double sum = 0.0, sum2 = 0.0;
  int count = 0;
  for (int pixel = 0; pixel < scan.image.num_pixels(); ++pixel) {
    ASSERT_TRUE(scan.image.valid[pixel]);
    const Eigen::Vector3d p = scan.image.xyz.row(pixel).transpose();
    const Eigen::Vector3d ray = camera.RayDirection(pixel / camera.cols, pixel % camera.cols);
    // Along the ray: no component across it.
    ASSERT_NEAR((p - p.dot(ray) * ray).norm(), 0.0, 1e-9 * p.norm());
    const double error = p.norm() - scan.exact_depth[pixel];
    sum += error;
    sum2 += error * error;
    ++count;
  }
  const double mean = sum / count;
  const double sigma = std::sqrt(sum2 / count - mean * mean);
  // 19200 samples: the sample std has a relative standard error of 0.5%; 3% is 6 of them.
  EXPECT_NEAR(sigma, 0.5, 0.03 * 0.5);
  EXPECT_NEAR(mean, 0.0, 5 * 0.5 / std::sqrt(count));
}

TEST(ScanScene, HolesHaveTheRequestedCountAndRadius) {
  ScannerOptions options = SmallScanner();
  options.rows = 240;
  options.cols = 320;
  options.pixel_size_mm = 1.4;
  options.hole_radius_mm = 14.0;  // 10 pixels at 1 m.
  options.hole_count = 1;
  Random random(8);
  const RangeScan one = ScanScene({TiltedPlane(Eigen::Vector3d::UnitZ())}, options, &random);
  const double area = M_PI * 10.0 * 10.0;
  // Pixel centres inside a circle: the count matches its area to about its perimeter / 2.
  EXPECT_NEAR(one.hole_dropped, area, 2 * M_PI * 10.0 / 2);
  int invalid = 0;
  for (std::uint8_t v : one.image.valid) invalid += !v;
  EXPECT_EQ(invalid, one.hole_dropped);

  options.hole_count = 5;
  options.hole_radius_mm = 4.2;  // 3 pixels: five holes rarely overlap on 76800 pixels.
  Random random5(9);
  const RangeScan five = ScanScene({TiltedPlane(Eigen::Vector3d::UnitZ())}, options, &random5);
  EXPECT_NEAR(five.hole_dropped, 5 * M_PI * 9.0, 0.25 * 5 * M_PI * 9.0);
}

TEST(ScanScene, GrazingAndBackFacingPixelsAreDropped) {
  ScannerOptions options = SmallScanner();
  options.grazing_angle_deg = 60.0;
  SceneSurface sphere = SphereAt(120.0, Eigen::Vector3d(0, 0, -1000), 60, 120);
  Random random(1);
  const RangeScan scan = ScanScene({sphere}, options, &random);
  const RangeCamera camera = options.Camera();
  int checked = 0;
  for (int pixel = 0; pixel < scan.image.num_pixels(); ++pixel) {
    if (scan.labels[pixel] < 0) continue;
    const Eigen::Vector3d ray = camera.RayDirection(pixel / camera.cols, pixel % camera.cols);
    const Eigen::Vector3d point = scan.exact_depth[pixel] * ray;
    const Eigen::Vector3d normal = (point - Eigen::Vector3d(0, 0, -1000)).normalized();
    const double angle = std::acos(-normal.dot(ray)) * 180.0 / M_PI;
    // Facet normals differ from the sphere's by up to half a facet (1.5 degrees).
    if (angle > 62.0) {
      EXPECT_FALSE(scan.image.valid[pixel]) << angle;
    } else if (angle < 58.0) {
      EXPECT_TRUE(scan.image.valid[pixel]) << angle;
    }
    ++checked;
  }
  EXPECT_GT(checked, 1000);
  EXPECT_GT(scan.grazing_dropped, 0);

  // Seen from inside, a sphere is all back faces: nothing valid.
  SceneSurface inside = SphereAt(2000.0, Eigen::Vector3d::Zero(), 20, 40);
  const RangeScan back = ScanScene({inside}, options, &random);
  EXPECT_EQ(back.grazing_dropped, back.hit_pixels);
}

TEST(ScanScene, MaterialDropoutMatchesItsProbability) {
  ScannerOptions options = SmallScanner();
  SceneSurface plane = TiltedPlane(Eigen::Vector3d::UnitZ());
  plane.dropout_probability = 0.3;
  Random random(4);
  const RangeScan scan = ScanScene({plane}, options, &random);
  const double fraction = static_cast<double>(scan.material_dropped) / scan.hit_pixels;
  EXPECT_NEAR(fraction, 0.3, 5 * std::sqrt(0.3 * 0.7 / scan.hit_pixels));
}

TEST(ScanScene, SameSeedSameScan) {
  ScannerOptions options = SmallScanner();
  options.noise_sigma_mm = 0.3;
  options.hole_count = 3;
  const SceneSurface sphere = SphereAt(150.0, Eigen::Vector3d(0, 0, -1000), 30, 60);
  Random a(12), b(12), c(13);
  const RangeScan first = ScanScene({sphere}, options, &a);
  const RangeScan second = ScanScene({sphere}, options, &b);
  const RangeScan other = ScanScene({sphere}, options, &c);
  EXPECT_EQ(first.image.valid, second.image.valid);
  EXPECT_EQ(first.image.xyz, second.image.xyz);
  EXPECT_NE(first.image.xyz, other.image.xyz);
}

TEST(ScanScene, SpikesHaveTheRequestedFractionAndDisplacementAndMoveNothingElse) {
  ScannerOptions options = SmallScanner();
  options.noise_sigma_mm = 0.3;
  SceneSurface plane = TiltedPlane(Eigen::Vector3d::UnitZ());
  plane.mesh.positions.col(2).array() -= 200.0;  // Behind the sphere.
  SceneSurface sphere = SphereAt(150.0, Eigen::Vector3d(0, 0, -1000), 30, 60);
  sphere.label = 1;
  Random off_random(21);
  const RangeScan off = ScanScene({plane, sphere}, options, &off_random);
  options.spike_fraction = 0.05;
  options.spike_min_mm = 4.0;
  options.spike_max_mm = 40.0;
  Random on_random(21);
  const RangeScan on = ScanScene({plane, sphere}, options, &on_random);
  const RangeCamera camera = options.Camera();

  ASSERT_EQ(on.image.valid, off.image.valid);
  int valid = 0, toward = 0, away = 0, clustered = 0;
  int spikes_by_label[2] = {0, 0}, valid_by_label[2] = {0, 0};
  for (int pixel = 0; pixel < on.image.num_pixels(); ++pixel) {
    if (!on.image.valid[pixel]) {
      EXPECT_FALSE(on.spikes[pixel]);
      continue;
    }
    ++valid;
    ++valid_by_label[on.labels[pixel]];
    const Eigen::Vector3d p = on.image.xyz.row(pixel).transpose();
    if (!on.spikes[pixel]) {
      // Spikes are drawn after everything else: the other pixels keep their noisy depth.
      ASSERT_EQ(on.image.xyz.row(pixel), off.image.xyz.row(pixel)) << pixel;
      continue;
    }
    ++spikes_by_label[on.labels[pixel]];
    const int r = pixel / camera.cols, c = pixel % camera.cols;
    const Eigen::Vector3d ray = camera.RayDirection(r, c);
    ASSERT_NEAR((p - p.dot(ray) * ray).norm(), 0.0, 1e-9 * p.norm());
    // The exact depth displaced by d, without noise: min <= |d| <= max to rounding.
    const double d = p.norm() - on.exact_depth[pixel];
    EXPECT_GE(std::abs(d), options.spike_min_mm - 1e-9) << pixel;
    EXPECT_LE(std::abs(d), options.spike_max_mm + 1e-9) << pixel;
    (d < 0 ? toward : away) += 1;
    const bool neighbour = (c + 1 < camera.cols && on.spikes[pixel + 1]) ||
                           (r + 1 < camera.rows && on.spikes[pixel + camera.cols]);
    clustered += neighbour;
  }
  // round(fraction * valid) exactly, by construction.
  EXPECT_EQ(on.spike_pixels, static_cast<int>(std::lround(0.05 * valid)));
  EXPECT_EQ(spikes_by_label[0] + spikes_by_label[1], on.spike_pixels);
  // Cluster seeds are uniform over the valid pixels, so each surface gets about 5 % of its own:
  // the sphere's ~3000 pixels get ~60 clusters of 2.5 pixels on average, a relative standard
  // deviation of ~14 %; 40 % is about 3 of them.
  for (int label = 0; label < 2; ++label) {
    EXPECT_NEAR(static_cast<double>(spikes_by_label[label]) / valid_by_label[label], 0.05, 0.4 * 0.05)
        << "label " << label << ", " << valid_by_label[label] << " pixels";
  }
  // Both signs, and clusters of more than one pixel (sizes 1-4 by default).
  EXPECT_GT(toward, 0.3 * on.spike_pixels);
  EXPECT_GT(away, 0.3 * on.spike_pixels);
  EXPECT_GT(clustered, 0.2 * on.spike_pixels);

  // Single-pixel spikes touch no other spike but by chance (5 % of neighbours).
  options.spike_cluster_pixels = 1;
  Random single_random(21);
  const RangeScan single = ScanScene({plane, sphere}, options, &single_random);
  int touching = 0;
  for (int pixel = 0; pixel + 1 < single.image.num_pixels(); ++pixel) {
    touching += single.spikes[pixel] && single.spikes[pixel + 1];
  }
  EXPECT_LT(touching, 0.15 * single.spike_pixels);
  EXPECT_EQ(single.spike_pixels, on.spike_pixels);
}

TEST(ScanScene, PhotoCarriesSurfaceColours) {
  ScannerOptions options = SmallScanner();
  SceneSurface plane = TiltedPlane(Eigen::Vector3d::UnitZ());
  plane.color_coordinates = plane.mesh.positions.leftCols(2);
  plane.color = [](const Eigen::Vector2d& q) {
    return q.x() > 0 ? Eigen::Vector3d(1, 0, 0) : Eigen::Vector3d(0, 0, 1);
  };
  Random random(1);
  const RangeScan scan = ScanScene({plane}, options, &random);
  EXPECT_EQ(scan.photo.at(options.cols - 1, 5)[0], 255);
  EXPECT_EQ(scan.photo.at(0, 5)[2], 255);
}

TEST(ScannerOptions, CheckNamesTheField) {
  ScannerOptions options;
  options.noise_sigma_mm = -1.0;
  EXPECT_INPUT_ERROR(options.Check(), "noise_sigma_mm");
  ScannerOptions spikes;
  spikes.spike_fraction = 0.25;
  EXPECT_INPUT_ERROR(spikes.Check(), "spike_fraction");
  spikes = ScannerOptions();
  spikes.spike_min_mm = 10.0;
  spikes.spike_max_mm = 5.0;
  EXPECT_INPUT_ERROR(spikes.Check(), "spike_max_mm");
  spikes = ScannerOptions();
  spikes.spike_cluster_pixels = 0;
  EXPECT_INPUT_ERROR(spikes.Check(), "spike_cluster_pixels");
}

}  // namespace
}  // namespace facefit
