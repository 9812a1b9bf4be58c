// facefit fit --texture_dir and facefit texture on the command line: the outputs of both paths
// (an FRGC .abs scan with its .ppm photo, and a PLY with vertex colours), their agreement, and
// exit code 2 for bad input.

#include "facefit/pipeline/texture.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <nlohmann/json.hpp>

#include "facefit/io/image.h"
#include "facefit/io/read_mesh.h"
#include "support/test_data.h"

namespace facefit {
namespace {

namespace fs = std::filesystem;
using testing::FacefitBinary;
using testing::RunCommand;

// A 2000-vertex template and a scan of a synthetic face (seed 3) in `format`, written once per
// format.
struct TextureCase {
  std::string dir, template_path, scan_path;
};

TextureCase WriteCase(const std::string& format) {
  TextureCase c;
  c.dir = testing::MakeTempDir("texture_cli");
  c.template_path = c.dir + "/template.obj";
  std::string out;
  EXPECT_EQ(RunCommand(
                FacefitBinary() + " synth-template --resolution=2000 --out_mesh=" + c.template_path,
                &out),
            0)
      << out;
  EXPECT_EQ(RunCommand(FacefitBinary() + " synth-scan --seed=3 --format=" + format +
                           " --out_dir=" + c.dir + "/case",
                       &out),
            0)
      << out;
  c.scan_path = c.dir + "/case/scan." + format;
  return c;
}

// A quick fit (2 x 2 iterations) of the case, as c.dir/fitted.obj.
void FitQuickly(const TextureCase& c) {
  std::string out;
  ASSERT_EQ(
      RunCommand(FacefitBinary() + " fit --template=" + c.template_path + " --scan=" + c.scan_path +
                     " --out_mesh=" + c.dir + "/fitted.obj --stages=2 --iterations_per_stage=2",
                 &out),
      0)
      << out;
}

// Mean absolute difference of two colour tables, of 255.
double MeanColorDifference(const Points& a, const Points& b) {
  return 255.0 * (a - b).cwiseAbs().mean();
}

TEST(TextureCli, FitAndTextureCommandAgreeOnAnFrgcScan) {
  const TextureCase c = WriteCase("abs");
  std::string out;
  const std::string flags = " --atlas_size=256 --stages=3 --iterations_per_stage=3";
  ASSERT_EQ(
      RunCommand(FacefitBinary() + " fit --template=" + c.template_path + " --scan=" + c.scan_path +
                     " --out_mesh=" + c.dir + "/fitted.obj --out_metrics=" + c.dir +
                     "/fit.json --texture_dir=" + c.dir + "/in_fit --report --out_dir=" + c.dir +
                     "/run --report_supersample=1" + flags,
                 &out),
      0)
      << out;
  EXPECT_NE(out.find("texture: from the scan's image"), std::string::npos) << out;
  ASSERT_EQ(RunCommand(FacefitBinary() + " texture --fitted=" + c.dir + "/fitted.obj --scan=" +
                           c.scan_path + " --out_dir=" + c.dir + "/later" + flags,
                       &out),
            0)
      << out;
  for (const char* dir : {"/in_fit", "/later"}) {
    for (const char* name : {"textured.obj", "textured.mtl", "scan_texture.png", "colors.ply",
                             "atlas.png", "atlas.obj", "atlas.mtl"}) {
      EXPECT_TRUE(fs::exists(c.dir + dir + "/" + name)) << dir << "/" << name;
    }
  }
  // The .ppm photo is converted for MeshLab and Blender and referenced from the .mtl.
  const Mesh textured = ReadMesh(c.dir + "/in_fit/textured.obj");
  EXPECT_EQ(fs::path(textured.texture_path).filename(), "scan_texture.png");
  // Per corner where the fit crosses a seam between the photo's charts, else per vertex (the
  // reader keeps one UV per vertex when its corners agree).
  EXPECT_TRUE(textured.has_uvs());
  // The report's Texture section shows the scan, the fit textured by its atlas, and the atlas.
  const std::string html = testing::ReadFile(c.dir + "/run/report/index.html");
  for (const char* image : {"texture_scan.png", "texture_fit_atlas.png", "texture_atlas.png",
                            "texture_scan_image.png"}) {
    EXPECT_NE(html.find(image), std::string::npos) << image;
    EXPECT_TRUE(fs::exists(c.dir + "/run/figures/" + image)) << image;
  }
  const nlohmann::json metrics = nlohmann::json::parse(testing::ReadFile(c.dir + "/fit.json"));
  ASSERT_TRUE(metrics.contains("texture"));
  EXPECT_GT(metrics["texture"]["targets"].get<int>(), 1000);

  // The two paths differ only in the shell system's rest shape (aligned template vs fitted
  // surface) and its size h: the same pairs and targets, a slightly different smoothing. Measured
  // 0.28 of 255 mean (atlases 53 dB apart); 1 of 255 is a third of the colour goal (3 of 255).
  const Mesh in_fit = ReadMesh(c.dir + "/in_fit/colors.ply"),
             later = ReadMesh(c.dir + "/later/colors.ply");
  ASSERT_TRUE(in_fit.has_colors() && later.has_colors());
  EXPECT_LT(MeanColorDifference(in_fit.colors, later.colors), 1.0);
  const Image atlas_in_fit = ReadImage(c.dir + "/in_fit/atlas.png"),
              atlas_later = ReadImage(c.dir + "/later/atlas.png");
  EXPECT_GT(MaskedPsnr(atlas_in_fit, atlas_later, std::vector<bool>(256 * 256, true)), 40.0);
}

TEST(TextureCli, VertexColourScansAndAMissingImageGiveColourOnlyOutputs) {
  const TextureCase c = WriteCase("ply");
  std::string out;
  FitQuickly(c);
  // The PLY names its photo; without it the vertex colours remain, with a warning.
  fs::remove(c.dir + "/case/scan_texture.png");
  ASSERT_EQ(RunCommand(FacefitBinary() + " texture --fitted=" + c.dir + "/fitted.obj --scan=" +
                           c.scan_path + " --out_dir=" + c.dir + "/colours --atlas_size=128",
                       &out),
            0)
      << out;
  EXPECT_NE(out.find("texture warning"), std::string::npos) << out;
  EXPECT_NE(out.find("from the scan's vertex colours"), std::string::npos) << out;
  const Image atlas = ReadImage(c.dir + "/colours/atlas.png");
  int black = 0;
  for (size_t p = 0; p < atlas.pixels.size(); p += 3) {
    black += atlas.pixels[p] < 10 && atlas.pixels[p + 1] < 10 && atlas.pixels[p + 2] < 10;
  }
  EXPECT_EQ(black, 0);
  EXPECT_FALSE(ReadMesh(c.dir + "/colours/textured.obj").has_uvs());
}

TEST(TextureCli, ReadsAVrmlImageTexture) {
  const TextureCase c = WriteCase("wrl");
  std::string out;
  ASSERT_EQ(RunCommand(FacefitBinary() + " fit --template=" + c.template_path +
                           " --scan=" + c.scan_path + " --out_mesh=" + c.dir +
                           "/fitted.obj --stages=2 --iterations_per_stage=2 --texture_dir=" +
                           c.dir + "/tex --atlas_size=128",
                       &out),
            0)
      << out;
  EXPECT_NE(out.find("texture: from the scan's image"), std::string::npos) << out;
  EXPECT_EQ(ReadImage(c.dir + "/tex/atlas.png").width, 128);
}

// A scan whose UVs are stored v-down (glTF's convention) textures like the original with
// --scan_uv_v_down, and upside down without it.
TEST(TextureCli, ScanUvVDownFlipsTheScansUvs) {
  const TextureCase c = WriteCase("obj");
  Mesh flipped = ReadMesh(c.scan_path);
  flipped.uvs.col(1) = (1.0 - flipped.uvs.col(1).array()).matrix();
  WriteMesh(c.dir + "/case/flipped.obj", flipped);
  std::string out;
  FitQuickly(c);
  const std::string base = FacefitBinary() + " texture --fitted=" + c.dir +
                           "/fitted.obj --atlas_size=64 --out_dir=" + c.dir;
  ASSERT_EQ(RunCommand(base + "/original --scan=" + c.scan_path, &out), 0) << out;
  ASSERT_EQ(RunCommand(base + "/flag --scan=" + c.dir + "/case/flipped.obj --scan_uv_v_down", &out),
            0)
      << out;
  ASSERT_EQ(RunCommand(base + "/no_flag --scan=" + c.dir + "/case/flipped.obj", &out), 0) << out;
  const Points original = ReadMesh(c.dir + "/original/colors.ply").colors;
  EXPECT_LT(MeanColorDifference(ReadMesh(c.dir + "/flag/colors.ply").colors, original), 0.01);
  EXPECT_GT(MeanColorDifference(ReadMesh(c.dir + "/no_flag/colors.ply").colors, original), 5.0);
}

TEST(TextureCli, BadInputExitsWithCodeTwo) {
  const TextureCase c = WriteCase("obj");
  const std::string base =
      FacefitBinary() + " texture --fitted=" + c.template_path + " --out_dir=" + c.dir + "/out";
  std::string out;
  EXPECT_EQ(RunCommand(base + " --scan=" + c.scan_path + " --atlas_size=32", &out), 2) << out;
  EXPECT_NE(out.find("--atlas_size"), std::string::npos) << out;
  EXPECT_EQ(RunCommand(base + " --scan=" + c.scan_path + " --atlas_size=9000", &out), 2) << out;
  // A scan with neither colours nor a texture.
  Mesh bare = ReadMesh(c.scan_path);
  bare.colors.resize(0, 3);
  bare.uvs.resize(0, 2);
  bare.uv_triangles.resize(0, 3);
  bare.texture_path.clear();
  WriteMesh(c.dir + "/bare.ply", bare);
  EXPECT_EQ(RunCommand(base + " --scan=" + c.dir + "/bare.ply", &out), 2) << out;
  EXPECT_NE(out.find(c.dir + "/bare.ply"), std::string::npos) << out;
  EXPECT_NE(out.find("vertex colours or a readable texture image"), std::string::npos) << out;
  EXPECT_EQ(
      RunCommand(FacefitBinary() + " texture --scan=" + c.scan_path + " --out_dir=" + c.dir, &out),
      2)
      << out;
  EXPECT_NE(out.find("--fitted"), std::string::npos) << out;
  // Outputs never overwrite inputs: a fit named like an output, in the output folder.
  fs::create_directories(c.dir + "/clash");
  fs::copy_file(c.template_path, c.dir + "/clash/atlas.obj");
  EXPECT_EQ(RunCommand(FacefitBinary() + " texture --fitted=" + c.dir + "/clash/atlas.obj --scan=" +
                           c.scan_path + " --out_dir=" + c.dir + "/clash",
                       &out),
            2)
      << out;
  EXPECT_NE(out.find("atlas.obj"), std::string::npos) << out;
}

TEST(BenchTextureCli, RefusesUnknownSectionsAndCaseCounts) {
  std::string out;
  EXPECT_EQ(
      RunCommand(FacefitBinary() + " bench-texture --bench_texture_sets=synthetic,colour", &out), 2)
      << out;
  EXPECT_NE(out.find("'colour'"), std::string::npos) << out;
  EXPECT_EQ(RunCommand(FacefitBinary() + " bench-texture --bench_texture_cases=0", &out), 2) << out;
}

}  // namespace
}  // namespace facefit
