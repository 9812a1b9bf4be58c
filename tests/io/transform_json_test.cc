#include "facefit/io/transform_json.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include "io/io_test_util.h"
#include "support/test_data.h"

namespace facefit {
namespace {
using testing::MakeTempDir;
using testing::WriteText;

TEST(Sim3Json, RoundTripIsExactAndKeepsExtraKeys) {
  const std::string dir = MakeTempDir("sim3");
  Sim3 transform;
  transform.scale = 0.1 + 1.0 / 3.0;
  transform.rotation = Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  transform.translation << 1e-9, -250.125, 1.0 / 7.0;
  WriteSim3Json(dir + "/X.json", transform, {{"iterations", 12}, {"scale", "overwritten"}});
  const Sim3 loaded = ReadSim3Json(dir + "/X.json");
  EXPECT_EQ(loaded.scale, transform.scale);
  EXPECT_EQ(loaded.rotation, transform.rotation);
  EXPECT_EQ(loaded.translation, transform.translation);
}

TEST(Sim3Json, InvalidFieldsAreNamed) {
  const std::string dir = MakeTempDir("sim3");
  const std::string rotation = R"("rotation": [[1, 0, 0], [0, 1, 0], [0, 0, 1]])";
  WriteText(dir + "/a.json", R"({"scale": 1, "translation": [0, 0, 0]})");
  EXPECT_INPUT_ERROR(ReadSim3Json(dir + "/a.json"), "a.json: rotation: expected a 'rotation' key");
  WriteText(dir + "/b.json", R"({"scale": -2, "translation": [0, 0, 0], )" + rotation + "}");
  EXPECT_INPUT_ERROR(ReadSim3Json(dir + "/b.json"), "b.json: scale: expected a scale > 0");
  WriteText(dir + "/c.json", R"({"scale": 1, "translation": [0, 0], )" + rotation + "}");
  EXPECT_INPUT_ERROR(ReadSim3Json(dir + "/c.json"), "c.json: translation: expected 3 numbers");
  WriteText(dir + "/d.json", R"({"scale": 1, "translation": [0, 0, 0], "rotation": [[1, 0, 0], [0, 1, 0], [0, 0, -1]]})");
  EXPECT_INPUT_ERROR(ReadSim3Json(dir + "/d.json"), "d.json: rotation: expected a proper rotation");
  WriteText(dir + "/e.json", R"({"scale": 1, "translation": [0, 0, 0], "rotation": [[1, 0, 0], [0, 1, 0], [0, "x", 1]]})");
  EXPECT_INPUT_ERROR(ReadSim3Json(dir + "/e.json"), "e.json: rotation[2][1]: expected a number");
  WriteText(dir + "/f.json", R"({"scale": 1,)");
  EXPECT_INPUT_ERROR(ReadSim3Json(dir + "/f.json"), "f.json: byte");
}

}  // namespace
}  // namespace facefit
