// The synthetic-data commands: synth-template, synth-scan, scan-mesh, synth-sequence, bench-scan.

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <nlohmann/json.hpp>

#include "facefit/io/landmarks.h"
#include "facefit/io/read_mesh.h"
#include "facefit/io/transform_json.h"
#include "support/test_data.h"

namespace facefit {
namespace {

namespace fs = std::filesystem;

using testing::Outcome;
using testing::RunFacefit;

// Small and fast: a 2000-vertex face on a 120 x 160 scanner with the default field of view.
const char* kSmall = "--resolution=2000 --scanner_rows=120 --scanner_cols=160 --scanner_pixel_mm=2.8";

TEST(SynthTemplate, WritesMeshLandmarksAndTexture) {
  const std::string dir = testing::MakeTempDir("synth_template");
  const Outcome outcome = RunFacefit("synth-template --out_mesh=" + dir + "/T.obj --resolution=1000");
  ASSERT_EQ(outcome.exit_code, 0) << outcome.output;
  const Mesh mesh = ReadMesh(dir + "/T.obj");
  EXPECT_NEAR(mesh.num_vertices(), 1000, 50);
  EXPECT_TRUE(mesh.has_uvs());
  EXPECT_FALSE(mesh.texture_path.empty());
  EXPECT_TRUE(fs::exists(dir + "/T_texture.png"));
  const std::vector<int> landmarks = ReadVertexIndexList(dir + "/T.landmarks.txt");
  EXPECT_GE(landmarks.size(), 10u);
  for (int v : landmarks) EXPECT_LT(v, mesh.num_vertices());
  EXPECT_NE(testing::ReadFile(dir + "/T.landmarks.txt").find("nose_tip"), std::string::npos);
}

TEST(SynthTemplate, RefusesBadArguments) {
  EXPECT_EQ(RunFacefit("synth-template").exit_code, 2);
  const std::string dir = testing::MakeTempDir("synth_template_bad");
  EXPECT_EQ(RunFacefit("synth-template --out_mesh=" + dir + "/T.stl").exit_code, 2);
  EXPECT_EQ(RunFacefit("synth-template --out_mesh=" + dir + "/T.obj --resolution=10").exit_code, 2);
}

TEST(SynthScan, SameSeedGivesTheSameBytes) {
  const std::string dir = testing::MakeTempDir("synth_scan");
  const std::string flags = std::string(kSmall) + " --seed=5 --expression=jaw_open:0.5,blink:1";
  ASSERT_EQ(RunFacefit("synth-scan " + flags + " --out_dir=" + dir + "/a").exit_code, 0);
  ASSERT_EQ(RunFacefit("synth-scan " + flags + " --out_dir=" + dir + "/b").exit_code, 0);
  int files = 0;
  for (const auto& entry : fs::directory_iterator(dir + "/a")) {
    const std::string name = entry.path().filename().string();
    if (name == "case.json") continue;  // Records its own --out_dir.
    EXPECT_EQ(testing::ReadFile(entry.path().string()), testing::ReadFile(dir + "/b/" + name)) << name;
    ++files;
  }
  EXPECT_GE(files, 7);
  const nlohmann::json a = nlohmann::json::parse(testing::ReadFile(dir + "/a/case.json"));
  nlohmann::json b = nlohmann::json::parse(testing::ReadFile(dir + "/b/case.json"));
  b["command"]["flags"]["out_dir"] = a["command"]["flags"]["out_dir"];
  EXPECT_EQ(a, b);
  EXPECT_EQ(a["face"]["expression"]["jaw_open"], 0.5);
}

TEST(SynthScan, WritesEveryFormatAndUnit) {
  const std::string dir = testing::MakeTempDir("synth_scan_formats");
  for (const std::string format : {"obj", "abs", "wrl"}) {
    const Outcome outcome = RunFacefit("synth-scan " + std::string(kSmall) + " --format=" + format +
                                " --unit=m --out_dir=" + dir + "/" + format);
    ASSERT_EQ(outcome.exit_code, 0) << outcome.output;
    const Mesh scan = ReadMesh(dir + "/" + format + "/scan." + format);
    EXPECT_GT(scan.num_vertices(), 1000) << format;
    // Metres: a head a metre from the camera.
    EXPECT_LT(scan.positions.col(2).maxCoeff(), -0.5) << format;
    EXPECT_GT(scan.positions.col(2).minCoeff(), -2.0) << format;
    EXPECT_NEAR(ReadSim3Json(dir + "/" + format + "/ground_truth.json").scale, 1e-3, 1e-15);
  }
}

TEST(SynthScan, RefusesBadFlags) {
  const std::string dir = testing::MakeTempDir("synth_scan_bad");
  const std::string base = "synth-scan " + std::string(kSmall) + " --out_dir=" + dir;
  EXPECT_EQ(RunFacefit(base + " --format=stl").exit_code, 2);
  EXPECT_EQ(RunFacefit(base + " --expression=grin:1").exit_code, 2);
  EXPECT_EQ(RunFacefit(base + " --expression=jaw_open:3").exit_code, 2);
  EXPECT_EQ(RunFacefit(base + " --unit=inch").exit_code, 2);
  EXPECT_EQ(RunFacefit(base + " --noise_sigma=-1").exit_code, 2);
  EXPECT_EQ(RunFacefit(base + " --color=plaid").exit_code, 2);
  EXPECT_EQ(RunFacefit("synth-scan " + std::string(kSmall)).exit_code, 2);  // No --out_dir.
  const Outcome outcome = RunFacefit(base + " --max_rotation_deg=400");
  EXPECT_EQ(outcome.exit_code, 2);
  EXPECT_NE(outcome.output.find("max_rotation_deg"), std::string::npos) << outcome.output;
}

TEST(ScanMesh, ScansAGivenMeshAndItsGroundTruthIsTheMeshMoved) {
  const std::string dir = testing::MakeTempDir("scan_mesh");
  ASSERT_EQ(RunFacefit("synth-template --resolution=1500 --out_mesh=" + dir + "/face.ply").exit_code, 0);
  const Outcome outcome = RunFacefit("scan-mesh --mesh=" + dir + "/face.ply --scanner_rows=120 --scanner_cols=160 "
                              "--scanner_pixel_mm=2.8 --seed=3 --unit=cm --out_dir=" + dir + "/case");
  ASSERT_EQ(outcome.exit_code, 0) << outcome.output;
  const Mesh face = ReadMesh(dir + "/face.ply");
  const Mesh truth = ReadMesh(dir + "/case/ground_truth.ply");
  const Sim3 transform = ReadSim3Json(dir + "/case/ground_truth.json");
  EXPECT_NEAR(transform.scale, 0.1, 1e-15);
  EXPECT_LT((transform.Apply(face.positions) - truth.positions).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_EQ(RunFacefit("scan-mesh --out_dir=" + dir + "/none").exit_code, 2);
  EXPECT_EQ(RunFacefit("scan-mesh --mesh=" + dir + "/missing.obj --out_dir=" + dir + "/none").exit_code, 2);
}

TEST(ScanMesh, ScansASimulatedMeshMonkFace) {
  FACEFIT_REQUIRE_SHARED_DATA();
  const std::string dir = testing::MakeTempDir("scan_mesh_simpop");
  const std::string mesh = testing::SharedDataDir() + "/meshmonk/simulated_faces/SIMPOP_01.obj";
  const Outcome outcome = RunFacefit("scan-mesh --mesh=" + mesh + " --scanner_rows=120 --scanner_cols=160 "
                              "--scanner_pixel_mm=2.8 --out_dir=" + dir);
  ASSERT_EQ(outcome.exit_code, 0) << outcome.output;
  const nlohmann::json parameters = nlohmann::json::parse(testing::ReadFile(dir + "/case.json"));
  EXPECT_EQ(parameters["face"]["mesh_unit"], "mm");
  EXPECT_GT(parameters["counts"]["valid_pixels_by_label"]["face"].get<int>(), 1000);
}

TEST(SynthSequence, WritesFramesWithOnePose) {
  const std::string dir = testing::MakeTempDir("synth_sequence_cmd");
  const Outcome outcome = RunFacefit(
      "synth-sequence " + std::string(kSmall) +
      " --num_frames=3 --fps=30 --expression=jaw_open:0:1,smile_left:0.5 --out_dir=" + dir);
  ASSERT_EQ(outcome.exit_code, 0) << outcome.output;
  const nlohmann::json sequence = nlohmann::json::parse(testing::ReadFile(dir + "/sequence.json"));
  EXPECT_EQ(sequence["frames"], 3);
  EXPECT_EQ(sequence["frame_list"].size(), 3u);
  const Sim3 first = ReadSim3Json(dir + "/frame_00000/ground_truth.json");
  const Sim3 final_pose = ReadSim3Json(dir + "/frame_00002/ground_truth.json");
  EXPECT_EQ(first.rotation, final_pose.rotation);  // A fixed camera: one similarity for all frames.
  EXPECT_EQ(first.translation, final_pose.translation);
  EXPECT_NE(testing::ReadFile(dir + "/frame_00000/ground_truth.ply"), testing::ReadFile(dir + "/frame_00002/ground_truth.ply"));
  const nlohmann::json last = nlohmann::json::parse(testing::ReadFile(dir + "/frame_00002/case.json"));
  EXPECT_DOUBLE_EQ(last["time_s"].get<double>(), 2.0 / 30.0);
  EXPECT_DOUBLE_EQ(last["face"]["expression"]["jaw_open"].get<double>(), 1.0);
  EXPECT_EQ(RunFacefit("synth-sequence " + std::string(kSmall) +
                       " --num_frames=0 --out_dir=" + dir + "/bad")
                .exit_code,
            2);
}

TEST(BenchScan, PrintsATable) {
  const Outcome outcome =
      RunFacefit("bench-scan --bench_scan_vertices=1000 --bench_scan_repeats=1 --bench_scan_brute_rays=20");
  ASSERT_EQ(outcome.exit_code, 0) << outcome.output;
  EXPECT_NE(outcome.output.find("speed-up over brute force"), std::string::npos) << outcome.output;
}

}  // namespace
}  // namespace facefit
