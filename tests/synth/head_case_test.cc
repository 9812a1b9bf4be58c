#include "facefit/synth/head_case.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "facefit/geometry/closest_point.h"
#include "facefit/io/obj.h"
#include "facefit/io/read_mesh.h"
#include "facefit/synth/face_model.h"
#include "facefit/util/errors.h"
#include "support/expect_input_error.h"
#include "support/face_template.h"
#include "support/test_data.h"

namespace facefit {
namespace {

namespace fs = std::filesystem;

void WriteFloats(const std::string& path, const std::vector<float>& values) {
  std::ofstream out(path, std::ios::binary);
  out.write(reinterpret_cast<const char*>(values.data()), values.size() * sizeof(float));
}

// A head folder in the ict-head layout made from the synthetic template: 2 identity modes (a
// widening and a lengthening, 1 mm at c = 1) and one expression (the chin moved forward).
std::string MakeHeadFolder(const Mesh& head) {
  const std::string dir = testing::MakeTempDir("facefit_head");
  WriteObj((fs::path(dir) / "head_neutral.obj").string(), head);
  const int n = head.num_vertices();
  std::vector<float> modes(2 * n * 3, 0.0f), expression(n * 3, 0.0f);
  const double width = head.positions.col(0).maxCoeff() - head.positions.col(0).minCoeff();
  for (int i = 0; i < n; ++i) {
    modes[3 * i + 0] = static_cast<float>(head.positions(i, 0) / width);
    modes[3 * n + 3 * i + 1] = static_cast<float>(head.positions(i, 1) / width);
    if (head.positions(i, 1) < 0.0) expression[3 * i + 2] = 2.0f;
  }
  WriteFloats((fs::path(dir) / "identity_modes_000_001.f32").string(), modes);
  WriteFloats((fs::path(dir) / "expression_deltas.f32").string(), expression);
  std::ofstream((fs::path(dir) / "expression_names.txt").string()) << "chinForward\n";
  return dir;
}

TEST(ReadHeadModel, ReadsTheLayout) {
  const std::string dir = MakeHeadFolder(testing::SmallFaceTemplate());
  const HeadModel model = ReadHeadModel(dir);
  EXPECT_EQ(model.neutral.num_vertices(), testing::SmallFaceTemplate().num_vertices());
  ASSERT_EQ(model.identity_modes.size(), 2u);
  ASSERT_EQ(model.expressions.size(), 1u);
  EXPECT_EQ(model.expression_names, std::vector<std::string>{"chinForward"});
  EXPECT_EQ(model.identity_modes[1].rows(), testing::SmallFaceTemplate().num_vertices());
}

TEST(ReadHeadModel, RefusesTruncatedOffsetsAndMissingNames) {
  const std::string dir = MakeHeadFolder(testing::SmallFaceTemplate());
  WriteFloats((fs::path(dir) / "expression_deltas.f32").string(), {1.0f, 2.0f});
  EXPECT_INPUT_ERROR(ReadHeadModel(dir), "8 bytes");
  const std::string other = MakeHeadFolder(testing::SmallFaceTemplate());
  std::ofstream((fs::path(other) / "expression_names.txt").string()) << "a\nb\n";
  EXPECT_INPUT_ERROR(ReadHeadModel(other), "1 names");
  EXPECT_THROW(ReadHeadModel(testing::MakeTempDir("facefit_empty_head")), InputError);
}

// A seed gives one case; the truth is the template's prefix of the head, in the scan's frame,
// and lies on the scan where the scanner measured it.
TEST(MakeHeadCase, TruthIsTheTemplatePrefixOnTheScan) {
  const HeadModel model = ReadHeadModel(MakeHeadFolder(testing::SmallFaceTemplate()));
  Mesh template_mesh = testing::SmallFaceTemplate();
  HeadCaseOptions options;
  options.model_unit = "mm";  // The synthetic template's.
  options.expression_probability = 1.0;
  const HeadCase a = MakeHeadCase(model, template_mesh, 3, options);
  const HeadCase b = MakeHeadCase(model, template_mesh, 3, options);
  EXPECT_EQ(a.description, b.description);
  EXPECT_TRUE(a.scan_case.scan.positions == b.scan_case.scan.positions);
  EXPECT_NE(a.description.find("chinForward"), std::string::npos);
  const Mesh& truth = a.scan_case.ground_truth;
  EXPECT_EQ(truth.num_vertices(), template_mesh.num_vertices());
  EXPECT_EQ(a.scan_case.ground_truth_visible.size(), static_cast<size_t>(template_mesh.num_vertices()));
  EXPECT_GT(a.scan_case.scan.num_vertices(), 1000);
  const double units_per_mm = a.scan_case.unit == "mm" ? 1.0 : a.scan_case.unit == "cm" ? 0.1 : 1e-3;
  const SurfaceIndex scan(a.scan_case.scan);
  int visible = 0, near = 0;
  for (int i = 0; i < truth.num_vertices(); ++i) {
    if (!a.scan_case.ground_truth_visible[i]) continue;
    ++visible;
    near += scan.Closest(truth.positions.row(i).transpose()).distance < 2.0 * units_per_mm;
  }
  EXPECT_GT(visible, truth.num_vertices() / 3);
  EXPECT_GT(near, 0.95 * visible);
  template_mesh.positions.conservativeResize(template_mesh.num_vertices(), 3);
  Mesh larger = testing::SmallFaceTemplate();
  larger.positions = Points::Zero(testing::SmallFaceTemplate().num_vertices() + 1, 3);
  EXPECT_INPUT_ERROR(MakeHeadCase(model, larger, 3, options), "prefix");
  // A pixel twice as wide sees the same head with about a quarter of the points.
  options.pixel_size_mm = 2.0 * HeadCaseOptions().pixel_size_mm;
  const double ratio = static_cast<double>(MakeHeadCase(model, template_mesh, 3, options)
                                               .scan_case.scan.num_vertices()) /
                       a.scan_case.scan.num_vertices();
  EXPECT_NEAR(ratio, 0.25, 0.05);
  options.pixel_size_mm = 0.0;
  EXPECT_INPUT_ERROR(MakeHeadCase(model, template_mesh, 3, options), "pixel_size_mm");
}

// One person over the frames: the truth follows the ramp (the expression's offset, scaled like
// the head, at the middle frame; the first and last frames, at weight 0 and in the same pose,
// equal), the noise is fresh per frame, and unknown names are refused.
TEST(WriteHeadSequence, OnePersonFollowingTheRampWithFreshNoise) {
  const HeadModel model = ReadHeadModel(MakeHeadFolder(testing::SmallFaceTemplate()));
  const Mesh& template_mesh = testing::SmallFaceTemplate();
  HeadCaseOptions options;
  options.model_unit = "mm";
  const std::string dir = testing::MakeTempDir("facefit_head_sequence");
  WriteHeadSequence(dir, model, template_mesh,
                    ParseExpressionRamps("chinForward:0:1:0", "ramps", &model.expression_names), 5,
                    25.0, 0.0, 7, options);
  std::vector<Mesh> truth, scans;
  for (int f = 0; f < 5; ++f) {
    char name[32];
    std::snprintf(name, sizeof(name), "/frame_%05d", f);
    truth.push_back(ReadMesh(dir + name + "/ground_truth.ply"));
    scans.push_back(ReadMesh(dir + name + "/scan.ply"));
    ASSERT_EQ(truth.back().num_vertices(), template_mesh.num_vertices());
  }
  EXPECT_TRUE(fs::is_regular_file(dir + "/sequence.json"));
  EXPECT_LT((truth[4].positions - truth[0].positions).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_FALSE(scans[4].positions.rows() == scans[0].positions.rows() &&
               scans[4].positions == scans[0].positions);
  // At the middle frame the lower half (y < 0 in the model) moved by the expression's 2 mm
  // (times the person's scale, within 10 %), the upper half not at all.
  const Points moved = truth[2].positions - truth[0].positions;
  for (int i = 0; i < template_mesh.num_vertices(); ++i) {
    const double shift = moved.row(i).norm();
    if (template_mesh.positions(i, 1) < 0.0) {
      EXPECT_NEAR(shift, 2.0, 0.25) << i;
    } else {
      EXPECT_LT(shift, 1e-9) << i;
    }
  }
  EXPECT_INPUT_ERROR(WriteHeadSequence(dir, model, template_mesh, {{"jawOpen", {0.0, 1.0}}}, 5,
                                       25.0, 0.0, 7, options),
                     "jawOpen");
  EXPECT_INPUT_ERROR(ParseExpressionRamps("jawOpen:0:1", "--expression", &model.expression_names),
                     "chinForward");
}

// The shared data's real head, when it is there: the template is its prefix, 57 expressions.
TEST(ReadHeadModel, ReadsTheSharedIctHead) {
  FACEFIT_REQUIRE_SHARED_DATA();
  const HeadModel model = ReadHeadModel(testing::SharedDataDir() + "/ict-head");
  EXPECT_EQ(model.identity_modes.size(), 90u);
  EXPECT_EQ(model.expressions.size(), 57u);
  EXPECT_EQ(model.neutral.num_vertices(), 11248);
}

}  // namespace
}  // namespace facefit
