// facefit align on files: outputs, the JSON it writes, and the exit-code contract.

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "facefit/io/read_mesh.h"
#include "facefit/io/transform_json.h"
#include "facefit/synth/face_model.h"
#include "facefit/synth/synth_case.h"
#include "support/test_data.h"

namespace facefit {
namespace {

using testing::FacefitBinary;
using testing::RunCommand;

// Writes a 3000-vertex synthetic template and a scan of its own (mean) face with scalp, hair,
// neck and shoulders, in centimetres, into a fresh directory, once.
struct Files {
  std::string dir, template_path, scan_path;
  Sim3 truth;  // scan_from_template.
  int template_vertices = 0;
};

const Files& TestFiles() {
  static const Files files = [] {
    Files f;
    f.dir = testing::MakeTempDir("align_cli");
    TemplateOptions template_options;
    template_options.target_vertices = 3000;
    const FaceModel model(template_options);
    f.template_path = f.dir + "/template.obj";
    WriteMesh(f.template_path, model.template_mesh());
    f.template_vertices = model.num_vertices();
    SynthFaceOptions face;
    face.mean_identity = true;
    CaseOptions case_options;
    case_options.unit = "cm";
    case_options.scanner.rows = 240;
    case_options.scanner.cols = 320;
    case_options.scanner.pixel_size_mm = 1.3;
    const ScanCase scan_case = MakeSynthScanCase(model, face, case_options, 11);
    f.scan_path = f.dir + "/scan.ply";
    WriteMesh(f.scan_path, scan_case.scan);
    f.truth = scan_case.scan_from_template;
    return f;
  }();
  return files;
}

std::string AlignCommand(const Files& f) {
  return FacefitBinary() + " align --template=" + f.template_path + " --scan=" + f.scan_path;
}

TEST(AlignCommand, WritesTheTransformAndTheMovedTemplate) {
  const Files& f = TestFiles();
  const std::string json_path = f.dir + "/x.json", mesh_path = f.dir + "/aligned.obj";
  std::string out;
  ASSERT_EQ(RunCommand(AlignCommand(f) + " --out_mesh=" + mesh_path + " --out_transform=" +
                           json_path, &out),
            0)
      << out;
  EXPECT_NE(out.find("align: scale"), std::string::npos) << out;
  EXPECT_NE(out.find("converged yes"), std::string::npos) << out;

  std::ifstream in(json_path);
  const nlohmann::json json = nlohmann::json::parse(in);
  for (const char* key : {"scale", "rotation", "translation", "rms_history", "iterations",
                          "converged", "seconds"}) {
    EXPECT_TRUE(json.contains(key)) << key;
  }
  EXPECT_EQ(json["rotation"].size(), 3u);
  EXPECT_EQ(json["rotation"][0].size(), 3u);
  EXPECT_EQ(json["rms_history"].size(), json["iterations"].get<size_t>());
  const Sim3 pose = Sim3FromJson(json, json_path);
  EXPECT_NEAR(pose.scale / f.truth.scale, 1.0, 0.02);
  EXPECT_LT(RotationAngleDeg(pose.rotation, f.truth.rotation), 2.0);

  // The moved template keeps the template's vertex order: vertex i is pose * template vertex i.
  const Mesh tmpl = ReadMesh(f.template_path);
  const Mesh aligned = ReadMesh(mesh_path);
  ASSERT_EQ(aligned.num_vertices(), f.template_vertices);
  const Points expected = pose.Apply(tmpl.positions);
  // OBJ stores shortest round-trip doubles, so the positions come back exactly up to the JSON's.
  EXPECT_LT((aligned.positions - expected).cwiseAbs().maxCoeff(), 1e-9 * pose.scale * 100.0);
}

TEST(AlignCommand, ReportWritesTheRunDirectoryWithItsPage) {
  const Files& f = TestFiles();
  const std::string run = f.dir + "/align_run";
  std::string out;
  ASSERT_EQ(RunCommand(AlignCommand(f) + " --out_transform=" + run + "_x.json --out_dir=" + run +
                           " --report --report_image_width=120 --report_image_height=140",
                       &out),
            0)
      << out;
  EXPECT_NE(out.find("report: "), std::string::npos) << out;
  for (const char* name : {"align.json", "aligned.obj", "template.obj", "flags.txt",
                           "report/index.html", "report/align_rms.svg"}) {
    EXPECT_TRUE(std::filesystem::is_regular_file(std::filesystem::path(run) / name))
        << name << "\n" << out;
  }
}

TEST(AlignCommand, PaperFlagfileRunsThePaperConfiguration) {
  const Files& f = TestFiles();
  const std::string flagfile =
      (std::filesystem::path(__FILE__).parent_path() / "../../configs/paper.flags").string();
  ASSERT_TRUE(std::filesystem::is_regular_file(flagfile)) << flagfile;
  std::string out;
  EXPECT_EQ(RunCommand(AlignCommand(f) + " --flagfile=" + flagfile + " --max_iterations=5", &out),
            0)
      << out;
  EXPECT_NE(out.find("5 iterations"), std::string::npos) << out;
}

TEST(AlignCommand, BadFlagValuesAreExit2NamingTheFlag) {
  const Files& f = TestFiles();
  const std::pair<std::string, std::string> cases[] = {
      {"--residual=point_to_line", "--residual"},
      {"--loss=l1", "none|huber|cauchy|soft_l1|arctan|tukey"},
      {"--scale_bounds=2,1", "--scale_bounds"},
      {"--scale_bounds=abc", "--scale_bounds"},
      {"--trim_fraction=1", "--trim_fraction"},
      {"--init=random", "--init"},
      {"--solver=gauss", "--solver"},
      {"--loss_scale=0", "--loss_scale"},
  };
  for (const auto& [flag, expected] : cases) {
    std::string out;
    EXPECT_EQ(RunCommand(AlignCommand(f) + " " + flag, &out), 2) << flag << ": " << out;
    EXPECT_NE(out.find(expected), std::string::npos) << flag << ": " << out;
  }
}

TEST(AlignCommand, RefusesToOverwriteAnInputAndMissingInputs) {
  const Files& f = TestFiles();
  std::string out;
  EXPECT_EQ(RunCommand(AlignCommand(f) + " --out_mesh=" + f.scan_path, &out), 2) << out;
  EXPECT_EQ(RunCommand(FacefitBinary() + " align --scan=" + f.scan_path, &out), 2) << out;
  EXPECT_NE(out.find("--template"), std::string::npos) << out;
  EXPECT_EQ(RunCommand(FacefitBinary() + " align --template=" + f.template_path +
                           " --scan=" + f.dir + "/missing.ply", &out),
            2)
      << out;
}

TEST(AlignCommand, HelpListsEveryLossOfTheTable) {
  std::string out;
  EXPECT_EQ(RunCommand(FacefitBinary() + " align --help", &out), 0);
  EXPECT_NE(out.find("Options are: none|huber|cauchy|soft_l1|arctan|tukey"), std::string::npos)
      << out;
  EXPECT_NE(out.find("--out_transform"), std::string::npos) << out;
}

}  // namespace
}  // namespace facefit
