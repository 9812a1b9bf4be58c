#include "facefit/render/rasterizer.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>

#include "facefit/util/errors.h"
#include "support/test_data.h"

namespace facefit {
namespace {

// A square [-1, 1]^2 in the plane z, two triangles facing +z.
Mesh Quad(double z) {
  Mesh mesh = testing::MakeGrid(1, 1, 2.0, 2.0);
  mesh.positions.col(0).array() -= 1.0;
  mesh.positions.col(1).array() -= 1.0;
  mesh.positions.col(2).setConstant(z);
  return mesh;
}

Material Flat(const Rgb& color) {
  Material material;
  material.color = color;
  material.lit = false;
  return material;
}

RenderOptions Exact(int size) {
  RenderOptions options;
  options.width = size;
  options.height = size;
  options.supersample = 1;
  options.background = Rgb(1, 1, 1);
  return options;
}

// An orthographic camera on the +z axis that sees [-2, 2]^2.
Camera OrthoFront() {
  Camera camera = Camera::LookAt(Eigen::Vector3d(0, 0, 5), Eigen::Vector3d::Zero(),
                                 Eigen::Vector3d::UnitY(), Camera::Projection::kOrthographic);
  camera.ortho_half_height = 2.0;
  return camera;
}

Eigen::Vector3i Pixel(const Image& image, int x, int y) {
  const std::uint8_t* p = image.at(x, y);
  return Eigen::Vector3i(p[0], p[1], p[2]);
}

// The quad covers the middle half of a 40 px frame: exactly pixels 10..29 on both axes.
void ExpectQuadPixels(const Image& image) {
  int red = 0;
  for (int y = 0; y < image.height; ++y) {
    for (int x = 0; x < image.width; ++x) {
      const bool inside = x >= 10 && x < 30 && y >= 10 && y < 30;
      const Eigen::Vector3i expected = inside ? Eigen::Vector3i(255, 0, 0) : Eigen::Vector3i(255, 255, 255);
      ASSERT_EQ(Pixel(image, x, y), expected) << "pixel " << x << ", " << y;
      red += inside;
    }
  }
  EXPECT_EQ(red, 400);
}

TEST(Rasterizer, FlatQuadFillsExactlyItsPixelsOrthographic) {
  const Mesh quad = Quad(0.0);
  ExpectQuadPixels(RenderMesh(quad, Flat(Rgb(1, 0, 0)), OrthoFront(), Exact(40)));
}

TEST(Rasterizer, FlatQuadFillsExactlyItsPixelsPerspective) {
  const Mesh quad = Quad(0.0);
  // From distance 4, a half-angle of atan(2 / 4) sees [-2, 2] in the plane z = 0.
  Camera camera = Camera::LookAt(Eigen::Vector3d(0, 0, 4), Eigen::Vector3d::Zero(),
                                 Eigen::Vector3d::UnitY());
  camera.vertical_fov_deg = 2.0 * std::atan(0.5) * 180.0 / M_PI;
  ExpectQuadPixels(RenderMesh(quad, Flat(Rgb(1, 0, 0)), camera, Exact(40)));
}

TEST(Rasterizer, ImageRowsGoDownAndColumnsRight) {
  // A triangle in the upper-left quadrant of the world must land in the upper-left of the image.
  Mesh mesh;
  mesh.positions.resize(3, 3);
  mesh.positions << -2, 2, 0, 0, 2, 0, -2, 0, 0;
  mesh.triangles.resize(1, 3);
  mesh.triangles << 0, 2, 1;
  const Image image = RenderMesh(mesh, Flat(Rgb(0, 0, 1)), OrthoFront(), Exact(40));
  EXPECT_EQ(Pixel(image, 2, 2), Eigen::Vector3i(0, 0, 255));
  EXPECT_EQ(Pixel(image, 37, 37), Eigen::Vector3i(255, 255, 255));
  EXPECT_EQ(Pixel(image, 37, 2), Eigen::Vector3i(255, 255, 255));
}

TEST(Rasterizer, NearerTriangleWinsInEitherDrawOrder) {
  const Mesh far_quad = Quad(0.0);
  Mesh near_quad = Quad(1.0);
  near_quad.positions.col(0).array() += 1.0;  // Overlaps the far quad on x in [0, 1].
  for (const Camera::Projection projection :
       {Camera::Projection::kOrthographic, Camera::Projection::kPerspective}) {
    Camera camera = OrthoFront();
    camera.projection = projection;
    camera.vertical_fov_deg = 50.0;
    for (bool near_first : {true, false}) {
      std::vector<SceneMesh> scene = {{&far_quad, Flat(Rgb(1, 0, 0))}, {&near_quad, Flat(Rgb(0, 1, 0))}};
      if (near_first) std::swap(scene[0], scene[1]);
      const Image image = Render(scene, camera, Exact(40));
      EXPECT_EQ(Pixel(image, 22, 20), Eigen::Vector3i(0, 255, 0)) << "overlap, near_first " << near_first;
      EXPECT_EQ(Pixel(image, 17, 20), Eigen::Vector3i(255, 0, 0)) << "far only";
    }
  }
}

TEST(Rasterizer, SharedEdgesLeaveNoCracks) {
  // A finely split square seen in perspective: pixel centres fall exactly on many shared
  // diagonals; every one must be drawn (a crack shows the white background).
  Mesh grid = testing::MakeGrid(20, 20, 2.0, 2.0);
  grid.positions.col(0).array() -= 1.0;
  grid.positions.col(1).array() -= 1.0;
  Camera camera = Camera::LookAt(Eigen::Vector3d(0, 0, 4), Eigen::Vector3d::Zero(), Eigen::Vector3d::UnitY());
  camera.vertical_fov_deg = 2.0 * std::atan(0.5) * 180.0 / M_PI;
  Material glass = Flat(Rgb(0, 0, 1));
  glass.opacity = 0.5;  // Each pixel blended once: a pixel drawn twice would be bluer.
  const Image image = RenderMesh(grid, glass, camera, Exact(200));
  for (int y = 50; y < 150; ++y) {
    for (int x = 50; x < 150; ++x) {
      ASSERT_EQ(Pixel(image, x, y), Eigen::Vector3i(128, 128, 255)) << "pixel " << x << ", " << y;
    }
  }
}

TEST(Rasterizer, TranslucentMeshBlendsOverWhatIsBehindOnly) {
  const Mesh back = Quad(0.0);
  Mesh front = Quad(1.0);
  front.positions.col(0).array() += 1.0;
  Material glass = Flat(Rgb(0, 0, 1));
  glass.opacity = 0.5;
  const Image image = Render({{&front, glass}, {&back, Flat(Rgb(1, 0, 0))}}, OrthoFront(), Exact(40));
  // Over the red quad: half blue, half red; over the white background: half blue, half white.
  EXPECT_NEAR(Pixel(image, 22, 20)[0], 128, 1);
  EXPECT_NEAR(Pixel(image, 22, 20)[2], 128, 1);
  EXPECT_EQ(Pixel(image, 22, 20)[1], 0);
  EXPECT_NEAR(Pixel(image, 33, 20)[1], 128, 1);
  EXPECT_EQ(Pixel(image, 33, 20)[2], 255);
  // A translucent mesh behind an opaque one is hidden.
  const Mesh hidden = Quad(-1.0);
  const Image occluded = Render({{&back, Flat(Rgb(1, 0, 0))}, {&hidden, glass}}, OrthoFront(), Exact(40));
  EXPECT_EQ(Pixel(occluded, 20, 20), Eigen::Vector3i(255, 0, 0));
}

// 2x2 texture: red top-left, green top-right, blue bottom-left, white bottom-right.
Image Checker2x2() {
  Image image(2, 2, 3);
  const std::uint8_t colors[4][3] = {{255, 0, 0}, {0, 255, 0}, {0, 0, 255}, {255, 255, 255}};
  for (int i = 0; i < 4; ++i) std::copy(colors[i], colors[i] + 3, image.at(i % 2, i / 2));
  return image;
}

void ExpectCheckerQuadrants(const Image& image) {
  // Pixel 14's centre maps to u = (14.5 - 10) / 20 = 0.225, texel coordinate 2u - 0.5 = -0.05:
  // clamped to the edge, both bilinear taps are texel 0. Pixel 25 maps to 1.05, both taps
  // texel 1. So these four pixels hold exact texel colours.
  auto expect = [&](int x, int y, Eigen::Vector3i expected) {
    EXPECT_EQ(Pixel(image, x, y), expected) << "pixel " << x << "," << y;
  };
  expect(14, 14, {255, 0, 0});
  expect(25, 14, {0, 255, 0});
  expect(14, 25, {0, 0, 255});
  expect(25, 25, {255, 255, 255});
  // The quad's centre blends all four texels equally.
  const Eigen::Vector3i centre = (Pixel(image, 19, 19) + Pixel(image, 20, 20)) / 2;
  EXPECT_NEAR(centre[0], 128, 20);
  EXPECT_NEAR(centre[1], 128, 20);
  EXPECT_NEAR(centre[2], 128, 20);
}

TEST(Rasterizer, TextureLookupThroughPerVertexUvs) {
  Mesh quad = Quad(0.0);
  quad.uvs = (quad.positions.leftCols(2).array() + 1.0) / 2.0;  // (u, v) = ((x+1)/2, (y+1)/2).
  const Image texture = Checker2x2();
  Material material = Flat(Rgb(0, 0, 0));
  material.source = Material::Source::kTexture;
  material.texture = &texture;
  ExpectCheckerQuadrants(RenderMesh(quad, material, OrthoFront(), Exact(40)));
}

TEST(Rasterizer, TextureLookupThroughPerCornerUvs) {
  Mesh quad = Quad(0.0);
  // Corner uvs listed in reverse vertex order and indexed per corner.
  const TexCoords per_vertex = (quad.positions.leftCols(2).array() + 1.0) / 2.0;
  quad.uvs = per_vertex.colwise().reverse();
  quad.uv_triangles = quad.triangles;
  for (int f = 0; f < quad.num_triangles(); ++f) {
    for (int k = 0; k < 3; ++k) quad.uv_triangles(f, k) = 3 - quad.triangles(f, k);
  }
  const Image texture = Checker2x2();
  Material material = Flat(Rgb(0, 0, 0));
  material.source = Material::Source::kTexture;
  material.texture = &texture;
  ExpectCheckerQuadrants(RenderMesh(quad, material, OrthoFront(), Exact(40)));
}

TEST(Rasterizer, VertexColoursInterpolate) {
  Mesh quad = Quad(0.0);
  quad.colors.resize(4, 3);
  for (int i = 0; i < 4; ++i) quad.colors.row(i) << (quad.positions(i, 0) + 1) / 2, 0, 0;
  Material material = Flat(Rgb(0, 0, 0));
  material.source = Material::Source::kVertexColors;
  const Image image = RenderMesh(quad, material, OrthoFront(), Exact(40));
  // Red grows left to right: pixel centre x + 0.5 maps to (x + 0.5 - 10) / 20.
  EXPECT_NEAR(Pixel(image, 10, 20)[0], std::lround(255 * 0.5 / 20), 1);
  EXPECT_NEAR(Pixel(image, 29, 20)[0], std::lround(255 * 19.5 / 20), 1);
  EXPECT_NEAR(Pixel(image, 19, 20)[0], std::lround(255 * 9.5 / 20), 1);
}

TEST(Rasterizer, MissingMaterialDataIsAnInputError) {
  const Mesh quad = Quad(0.0);
  Material colors;
  colors.source = Material::Source::kVertexColors;
  EXPECT_THROW(RenderMesh(quad, colors, OrthoFront(), Exact(8)), InputError);
  Material texture;
  texture.source = Material::Source::kTexture;
  EXPECT_THROW(RenderMesh(quad, texture, OrthoFront(), Exact(8)), InputError);
  RenderOptions bad = Exact(8);
  bad.supersample = 0;
  EXPECT_THROW(RenderMesh(quad, Material(), OrthoFront(), bad), InputError);
}

TEST(Rasterizer, LambertFollowsTheLightAngle) {
  const Mesh quad = Quad(0.0);
  Material white;
  white.color = Rgb(1, 1, 1);
  RenderOptions options = Exact(40);
  options.light.ambient = 0.2;
  options.light.diffuse = 0.8;
  // Headlight: the surface faces the light, full diffuse.
  EXPECT_EQ(Pixel(RenderMesh(quad, white, OrthoFront(), options), 20, 20)[0], 255);
  // A world light at 60 degrees from the normal: 0.2 + 0.8 * cos(60) = 0.6.
  options.light.in_camera_frame = false;
  options.light.direction = Eigen::Vector3d(std::sin(M_PI / 3), 0, std::cos(M_PI / 3));
  EXPECT_NEAR(Pixel(RenderMesh(quad, white, OrthoFront(), options), 20, 20)[0], 0.6 * 255, 1);
  // Seen from behind, a two-sided surface is lit on the side we see.
  Camera back = Camera::LookAt(Eigen::Vector3d(0, 0, -5), Eigen::Vector3d::Zero(),
                               Eigen::Vector3d::UnitY(), Camera::Projection::kOrthographic);
  back.ortho_half_height = 2.0;
  options.light = Light();
  EXPECT_EQ(Pixel(RenderMesh(quad, white, back, options), 20, 20)[0], 255);
  options.cull_back_faces = true;
  EXPECT_EQ(Pixel(RenderMesh(quad, white, back, options), 20, 20), Eigen::Vector3i(255, 255, 255));
}

TEST(Rasterizer, SupersamplingSoftensEdges) {
  Mesh quad = Quad(0.0);
  quad.positions.col(0).array() += 0.05;  // Edges a quarter pixel off the pixel grid.
  RenderOptions options = Exact(40);
  options.supersample = 4;
  const Image image = RenderMesh(quad, Flat(Rgb(0, 0, 0)), OrthoFront(), options);
  const int edge = Pixel(image, 10, 20)[0];
  EXPECT_GT(edge, 20);
  EXPECT_LT(edge, 235);
}

// Bounding box of the non-background pixels.
Eigen::Vector4i Covered(const Image& image) {
  Eigen::Vector4i box(image.width, image.height, -1, -1);
  for (int y = 0; y < image.height; ++y) {
    for (int x = 0; x < image.width; ++x) {
      if (Pixel(image, x, y) == Eigen::Vector3i(255, 255, 255)) continue;
      box = Eigen::Vector4i(std::min(box[0], x), std::min(box[1], y), std::max(box[2], x), std::max(box[3], y));
    }
  }
  return box;
}

TEST(Rasterizer, FrameViewFitsTheMeshWithItsMargin) {
  for (double scale : {1e-3, 1.0, 1e3}) {
    Mesh sphere = testing::MakeSphere(16, 24, 1.0 * scale);
    sphere.positions.col(0).array() += 5 * scale;  // Off the origin.
    for (const Camera::Projection projection :
         {Camera::Projection::kOrthographic, Camera::Projection::kPerspective}) {
      for (View view : AllViews()) {
        RenderOptions options = Exact(100);
        options.width = 150;
        const Camera camera = FrameView(sphere.positions, ViewFrame(), ViewYawDeg(view), 1.5,
                                        projection, 0.1);
        const Eigen::Vector4i box = Covered(RenderMesh(sphere, Flat(Rgb(0, 0, 0)), camera, options));
        // The tallest extent fills the usable 80 % of the height: rows 10..89, within 2 px (a
        // polygonal sphere is a little smaller than its vertices' bounding sphere projection).
        EXPECT_NEAR(box[1], 10, 2) << ViewName(view) << " scale " << scale;
        EXPECT_NEAR(box[3], 89, 2) << ViewName(view) << " scale " << scale;
        EXPECT_NEAR(0.5 * (box[0] + box[2]), 74.5, 1.5) << ViewName(view);
      }
    }
  }
}

TEST(Rasterizer, ViewsTurnAboutTheFrameUpAxis) {
  // A flat face in the plane z = 0 looking +z: the profile view sees it edge on.
  const Mesh quad = Quad(0.0);
  Points framed = quad.positions;
  const Camera front = FrameView(framed, ViewFrame(), ViewYawDeg(View::kFront), 1.0);
  const Camera profile = FrameView(framed, ViewFrame(), ViewYawDeg(View::kProfile), 1.0);
  EXPECT_NEAR(front.camera_from_world.row(2).dot(Eigen::Vector3d::UnitZ()), 1.0, 1e-12);
  EXPECT_NEAR(std::abs(profile.camera_from_world.row(2).dot(Eigen::Vector3d::UnitX())), 1.0, 1e-12);
  EXPECT_NEAR(profile.camera_from_world.row(1).dot(Eigen::Vector3d::UnitY()), 1.0, 1e-12);
  // A rotated frame rotates the views with it.
  const Eigen::Matrix3d rotation = Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  const ViewFrame turned = ViewFrame().Rotated(rotation);
  const Camera turned_front = FrameView(framed, turned, 0.0, 1.0);
  EXPECT_NEAR(turned_front.camera_from_world.row(2).dot(rotation.col(2)), 1.0, 1e-12);
}

}  // namespace
}  // namespace facefit

namespace facefit {
namespace {

TEST(Rasterizer, ThreadsDoNotChangeThePicture) {
  const Mesh sphere = testing::MakeSphere(30, 40, 1.0);
  const Camera camera = FrameView(sphere.positions, ViewFrame(), 30.0, 1.0);
  RenderOptions one;
  one.width = 120;
  one.height = 120;
  one.max_threads = 1;
  RenderOptions many = one;
  many.max_threads = 8;
  EXPECT_EQ(RenderMesh(sphere, Material(), camera, one).pixels,
            RenderMesh(sphere, Material(), camera, many).pixels);
}

}  // namespace
}  // namespace facefit
