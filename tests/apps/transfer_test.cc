// facefit transfer and facefit rig on the command line: outputs per expression in the target's
// frame, the glTF rig (validated by the Khronos validator, loaded back through tinygltf), the
// rig's targets equal to `transfer` onto the rig's own fit, and exit code 2 for bad input.

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <filesystem>
#include <fstream>

#include "facefit/geometry/sim3.h"
#include "facefit/io/gltf.h"
#include "facefit/io/read_mesh.h"
#include "facefit/render/viewer.h"
#include "support/gltf_validator.h"
#include "support/test_data.h"
#include "support/viewer_check.h"

namespace facefit {
namespace {

namespace fs = std::filesystem;
using testing::FacefitBinary;
using testing::RunCommand;

// Exact transfers leave round-off; the files hold 17 significant digits (OBJ writer), floats in
// the .glb 7: 1e-9 and 1e-6 of the diagonal.
constexpr double kFileExact = 1e-9;
constexpr double kFloatExact = 1e-6;

double Diagonal(const Points& p) { return (p.colwise().maxCoeff() - p.colwise().minCoeff()).norm(); }
double MaxError(const Points& a, const Points& b) { return (a - b).rowwise().norm().maxCoeff(); }

// The synthetic template (2000 vertices, openings), two expressions of it, and a scan.
struct RigCase {
  std::string dir, neutral, expressions, scan;
  Mesh neutral_mesh;
  std::vector<Points> shapes;
};

RigCase WriteRigCase(bool with_scan) {
  RigCase c;
  c.dir = testing::MakeTempDir("transfer_cli");
  c.neutral = c.dir + "/neutral.obj";
  c.expressions = c.dir + "/expressions";
  std::string out;
  EXPECT_EQ(RunCommand(FacefitBinary() + " synth-template --resolution=2000 --out_mesh=" + c.neutral, &out), 0) << out;
  c.neutral_mesh = ReadMesh(c.neutral);
  fs::create_directories(c.expressions);
  const Eigen::RowVector3d center = c.neutral_mesh.positions.colwise().mean();
  for (int k = 0; k < 2; ++k) {
    Mesh expression = c.neutral_mesh;
    for (int i = 0; i < expression.num_vertices(); ++i) {
      const Eigen::RowVector3d p = expression.positions.row(i) - center;
      if (k == 0 && p.y() < -20.0) expression.positions(i, 1) -= 0.2 * (-20.0 - p.y());  // Jaw drops.
      if (k == 1) expression.positions(i, 0) += 3.0 * std::exp(-p.squaredNorm() / 800.0);  // Puff.
    }
    c.shapes.push_back(expression.positions);
    WriteMesh(c.expressions + (k == 0 ? "/jaw.obj" : "/puff.obj"), expression);
  }
  c.scan = c.dir + "/scan/scan.ply";
  if (with_scan) {
    EXPECT_EQ(RunCommand(FacefitBinary() + " synth-scan --out_dir=" + c.dir + "/scan --seed=4", &out), 0)
        << out;
  }
  return c;
}

TEST(TransferCli, OntoASimilarityOfTheNeutralEachExpressionIsThatSimilarityOfItself) {
  const RigCase c = WriteRigCase(/*with_scan=*/false);
  Sim3 frame;
  frame.scale = 1e-3;  // A template in mm onto a target in m.
  frame.rotation = Eigen::AngleAxisd(0.5, Eigen::Vector3d::UnitY()).toRotationMatrix();
  frame.translation = Eigen::Vector3d(0.1, 0.2, 1.5);
  Mesh target = c.neutral_mesh;
  target.positions = frame.Apply(c.neutral_mesh.positions);
  WriteMesh(c.dir + "/target.obj", target);
  std::string out;
  ASSERT_EQ(RunCommand(FacefitBinary() + " transfer --source_neutral=" + c.neutral +
                           " --source_expressions=" + c.expressions + " --target=" + c.dir +
                           "/target.obj --out_dir=" + c.dir + "/out --out_glb=" + c.dir +
                           "/rig.glb --rig_unit=m",
                       &out),
            0)
      << out;
  EXPECT_NE(out.find("2 expressions"), std::string::npos) << out;
  for (int k = 0; k < 2; ++k) {
    const Mesh result = ReadMesh(c.dir + (k == 0 ? "/out/jaw.obj" : "/out/puff.obj"));
    EXPECT_EQ(result.triangles, target.triangles);
    const Points expected = frame.Apply(c.shapes[k]);
    EXPECT_LT(MaxError(result.positions, expected), kFileExact * Diagonal(expected));
  }
  const MorphRig rig = ReadRigGlb(c.dir + "/rig.glb");
  EXPECT_EQ(rig.base.num_vertices(), target.num_vertices());
  EXPECT_EQ(rig.target_names, (std::vector<std::string>{"jaw", "puff"}));
  EXPECT_DOUBLE_EQ(rig.metres_per_unit, 1.0);
  EXPECT_LT(MaxError(rig.targets[0], frame.Apply(c.shapes[0])), kFloatExact * Diagonal(target.positions));
  FACEFIT_EXPECT_VALID_GLTF(c.dir + "/rig.glb");
  fs::remove_all(c.dir);
}

// The rig fits the scan, transfers, bakes the scan's texture, and packs; `transfer` onto the
// rig's own fit gives the same morph targets, so the two commands agree.
TEST(RigCli, FitsTransfersAndWritesAValidRigThatTransferAgreesWith) {
  const RigCase c = WriteRigCase(/*with_scan=*/true);
  std::string out;
  ASSERT_EQ(RunCommand(FacefitBinary() + " rig --template=" + c.neutral + " --scan=" + c.scan +
                           " --expressions=" + c.expressions + " --out=" + c.dir + "/rig.glb --out_mesh=" +
                           c.dir + "/fitted.obj --stages=2 --iterations_per_stage=3",
                       &out),
            0)
      << out;
  EXPECT_NE(out.find("verdict"), std::string::npos) << out;
  const MorphRig rig = ReadRigGlb(c.dir + "/rig.glb");
  const Mesh fitted = ReadMesh(c.dir + "/fitted.obj");
  ASSERT_EQ(rig.base.num_vertices(), c.neutral_mesh.num_vertices());
  ASSERT_EQ(rig.targets.size(), 2u);
  EXPECT_LT(MaxError(rig.base.positions, fitted.positions), kFloatExact * Diagonal(fitted.positions));
  EXPECT_DOUBLE_EQ(rig.metres_per_unit, 0.001);  // --rig_unit's default: mm.
  // The scan is coloured, so the rig carries its atlas in the template's UV layout.
  EXPECT_EQ(rig.texture.width, 1024);
  EXPECT_NE(out.find("texture: from the scan's"), std::string::npos) << out;
  ASSERT_EQ(RunCommand(FacefitBinary() + " transfer --source_neutral=" + c.neutral +
                           " --source_expressions=" + c.expressions + " --target=" + c.dir +
                           "/fitted.obj --out_dir=" + c.dir + "/out",
                       &out),
            0)
      << out;
  for (int k = 0; k < 2; ++k) {
    const Mesh result = ReadMesh(c.dir + (k == 0 ? "/out/jaw.obj" : "/out/puff.obj"));
    // The fit's own expression moved the face: the target is not the neutral.
    EXPECT_GT(MaxError(result.positions, fitted.positions), 1.0);
    EXPECT_LT(MaxError(rig.targets[k], result.positions), kFloatExact * Diagonal(fitted.positions));
  }
  FACEFIT_EXPECT_VALID_GLTF(c.dir + "/rig.glb");
  fs::remove_all(c.dir);
}

// --report: the run directory and report of the fit, whose 3D view has the rig with one slider
// per target (found through --out in flags.txt).
TEST(RigCli, ReportShowsTheRigWithASliderPerTarget) {
  const RigCase c = WriteRigCase(/*with_scan=*/true);
  std::string out;
  ASSERT_EQ(RunCommand(FacefitBinary() + " rig --template=" + c.neutral + " --scan=" + c.scan +
                           " --expressions=" + c.expressions + " --out=" + c.dir +
                           "/my_rig.glb --report --out_dir=" + c.dir +
                           "/run --stages=2 --iterations_per_stage=3 --report_supersample=1",
                       &out),
            0)
      << out;
  EXPECT_TRUE(fs::is_regular_file(c.dir + "/run/report/index.html")) << out;
  EXPECT_TRUE(fs::is_regular_file(c.dir + "/run/fitted.obj"));
  if (!ViewerBuilt()) FACEFIT_SKIP_WITHOUT_NODE_TOOL(ViewerBuildNote());
  const nlohmann::json scene = testing::ReadViewerScene(c.dir + "/run/report/viewer.html");
  ASSERT_TRUE(scene.is_object()) << out;
  const nlohmann::json* rig = nullptr;
  for (const nlohmann::json& layer : scene["layers"]) {
    if (layer["id"] == "rig") rig = &layer;
  }
  ASSERT_NE(rig, nullptr) << scene["layers"].size();
  ASSERT_EQ((*rig)["morphs"].size(), 2u);
  EXPECT_EQ((*rig)["morphs"][0]["name"], "jaw");
  EXPECT_EQ((*rig)["morphs"][1]["name"], "puff");
  EXPECT_TRUE(rig->contains("texture"));  // The atlas through the template's UVs.
  fs::remove_all(c.dir);
}

TEST(TransferCli, BadInputIsExitTwoNamingTheFileAndTheCounts) {
  const RigCase c = WriteRigCase(/*with_scan=*/false);
  std::string out;
  const std::string base = FacefitBinary() + " transfer --source_neutral=" + c.neutral + " --out_dir=" + c.dir + "/out";
  // A target of another vertex count.
  Mesh fewer;  // Positions and triangles only: the attributes would have the old count.
  fewer.positions = c.neutral_mesh.positions;
  fewer.triangles = c.neutral_mesh.triangles;
  fewer.positions.conservativeResize(fewer.num_vertices() - 1, 3);
  fewer.triangles.conservativeResize(fewer.num_triangles() - 50, 3);
  const int max_index = fewer.triangles.maxCoeff();
  ASSERT_LT(max_index, fewer.num_vertices());
  WriteMesh(c.dir + "/fewer.obj", fewer);
  EXPECT_EQ(RunCommand(base + " --source_expressions=" + c.expressions + " --target=" + c.dir + "/fewer.obj", &out), 2);
  EXPECT_NE(out.find("fewer.obj: expected " + std::to_string(c.neutral_mesh.num_vertices()) + " vertices"),
            std::string::npos) << out;
  EXPECT_NE(out.find("found " + std::to_string(fewer.num_vertices())), std::string::npos) << out;
  // An expression of another vertex count, named with both counts.
  WriteMesh(c.dir + "/odd.obj", fewer);
  EXPECT_EQ(RunCommand(base + " --source_expressions=" + c.dir + "/odd.obj --target=" + c.neutral, &out), 2);
  EXPECT_NE(out.find("odd.obj: expected " + std::to_string(c.neutral_mesh.num_vertices())), std::string::npos) << out;
  // An expression that does not parse names its line.
  fs::create_directories(c.dir + "/broken");
  { std::ofstream(c.dir + "/broken/bad.obj") << "v 0 0 0\nv 1 0 0\nv 0 x 0\nf 1 2 3\n"; }
  EXPECT_EQ(RunCommand(base + " --source_expressions=" + c.dir + "/broken --target=" + c.neutral, &out), 2);
  EXPECT_NE(out.find("bad.obj:3"), std::string::npos) << out;
  // An empty folder.
  fs::create_directories(c.dir + "/empty");
  EXPECT_EQ(RunCommand(base + " --source_expressions=" + c.dir + "/empty --target=" + c.neutral, &out), 2);
  EXPECT_NE(out.find("empty"), std::string::npos) << out;
  // Writing over an input: --out_dir is the expressions folder.
  EXPECT_EQ(RunCommand(FacefitBinary() + " transfer --source_neutral=" + c.neutral + " --source_expressions=" +
                           c.expressions + " --target=" + c.neutral + " --out_dir=" + c.expressions,
                       &out),
            2);
  EXPECT_NE(out.find("jaw.obj"), std::string::npos) << out;
  // The rig: a bad unit and a non-.glb output.
  EXPECT_EQ(RunCommand(base + " --source_expressions=" + c.expressions + " --target=" + c.neutral +
                           " --out_glb=" + c.dir + "/r.glb --rig_unit=furlong", &out), 2);
  EXPECT_NE(out.find("--rig_unit"), std::string::npos) << out;
  EXPECT_EQ(RunCommand(FacefitBinary() + " rig --template=" + c.neutral + " --scan=" + c.neutral +
                           " --expressions=" + c.expressions + " --out=" + c.dir + "/rig.obj", &out), 2);
  EXPECT_NE(out.find(".glb"), std::string::npos) << out;
  fs::remove_all(c.dir);
}

// The real template: ICT's expressions onto its own neutral come back exactly (eight of the 57
// here, for the suite's time; bench-transfer measures all of them), and their rig passes the
// validator with the names of the files.
TEST(TransferCli, IctsExpressionsOntoItsNeutralComeBackExactly) {
  FACEFIT_REQUIRE_SHARED_DATA();
  const std::string ict = testing::SharedDataDir() + "/ict-face";
  const std::string dir = testing::MakeTempDir("transfer_ict");
  const std::vector<std::string> names = {"jawOpen", "mouthSmile_L", "eyeBlink_R", "browInnerUp_L",
                                          "mouthFunnel", "cheekPuff_R", "noseSneer_L", "mouthClose"};
  std::string list;
  for (const std::string& name : names) list += (list.empty() ? "" : ",") + ict + "/expressions/" + name + ".obj";
  std::string out;
  ASSERT_EQ(RunCommand(FacefitBinary() + " transfer --source_neutral=" + ict + "/neutral.obj --source_expressions=" +
                           list + " --target=" + ict + "/neutral.obj --out_dir=" + dir +
                           "/out --out_glb=" + dir + "/ict.glb --rig_unit=cm",
                       &out),
            0)
      << out;
  double worst = 0.0;
  for (const std::string& name : names) {
    const Mesh source = ReadMesh(ict + "/expressions/" + name + ".obj");
    const Mesh result = ReadMesh(dir + "/out/" + name + ".obj");
    worst = std::max(worst, MaxError(result.positions, source.positions) / Diagonal(source.positions));
  }
  EXPECT_LT(worst, 1e-8);  // The bound (relative); ~1e-13 seen.
  const MorphRig rig = ReadRigGlb(dir + "/ict.glb");
  EXPECT_EQ(rig.target_names, names);
  EXPECT_EQ(rig.base.num_vertices(), 9409);
  FACEFIT_EXPECT_VALID_GLTF(dir + "/ict.glb");
  fs::remove_all(dir);
}

}  // namespace
}  // namespace facefit
