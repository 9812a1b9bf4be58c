// Texture reconstruction (eq. 6) and the atlas on flat scans with known colour: a linear colour
// field is what the shell terms reproduce across holes, so every expectation is exact up to the
// image's 8-bit quantisation.

#include "facefit/pipeline/texture.h"

#include <gtest/gtest.h>

#include <filesystem>

#include "facefit/io/image.h"
#include "facefit/io/read_mesh.h"
#include "facefit/pipeline/fit.h"
#include "facefit/render/rasterizer.h"
#include "support/expect_input_error.h"
#include "support/test_data.h"

namespace facefit {
namespace {

namespace fs = std::filesystem;

// One 8-bit step, the resolution of every colour here.
constexpr double kStep = 1.0 / 255.0;
constexpr double kSide = 100.0;

// The true colour of the flat scene at (x, y): linear in both.
Eigen::Vector3d TrueColor(double x, double y) {
  return Eigen::Vector3d(0.2 + 0.6 * x / kSide, 0.3 + 0.5 * y / kSide, 0.5);
}

// An image whose texel centre (u, v) shows the colour of the point `point_of(u, v)`.
template <typename PointOf>
Image MakeImage(int size, const PointOf& point_of) {
  Image image(size, size, 3);
  for (int y = 0; y < size; ++y) {
    for (int x = 0; x < size; ++x) {
      const Eigen::Vector2d p = point_of((x + 0.5) / size, 1.0 - (y + 0.5) / size);
      const Eigen::Vector3d c = TrueColor(p.x(), p.y());
      for (int k = 0; k < 3; ++k)
        image.at(x, y)[k] = static_cast<std::uint8_t>(std::lround(255 * c[k]));
    }
  }
  return image;
}

// The shell terms of eq. 6 vanish on a linear field except within two rings of the template's
// outline, where L and L^2 have boundary rows; the solution there is a smoothed fit of the
// targets, and the deviation (a step or two) fades over a few rings more. Farther in, 4 rings
// (20 mm), the solution reproduces the targets.
bool Interior(const Eigen::RowVector3d& p) {
  return p.x() > 20.0 + 1e-9 && p.x() < 80.0 - 1e-9 && p.y() > 20.0 + 1e-9 && p.y() < 80.0 - 1e-9;
}

// The template: a 20 x 20 grid over the scene with UVs (x, y) / side.
Mesh FlatTemplate(bool with_uvs = true) {
  Mesh mesh = testing::MakeGrid(20, 20, kSide, kSide);
  if (with_uvs) mesh.uvs = mesh.positions.leftCols(2) / kSide;
  return mesh;
}

// The scan: a finer grid over the same plane, without the triangles within hole_radius of the
// centre.
Mesh FlatScan(double hole_radius) {
  Mesh grid = testing::MakeGrid(60, 60, kSide, kSide);
  std::vector<Eigen::RowVector3i> kept;
  for (int f = 0; f < grid.num_triangles(); ++f) {
    Eigen::RowVector3d centroid = Eigen::RowVector3d::Zero();
    for (int k = 0; k < 3; ++k) centroid += grid.positions.row(grid.triangles(f, k)) / 3.0;
    if ((centroid.head<2>() - Eigen::RowVector2d(50, 50)).norm() >= hole_radius)
      kept.push_back(grid.triangles.row(f));
  }
  grid.triangles.resize(kept.size(), 3);
  for (size_t f = 0; f < kept.size(); ++f) grid.triangles.row(f) = kept[f];
  return grid;
}

// A scan with per-vertex UVs (x, y) / side into an image of the scene, written to `dir`.
Mesh ImageScan(const std::string& dir, double hole_radius) {
  Mesh scan = FlatScan(hole_radius);
  scan.uvs = scan.positions.leftCols(2) / kSide;
  scan.texture_path = dir + "/scan.png";
  WritePng(scan.texture_path, MakeImage(256, [](double u, double v) {
             return Eigen::Vector2d(u * kSide, v * kSide);
           }));
  return scan;
}

// Largest colour error (of 1) over the measured interior vertices of `fitted`.
double InteriorMeasuredError(const Mesh& fitted, const std::vector<PairStatus>& status,
                             const Points& colors) {
  double worst = 0.0;
  for (int i = 0; i < fitted.num_vertices(); ++i) {
    if (status[i] != PairStatus::kAccepted || !Interior(fitted.positions.row(i))) continue;
    const Eigen::Vector3d truth = TrueColor(fitted.positions(i, 0), fitted.positions(i, 1));
    worst = std::max(worst, (colors.row(i).transpose() - truth).cwiseAbs().maxCoeff());
  }
  return worst;
}

struct Textured {
  TextureResult result;
  std::vector<PairStatus> status;
};

// ReconstructTexture as `facefit texture` runs it: the fit's rules and system on `fitted`.
Textured TextureFlat(const Mesh& fitted, const Mesh& scan, const TextureOptions& options = {}) {
  const ShellFitOptions fit_options;
  FitSession session(fitted, Sim3::Identity(), fit_options);
  const SurfaceIndex index(scan);
  Textured out;
  out.status = session.FindPairs(index, Points::Zero(fitted.num_vertices(), 3)).status;
  const ScanAppearance appearance(scan, "scan", options);
  TextureSampleRules rules;
  rules.max_distance = fit_options.max_distance * session.template_size();
  out.result = ReconstructTexture(fitted, out.status, index, appearance,
                                  session.shell_system().get(), 1.0, 1.0, 2.0, rules, options);
  return out;
}

TEST(TextureTest, RecoversVertexColoursAndFillsAHoleSmoothly) {
  const std::string dir = testing::MakeTempDir("texture");
  const Mesh fitted = FlatTemplate();
  const Textured t = TextureFlat(fitted, ImageScan(dir, 15.0));
  int measured = 0, filled_in_hole = 0;
  for (int i = 0; i < fitted.num_vertices(); ++i) {
    const Eigen::Vector3d truth = TrueColor(fitted.positions(i, 0), fitted.positions(i, 1));
    const double error = (t.result.colors.row(i).transpose() - truth).cwiseAbs().maxCoeff();
    const double radius = (fitted.positions.row(i).head<2>() - Eigen::RowVector2d(50, 50)).norm();
    if (t.status[i] == PairStatus::kAccepted) {
      ++measured;
      EXPECT_LE(error, Interior(fitted.positions.row(i)) ? kStep : 3 * kStep)
          << "measured vertex " << i;
    } else if (radius < 12.0) {
      ++filled_in_hole;
      EXPECT_LE(error, 2 * kStep) << "hole vertex " << i
                                  << " (a linear field fills a flat hole exactly)";
    }
  }
  EXPECT_EQ(measured, t.result.num_targets);
  EXPECT_GT(filled_in_hole, 10);
  // The textured mesh's UVs address the scan's image at the right place.
  ASSERT_TRUE(t.result.textured.has_per_corner_uvs());
  EXPECT_EQ(t.result.num_charts_solved, 1);
}

TEST(TextureTest, AtlasMatchesTheTruthAndHasNoBlackTexel) {
  const std::string dir = testing::MakeTempDir("texture");
  TextureOptions options;
  options.atlas_size = 128;
  const Mesh fitted = FlatTemplate();
  const Textured t = TextureFlat(fitted, ImageScan(dir, 15.0), options);
  ASSERT_EQ(t.result.atlas.width, 128);
  const Image truth =
      MakeImage(128, [](double u, double v) { return Eigen::Vector2d(u * kSide, v * kSide); });
  const std::vector<bool> inside = UvTriangleMask(fitted, 128, {});
  // 40 dB is an RMS error of 2.6 steps: sampling, quantisation and the hole's fill.
  EXPECT_GE(MaskedPsnr(t.result.atlas, truth, inside), 40.0);
  int dark = 0;
  for (size_t p = 0; p < t.result.atlas.pixels.size(); p += 3)
    dark += t.result.atlas.pixels[p + 2] < 100;
  EXPECT_EQ(dark, 0) << "every texel, inside the charts or dilated, carries the face's colours";
  EXPECT_GT(t.result.atlas_scan_fraction, 0.8);
  EXPECT_LT(t.result.atlas_scan_fraction, 1.0) << "the hole's texels come from eq. 6";
}

// Per-corner UVs in two charts: x < 50 on the right of the image, x >= 50 on its left, with a
// gutter between them. A UV solve that blended the charts would put the seam's template
// triangles in the gutter or across the image.
TEST(TextureTest, NeverInterpolatesUvsAcrossAChartSeam) {
  const std::string dir = testing::MakeTempDir("texture");
  Mesh scan = FlatScan(0.0);
  const auto chart_uv = [](double x, double y, bool left) {
    return Eigen::Vector2d(left ? 0.52 + 0.009 * x : 0.03 + 0.009 * (x - 50.0), y / kSide);
  };
  scan.uvs.resize(3 * scan.num_triangles(), 2);
  scan.uv_triangles.resize(scan.num_triangles(), 3);
  for (int f = 0; f < scan.num_triangles(); ++f) {
    double centroid_x = 0.0;
    for (int k = 0; k < 3; ++k) centroid_x += scan.positions(scan.triangles(f, k), 0) / 3.0;
    for (int k = 0; k < 3; ++k) {
      const Eigen::RowVector3d p = scan.positions.row(scan.triangles(f, k));
      scan.uvs.row(3 * f + k) = chart_uv(p.x(), p.y(), centroid_x < 50.0).transpose();
      scan.uv_triangles(f, k) = 3 * f + k;
    }
  }
  scan.texture_path = dir + "/charts.png";
  WritePng(scan.texture_path, MakeImage(512, [](double u, double v) {
             return Eigen::Vector2d(u >= 0.5 ? (u - 0.52) / 0.009 : 50.0 + (u - 0.03) / 0.009,
                                    v * kSide);
           }));
  const Mesh fitted = FlatTemplate();
  const Textured t = TextureFlat(fitted, scan);
  EXPECT_EQ(t.result.num_charts_solved, 2);
  const Mesh& textured = t.result.textured;
  const Image image = ReadImage(scan.texture_path);
  for (int f = 0; f < textured.num_triangles(); ++f) {
    int right_half = 0;
    Eigen::Vector2d uv = Eigen::Vector2d::Zero();
    Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
    for (int k = 0; k < 3; ++k) {
      const Eigen::Vector2d corner = textured.uvs.row(textured.uv_triangles(f, k)).transpose();
      right_half += corner.x() >= 0.5;
      uv += corner / 3.0;
      centroid += textured.positions.row(textured.triangles(f, k)).transpose() / 3.0;
    }
    EXPECT_TRUE(right_half == 0 || right_half == 3) << "triangle " << f << " spans both charts";
    if (!Interior(centroid.transpose())) continue;
    const Eigen::Vector3d seen = SampleTexture(image, uv.x(), uv.y(), false);
    EXPECT_LE((seen - TrueColor(centroid.x(), centroid.y())).cwiseAbs().maxCoeff(), 3 * kStep)
        << "triangle " << f;
  }
  EXPECT_LE(InteriorMeasuredError(fitted, t.status, t.result.colors), kStep);
}

// Per-vertex UVs that wrap around (u = x / side + 0.5, modulo 1): the column of triangles across
// the wrap straddles the seam, gives colours by its corners and no UVs.
TEST(TextureTest, WrapAroundTrianglesGiveColoursNotUvs) {
  const std::string dir = testing::MakeTempDir("texture");
  Mesh scan = FlatScan(0.0);
  scan.uvs.resize(scan.num_vertices(), 2);
  for (int i = 0; i < scan.num_vertices(); ++i) {
    const double u = scan.positions(i, 0) / kSide + 0.5;
    scan.uvs.row(i) << (u >= 1.0 ? u - 1.0 : u), scan.positions(i, 1) / kSide;
  }
  scan.texture_path = dir + "/wrap.png";
  WritePng(scan.texture_path, MakeImage(512, [](double u, double v) {
             return Eigen::Vector2d(u >= 0.5 ? (u - 0.5) * kSide : (u + 0.5) * kSide, v * kSide);
           }));
  const ScanAppearance appearance(scan, "wrap", TextureOptions());
  EXPECT_EQ(appearance.num_straddling_triangles(), 2 * 60);
  EXPECT_EQ(appearance.num_charts(), 2);
  const Mesh fitted = FlatTemplate();
  const Textured t = TextureFlat(fitted, scan);
  // The wrap's corners are 1.7 mm apart: their colours interpolate to within a step of truth
  // along x, where the colour changes by 0.6 / side per mm.
  EXPECT_LE(InteriorMeasuredError(fitted, t.status, t.result.colors), 1.5 * kStep);
  for (int f = 0; f < t.result.textured.num_triangles(); ++f) {
    double lo = 1.0, hi = 0.0;
    for (int k = 0; k < 3; ++k) {
      const double u = t.result.textured.uvs(t.result.textured.uv_triangles(f, k), 0);
      lo = std::min(lo, u), hi = std::max(hi, u);
    }
    EXPECT_LT(hi - lo, 0.2) << "triangle " << f << " spans the wrap";
  }
}

TEST(TextureTest, VertexColourScansAndScaleInvariance) {
  Mesh scan = FlatScan(15.0);
  scan.colors.resize(scan.num_vertices(), 3);
  for (int i = 0; i < scan.num_vertices(); ++i) {
    scan.colors.row(i) = TrueColor(scan.positions(i, 0), scan.positions(i, 1)).transpose();
  }
  const Mesh fitted = FlatTemplate();
  const Textured reference = TextureFlat(fitted, scan);
  EXPECT_EQ(reference.result.num_charts_solved, 0);
  EXPECT_FALSE(reference.result.textured.has_uvs());
  EXPECT_FALSE(reference.result.atlas.empty());
  for (double scale : {1e-3, 1e3}) {
    Mesh scaled_scan = scan, scaled_fit = fitted;
    scaled_scan.positions *= scale;
    scaled_fit.positions *= scale;
    const Textured t = TextureFlat(scaled_fit, scaled_scan);
    EXPECT_EQ(t.status, reference.status) << "scale " << scale;
    EXPECT_LT((t.result.colors - reference.result.colors).cwiseAbs().maxCoeff(), 1e-9)
        << "scale " << scale;
  }
}

TEST(TextureTest, UvsOutsideTheUnitSquareGiveTheMeanColourNotBlack) {
  const std::string dir = testing::MakeTempDir("texture");
  Mesh fitted = FlatTemplate();
  fitted.uvs.array() += 2.0;
  TextureOptions options;
  options.atlas_size = 64;
  const Textured t = TextureFlat(fitted, ImageScan(dir, 0.0), options);
  ASSERT_EQ(t.result.atlas.width, 64);
  EXPECT_EQ(t.result.atlas_scan_fraction, 0.0);
  const Eigen::Vector3d mean = t.result.colors.colwise().mean().transpose();
  for (size_t p = 0; p < t.result.atlas.pixels.size(); p += 3) {
    ASSERT_NEAR(t.result.atlas.pixels[p + 1], 255 * mean[1], 1.0) << "texel " << p / 3;
  }
}

TEST(TextureTest, WithoutTemplateUvsThereIsNoAtlasButColours) {
  const std::string dir = testing::MakeTempDir("texture");
  const Mesh scan = ImageScan(dir, 0.0);
  const Mesh fitted = FlatTemplate(/*with_uvs=*/false);
  const Textured t = TextureFlat(fitted, scan);
  EXPECT_TRUE(t.result.atlas.empty());
  EXPECT_NE(t.result.atlas_warning.find("no texture coordinates"), std::string::npos);
  const ScanAppearance appearance(scan, "scan", TextureOptions());
  const std::vector<std::string> written =
      WriteTextureOutputs(dir + "/out", fitted, t.result, appearance);
  EXPECT_EQ(written.size(), 2u);
  const Mesh colors = ReadMesh(dir + "/out/colors.ply");
  ASSERT_TRUE(colors.has_colors());
  EXPECT_LT((colors.colors - t.result.colors).cwiseAbs().maxCoeff(), kStep);
  EXPECT_TRUE(fs::exists(dir + "/out/textured.mtl"));
  EXPECT_FALSE(fs::exists(dir + "/out/atlas.png"));
}

TEST(TextureTest, OutputsOpenWithTheirTextures) {
  const std::string dir = testing::MakeTempDir("texture");
  const Mesh scan = ImageScan(dir, 15.0);
  const Mesh fitted = FlatTemplate();
  TextureOptions options;
  options.atlas_size = 64;
  const Textured t = TextureFlat(fitted, scan, options);
  const ScanAppearance appearance(scan, "scan", options);
  WriteTextureOutputs(dir + "/out", fitted, t.result, appearance);
  const Mesh textured = ReadMesh(dir + "/out/textured.obj");
  EXPECT_EQ(fs::canonical(textured.texture_path), fs::canonical(scan.texture_path));
  EXPECT_EQ(textured.num_vertices(), fitted.num_vertices());
  const Mesh atlas = ReadMesh(dir + "/out/atlas.obj");
  EXPECT_EQ(fs::canonical(atlas.texture_path), fs::canonical(dir + "/out/atlas.png"));
  EXPECT_EQ(ReadImage(atlas.texture_path).width, 64);
}

TEST(TextureTest, BadInputIsRefusedOrDegradesToColours) {
  const std::string dir = testing::MakeTempDir("texture");
  Mesh scan = ImageScan(dir, 0.0);
  scan.texture_path = dir + "/missing.png";
  EXPECT_INPUT_ERROR(ScanAppearance(scan, "s.obj", TextureOptions()), "s.obj");
  scan.colors = Points::Constant(scan.num_vertices(), 3, 0.5);
  const ScanAppearance colours_only(scan, "s.obj", TextureOptions());
  EXPECT_FALSE(colours_only.has_image());
  EXPECT_NE(colours_only.warning().find("missing.png"), std::string::npos);
  TextureOptions options;
  options.atlas_size = 32;
  EXPECT_INPUT_ERROR(options.Check(), "atlas_size");
  options = TextureOptions();
  options.max_uv_charts = 0;
  EXPECT_INPUT_ERROR(options.Check(), "max_uv_charts");
}

}  // namespace
}  // namespace facefit
