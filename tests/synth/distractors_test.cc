#include "facefit/synth/distractors.h"

#include <gtest/gtest.h>

#include <cmath>

#include "facefit/synth/face_model.h"
#include "facefit/util/errors.h"
#include "support/expect_input_error.h"
#include "support/face_template.h"

namespace facefit {
namespace {

const FaceModel& Model() { return testing::FaceModelOf<2000>(); }

TEST(MeasureFace, FindsTheTemplateSizeAndOutline) {
  const FaceMeasures measures = MeasureFace(Model().template_mesh());
  EXPECT_NEAR(measures.width, 139.0, 5.0);
  EXPECT_NEAR(measures.center_x, 0.0, 1e-9);
  EXPECT_DOUBLE_EQ(measures.top_y, FaceLayout::kTopY);
  EXPECT_GT(measures.front_z, 20.0);  // The nose tip.
  EXPECT_GT(measures.outline.size(), 50u);
}

TEST(MakeHeadDistractors, SwitchesAndLabels) {
  const FaceMeasures measures = MeasureFace(Model().template_mesh());
  Random random(1);
  DistractorOptions options;
  const std::vector<SceneSurface> all = MakeHeadDistractors(measures, options, SkinParameters(), &random);
  std::vector<int> labels;
  for (const SceneSurface& surface : all) {
    labels.push_back(surface.label);
    EXPECT_GT(surface.mesh.num_triangles(), 10) << SceneLabelName(surface.label);
    EXPECT_EQ(surface.color_coordinates.rows(), surface.mesh.num_vertices());
  }
  EXPECT_EQ(labels, std::vector<int>({kLabelScalp, kLabelHair, kLabelEar, kLabelEar, kLabelNeck, kLabelShoulders}));
  options.hair = options.ears = false;
  Random again(1);
  EXPECT_EQ(MakeHeadDistractors(measures, options, SkinParameters(), &again).size(), 3u);
  // A closed mesh (no outline) has its own head: only neck and shoulders are added.
  FaceMeasures closed = measures;
  closed.outline.clear();
  Random third(1);
  EXPECT_EQ(MakeHeadDistractors(closed, DistractorOptions(), SkinParameters(), &third).size(), 2u);
}

TEST(MakeHeadDistractors, ScalpMeetsTheOutlineFromBehind) {
  const FaceMeasures measures = MeasureFace(Model().template_mesh());
  Random random(1);
  DistractorOptions options;
  options.hair = options.ears = options.neck = options.shoulders = false;
  const std::vector<SceneSurface> scalp = MakeHeadDistractors(measures, options, SkinParameters(), &random);
  ASSERT_EQ(scalp.size(), 1u);
  // Front scalp vertices over the forehead's edge (in the frontal projection) sit just behind
  // it: the scan sees skin continue past the template's edge, as on a real head.
  int checked = 0;
  for (int v = 0; v < scalp[0].mesh.num_vertices(); ++v) {
    const Eigen::Vector3d p = scalp[0].mesh.positions.row(v).transpose();
    for (const Eigen::Vector3d& b : measures.outline) {
      // Across the forehead's top edge, where the outline is not seen edge-on.
      if (std::abs(b.x()) > 35.0 || b.y() < measures.top_y - 3.0) continue;
      if (std::hypot(p.x() - b.x(), p.y() - b.y()) > 1.5 || p.z() < b.z() - 40.0) continue;
      ++checked;
      EXPECT_LT(p.z(), b.z());
      EXPECT_GT(p.z(), b.z() - 6.0);
      break;
    }
  }
  EXPECT_GT(checked, 10);
}

TEST(DistractorOptions, CheckNamesTheField) {
  DistractorOptions options;
  options.hair_dropout = 2.0;
  EXPECT_INPUT_ERROR(options.Check(), "hair_dropout");
}

}  // namespace
}  // namespace facefit
