#include "facefit/synth/face_model.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <set>

#include "facefit/io/landmarks.h"
#include "facefit/mesh/normals.h"
#include "facefit/mesh/topology.h"
#include "facefit/util/errors.h"
#include "support/expect_input_error.h"
#include "support/face_template.h"
#include "support/test_data.h"

namespace facefit {
namespace {

const FaceModel& Model() { return testing::FaceModelOf<4000>(); }

double MinCornerAngleDeg(const Points& positions, const Triangles& triangles) {
  double smallest = 180.0;
  for (int f = 0; f < triangles.rows(); ++f) {
    for (int k = 0; k < 3; ++k) {
      const Eigen::Vector3d a = positions.row(triangles(f, k)).transpose();
      const Eigen::Vector3d b = positions.row(triangles(f, (k + 1) % 3)).transpose();
      const Eigen::Vector3d c = positions.row(triangles(f, (k + 2) % 3)).transpose();
      const double cosine = (b - a).normalized().dot((c - a).normalized());
      smallest = std::min(smallest, std::acos(std::clamp(cosine, -1.0, 1.0)) * 180.0 / M_PI);
    }
  }
  return smallest;
}

// Triangles whose normal turned by more than 90 degrees from the neutral face's.
int FlippedTriangles(const Points& neutral, const Points& deformed, const Triangles& triangles) {
  const Points a = FaceNormals(neutral, triangles), b = FaceNormals(deformed, triangles);
  int flipped = 0;
  for (int f = 0; f < triangles.rows(); ++f) flipped += a.row(f).dot(b.row(f)) < 0.0;
  return flipped;
}

TEST(FaceTemplate, HasOuterBoundaryEyeAndMouthOpenings) {
  const Mesh& mesh = Model().template_mesh();
  const std::vector<std::vector<int>> loops = BoundaryLoops(mesh.triangles, mesh.num_vertices());
  ASSERT_EQ(loops.size(), 4u);  // Outline, two eyes, mouth.
  EXPECT_EQ(CountNonManifoldEdges(mesh.triangles), 0);
  int components = 0;
  ConnectedComponents(mesh.triangles, mesh.num_vertices(), &components);
  EXPECT_EQ(components, 1);
  EXPECT_TRUE(DegenerateTriangles(mesh.positions, mesh.triangles).empty());
  EXPECT_TRUE(UnreferencedVertices(mesh.triangles, mesh.num_vertices()).empty());
  // The mouth loop is the one around y = -50: its upper and lower lips are close (closed mouth).
  double mouth_height = -1.0;
  for (size_t k = 1; k < loops.size(); ++k) {
    double low = 1e9, high = -1e9, mean_y = 0.0;
    for (int v : loops[k]) {
      low = std::min(low, mesh.positions(v, 1));
      high = std::max(high, mesh.positions(v, 1));
      mean_y += mesh.positions(v, 1) / loops[k].size();
    }
    if (std::abs(mean_y - FaceLayout::kMouthY) < 3.0) mouth_height = high - low;
  }
  ASSERT_GE(mouth_height, 0.0) << "no loop at the mouth";
  EXPECT_LT(mouth_height, 1.0);
}

TEST(FaceTemplate, VertexCountFollowsTheRequestedResolution) {
  for (int target : {1000, 40000}) {
    TemplateOptions options;
    options.target_vertices = target;
    options.relax_iterations = 0;
    const Mesh mesh = MakeFaceTemplate(options, nullptr);
    EXPECT_NEAR(mesh.num_vertices(), target, 0.05 * target) << target;
  }
  EXPECT_NEAR(Model().num_vertices(), 4000, 200);
}

TEST(FaceTemplate, FacesTheViewerWithGoodTrianglesAndMillimetreSize) {
  const Mesh& mesh = Model().template_mesh();
  const Points normals = FaceNormals(mesh.positions, mesh.triangles);
  const Eigen::VectorXd areas = FaceAreas(mesh.positions, mesh.triangles);
  const Eigen::Vector3d mean_normal = (normals.transpose() * areas).normalized();
  EXPECT_GT(mean_normal.z(), 0.9);  // Counter-clockwise seen from +z.
  int backward = 0;
  for (int f = 0; f < normals.rows(); ++f) backward += normals(f, 2) < 0.0;
  EXPECT_EQ(backward, 0);
  // No slivers: the relaxed warped grid keeps every corner above 12 degrees.
  EXPECT_GT(MinCornerAngleDeg(mesh.positions, mesh.triangles), 12.0);
  const Eigen::Vector3d low = mesh.positions.colwise().minCoeff().transpose();
  const Eigen::Vector3d high = mesh.positions.colwise().maxCoeff().transpose();
  EXPECT_NEAR(high.x() - low.x(), 140.0, 10.0);
  EXPECT_NEAR(high.y() - low.y(), 190.0, 5.0);
  EXPECT_LT(mesh.positions.colwise().mean().norm(), 25.0);  // Centred near the origin.
  ASSERT_EQ(mesh.uvs.rows(), mesh.num_vertices());
  EXPECT_GE(mesh.uvs.minCoeff(), 0.0);
  EXPECT_LE(mesh.uvs.maxCoeff(), 1.0);
}

TEST(FaceTemplate, IsMirrorSymmetric) {
  const Mesh& mesh = Model().template_mesh();
  Mesh mirrored = mesh;
  mirrored.positions.col(0) *= -1.0;
  // Every vertex has a mirror vertex (the grid is symmetric; relaxation keeps it to rounding).
  int unmatched = 0;
  for (int i = 0; i < mesh.num_vertices(); ++i) {
    double best = 1e9;
    for (int j = 0; j < mesh.num_vertices(); ++j) {
      best = std::min(best, (mirrored.positions.row(i) - mesh.positions.row(j)).squaredNorm());
    }
    unmatched += best > 1e-12;
  }
  EXPECT_EQ(unmatched, 0);
}

TEST(FaceTemplate, LandmarksAreAnatomical) {
  const Mesh& mesh = Model().template_mesh();
  const NamedLandmarks& landmarks = Model().landmarks();
  ASSERT_GE(landmarks.size(), 10u);
  std::set<int> vertices;
  for (const NamedLandmark& landmark : landmarks) {
    ASSERT_GE(landmark.vertex, 0);
    ASSERT_LT(landmark.vertex, mesh.num_vertices());
    vertices.insert(landmark.vertex);
  }
  EXPECT_EQ(vertices.size(), landmarks.size());
  auto position = [&](const std::string& name) {
    const int v = FindLandmark(landmarks, name);
    EXPECT_GE(v, 0) << name;
    return Eigen::Vector3d(mesh.positions.row(std::max(v, 0)).transpose());
  };
  Eigen::Index top;
  mesh.positions.col(2).maxCoeff(&top);
  EXPECT_EQ(FindLandmark(landmarks, "nose_tip"), top);
  EXPECT_GT(position("left_eye_outer").x(), position("left_eye_inner").x());
  EXPECT_NEAR(position("left_eye_outer").x(), -position("right_eye_outer").x(), 1e-9);
  EXPECT_GT(position("left_mouth_corner").x(), 20.0);
  EXPECT_LT(position("chin").y(), position("lower_lip").y());
  EXPECT_LT(position("lower_lip").y(), position("upper_lip").y());
  EXPECT_LT(position("upper_lip").y(), position("subnasale").y());
  EXPECT_LT(position("nose_tip").y(), position("nasion").y());
  EXPECT_LT(position("nasion").y(), position("glabella").y());
  EXPECT_LT(position("nasion").z(), position("glabella").z());
}

TEST(FaceTemplate, LandmarkFileRoundTripsAndReadsAsAnIndexList) {
  const std::string dir = testing::MakeTempDir("landmarks");
  const std::string path = dir + "/T.landmarks.txt";
  WriteNamedLandmarks(path, Model().landmarks());
  const NamedLandmarks read = ReadNamedLandmarks(path);
  ASSERT_EQ(read.size(), Model().landmarks().size());
  const std::vector<int> indices = ReadVertexIndexList(path);
  for (size_t k = 0; k < read.size(); ++k) {
    EXPECT_EQ(read[k].name, Model().landmarks()[k].name);
    EXPECT_EQ(read[k].vertex, Model().landmarks()[k].vertex);
    EXPECT_EQ(indices[k], read[k].vertex);
  }
}

TEST(FaceModel, MeanNeutralFaceIsTheTemplate) {
  const Points positions = Model().Generate(FaceIdentity::Mean(), {});
  EXPECT_EQ(positions, Model().template_mesh().positions);
}

TEST(FaceModel, EveryIdentityParameterChangesTheFaceWithoutFolding) {
  const Points neutral = Model().template_mesh().positions;
  const Triangles& triangles = Model().template_mesh().triangles;
  ASSERT_GE(NumIdentityParameters(), 10);
  for (int k = 0; k < NumIdentityParameters(); ++k) {
    for (double value : {-3.0, 3.0}) {
      FaceIdentity identity = FaceIdentity::Mean();
      identity.coefficients[k] = value;
      const Points face = Model().Generate(identity, {});
      const double moved = (face - neutral).rowwise().norm().maxCoeff();
      EXPECT_GT(moved, 1.0) << IdentityParameterNames()[k];
      EXPECT_LT(moved, 30.0) << IdentityParameterNames()[k];
      EXPECT_EQ(FlippedTriangles(neutral, face, triangles), 0) << IdentityParameterNames()[k];
    }
  }
}

TEST(FaceModel, RandomIdentitiesAreDeterministicAndDistinct) {
  const FaceIdentity a = RandomIdentity(5), b = RandomIdentity(5), c = RandomIdentity(6);
  EXPECT_EQ(a.coefficients, b.coefficients);
  EXPECT_NE(a.coefficients, c.coefficients);
  EXPECT_LE(a.coefficients.cwiseAbs().maxCoeff(), 2.5);
}

TEST(FaceModel, EveryExpressionMovesTheFaceWithoutFolding) {
  const Points neutral = Model().template_mesh().positions;
  const Triangles& triangles = Model().template_mesh().triangles;
  ASSERT_GE(ExpressionNames().size(), 6u);
  const FaceIdentity identity = RandomIdentity(3);
  const Points neutral_identity = Model().Generate(identity, {});
  for (const std::string& name : ExpressionNames()) {
    const Points face = Model().Generate(identity, {{name, 1.0}});
    EXPECT_GT((face - neutral_identity).rowwise().norm().maxCoeff(), 2.0) << name;
    EXPECT_EQ(FlippedTriangles(neutral, face, triangles), 0) << name;
  }
}

TEST(FaceModel, JawOpenSeparatesTheLips) {
  const int upper = FindLandmark(Model().landmarks(), "upper_lip");
  const int lower = FindLandmark(Model().landmarks(), "lower_lip");
  const Points closed = Model().Generate(FaceIdentity::Mean(), {});
  const Points open = Model().Generate(FaceIdentity::Mean(), {{"jaw_open", 1.0}});
  const double gap_closed = (closed.row(upper) - closed.row(lower)).norm();
  const double gap_open = (open.row(upper) - open.row(lower)).norm();
  EXPECT_GT(gap_open, gap_closed + 15.0);
  // The upper lip stays; the chin swings down and back.
  EXPECT_LT((open.row(upper) - closed.row(upper)).norm(), 1e-9);
  const int chin = FindLandmark(Model().landmarks(), "chin");
  EXPECT_LT(open(chin, 1), closed(chin, 1) - 10.0);
}

TEST(FaceModel, BlinkClosesTheEyeOntoItsRow) {
  for (const std::string side : {"left", "right"}) {
    const int upper = FindLandmark(Model().landmarks(), side + "_upper_lid");
    const int lower = FindLandmark(Model().landmarks(), side + "_lower_lid");
    const Points open = Model().Generate(FaceIdentity::Mean(), {});
    const Points closed = Model().Generate(FaceIdentity::Mean(), {{"blink_" + side, 1.0}});
    EXPECT_GT((open.row(upper) - open.row(lower)).norm(), 8.0);
    EXPECT_LT((closed.row(upper) - closed.row(lower)).norm(), 1e-6) << side;
    // Half a blink: half the opening.
    const Points half = Model().Generate(FaceIdentity::Mean(), {{"blink", 0.5}});
    EXPECT_NEAR((half.row(upper) - half.row(lower)).norm(), 0.5 * (open.row(upper) - open.row(lower)).norm(),
                0.5);
  }
}

TEST(FaceModel, SmilesAreMirrorImages) {
  const int left = FindLandmark(Model().landmarks(), "left_mouth_corner");
  const int right = FindLandmark(Model().landmarks(), "right_mouth_corner");
  const Points neutral = Model().Generate(FaceIdentity::Mean(), {});
  const Points smile_left = Model().Generate(FaceIdentity::Mean(), {{"smile_left", 1.0}});
  const Points smile_right = Model().Generate(FaceIdentity::Mean(), {{"smile_right", 1.0}});
  const Eigen::RowVector3d d_left = smile_left.row(left) - neutral.row(left);
  const Eigen::RowVector3d d_right = smile_right.row(right) - neutral.row(right);
  EXPECT_GT(d_left.y(), 4.0);  // The corner rises ...
  EXPECT_GT(d_left.x(), 2.0);  // ... and moves out (+x is the subject's left).
  EXPECT_NEAR(d_left.x(), -d_right.x(), 1e-6);
  EXPECT_NEAR(d_left.y(), d_right.y(), 1e-6);
}

TEST(FaceModel, EyeballsSitBehindTheEyeOpenings) {
  const FaceModel::Eyeballs eyes = Model().GenerateEyeballs(FaceIdentity::Mean());
  const Mesh& mesh = Model().template_mesh();
  const int upper = FindLandmark(Model().landmarks(), "left_upper_lid");
  const int lower = FindLandmark(Model().landmarks(), "left_lower_lid");
  const Eigen::Vector3d margin = 0.5 * (mesh.positions.row(upper) + mesh.positions.row(lower)).transpose();
  EXPECT_GT(eyes.left.x(), 20.0);
  EXPECT_NEAR(eyes.left.x(), -eyes.right.x(), 1e-9);
  // The front of the eyeball lies a little behind the lid margins.
  const double front = eyes.left.z() + FaceLayout::kEyeballRadius;
  EXPECT_LT(front, margin.z() + 1.0);
  EXPECT_GT(front, margin.z() - 6.0);
}

TEST(ExpressionWeights, ParseAndRefuse) {
  const ExpressionWeights weights = ParseExpressionWeights("jaw_open:0.5,smile_left:1", "--expression");
  EXPECT_EQ(weights.size(), 2u);
  EXPECT_EQ(weights.at("jaw_open"), 0.5);
  EXPECT_TRUE(ParseExpressionWeights("", "--expression").empty());
  EXPECT_THROW(ParseExpressionWeights("grin:1", "--expression"), InputError);
  EXPECT_THROW(ParseExpressionWeights("jaw_open:2", "--expression"), InputError);
  EXPECT_THROW(ParseExpressionWeights("jaw_open:x", "--expression"), InputError);
  EXPECT_THROW(ParseExpressionWeights("jaw_open", "--expression"), InputError);
  EXPECT_THROW(ParseExpressionWeights("jaw_open:1,jaw_open:0", "--expression"), InputError);
  FaceIdentity identity = FaceIdentity::Mean();
  identity.coefficients[0] = 4.0;
  EXPECT_THROW(Model().Generate(identity, {}), InputError);
}

TEST(ExpressionRamps, InterpolateLinearly) {
  const ExpressionRamps ramps = ParseExpressionRamps("jaw_open:0:1,smile_left:0.5", "--expression");
  const ExpressionWeights mid = ExpressionsAlongRamps(ramps, 0.25);
  EXPECT_DOUBLE_EQ(mid.at("jaw_open"), 0.25);
  EXPECT_DOUBLE_EQ(mid.at("smile_left"), 0.5);
  EXPECT_THROW(ParseExpressionRamps("jaw_open:0:1:2", "--expression"), InputError);
  EXPECT_THROW(ParseExpressionRamps("jaw_open:0:3", "--expression"), InputError);
  EXPECT_THROW(ParseExpressionRamps("jaw_open", "--expression"), InputError);
}

TEST(ExpressionRamps, KeysAreEvenlySpacedFromFirstToLastFrame) {
  const ExpressionRamps ramps = ParseExpressionRamps("jaw_open:0:1:0", "--expression");
  for (const auto& [t, weight] :
       {std::pair{0.0, 0.0}, {0.25, 0.5}, {0.5, 1.0}, {0.75, 0.5}, {1.0, 0.0}}) {
    EXPECT_NEAR(ExpressionsAlongRamps(ramps, t).at("jaw_open"), weight, 1e-12) << t;
  }
}

TEST(TemplateOptions, CheckNamesTheField) {
  TemplateOptions options;
  options.target_vertices = 10;
  EXPECT_INPUT_ERROR(options.Check(), "target_vertices");
}

}  // namespace
}  // namespace facefit
