// The report's 3D view in a real browser (tests/tools/viewer_check.cjs: Debian's chromium,
// headless, WebGL through SwiftShader, every request outside file:// blocked), for the runs that
// write one: the demo's (the README's first command) and a tracked sequence's. These tests run
// alone (RUN_SERIAL in tests/CMakeLists.txt); they print the time to interactive but do not judge
// it (a busy machine, e.g. a CI run beside them, doubles it): .ci/run checks the 2 s goal on the
// demo's views. Screenshots go into each test's folder.

#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "facefit/render/viewer.h"
#include "support/test_data.h"
#include "support/viewer_check.h"

namespace facefit {
namespace {

namespace fs = std::filesystem;
using testing::Outcome;
using testing::RunFacefit;

// The default demo: the page loads with no console error and no request, shows the face, hiding
// the scan changes the picture where the scan was, the view buttons move the camera, the rig's
// jaw_open slider moves the mouth; the report stays under 20 MB.
TEST(ViewerInABrowser, TheDemosViewShowsScanFitAndRigAndNothingLeavesTheMachine) {
  if (!ViewerBuilt()) FACEFIT_SKIP_WITHOUT_NODE_TOOL(ViewerBuildNote());
  const std::string dir = testing::MakeTempDir("viewer-demo");
  // The synthetic face with the default 6000-vertex template, as `make demo` runs it.
  const Outcome demo = RunFacefit("demo --out_dir=" + dir + " --demo_real=off");
  ASSERT_EQ(demo.exit_code, 0) << demo.output;
  const fs::path report = fs::path(dir) / "synthetic" / "report";
  ASSERT_TRUE(fs::is_regular_file(report / "viewer.html")) << demo.output;
  EXPECT_NE(demo.output.find("3D view: " + (report / "viewer.html").string()), std::string::npos)
      << demo.output;
  EXPECT_NE(testing::ReadFile((report / "index.html").string()).find("href=\"viewer.html\""),
            std::string::npos);
  FACEFIT_EXPECT_VIEWER_CHECKS(
      (report / "viewer.html").string(), dir + "/browser",
      "--hide=scan --morph=rig:jaw_open --max-ready-ms=0 --max-mb=20 --report-dir=" +
          report.string());
}

// facefit track --report: the per-frame page and the sequence's view, which plays (play, pause,
// the frame slider) at the capture's rate.
TEST(ViewerInABrowser, ATrackedSequencePlaysAndPausesAndFollowsItsSlider) {
  const std::string dir = testing::MakeTempDir("viewer-track");
  const Outcome t = RunFacefit("synth-template --resolution=2000 --out_mesh=" + dir + "/t.obj");
  ASSERT_EQ(t.exit_code, 0) << t.output;
  const Outcome s = RunFacefit(
      "synth-sequence --seed=5 --resolution=2000 --num_frames=6 "
      "--expression=jaw_open:0:0.8:0 --out_dir=" +
      dir + "/seq");
  ASSERT_EQ(s.exit_code, 0) << s.output;
  const std::string out = dir + "/out";
  const Outcome run =
      RunFacefit("track --template=" + dir + "/t.obj --frames='" + dir +
                 "/seq/*/scan.ply' --out_dir=" + out + " --report --report_supersample=1");
  ASSERT_EQ(run.exit_code, 0) << run.output;
  const std::string index = testing::ReadFile(out + "/report/index.html");
  EXPECT_NE(index.find("frame_00005"), std::string::npos);
  EXPECT_TRUE(fs::is_regular_file(out + "/report/track_rms.png"));
  if (!ViewerBuilt()) FACEFIT_SKIP_WITHOUT_NODE_TOOL(ViewerBuildNote());
  ASSERT_TRUE(fs::is_regular_file(out + "/report/viewer.html")) << run.output;
  EXPECT_NE(index.find("href=\"viewer.html\""), std::string::npos);
  FACEFIT_EXPECT_VIEWER_CHECKS(out + "/report/viewer.html", dir + "/browser",
                               "--sequence=tracked --max-ready-ms=0");
}

}  // namespace
}  // namespace facefit
