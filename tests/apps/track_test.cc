// facefit track on a synthetic 4D sequence: one mesh per frame in template topology that follows
// the ground truth, frames in natural order, the metrics, a sequence.glb with one morph target
// per frame and its animation (the Khronos validator), a resumed run equal to an uninterrupted
// one, and bad frames reported and skipped.

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "facefit/io/gltf.h"
#include "facefit/io/landmarks.h"
#include "facefit/io/read_mesh.h"
#include "support/gltf_validator.h"
#include "support/test_data.h"

namespace facefit {
namespace {

namespace fs = std::filesystem;
using testing::Outcome;
using testing::RunFacefit;

// A 2000-vertex template and a sequence of `expression`'s ramps (by default the jaw opens,
// smiling, and closes again).
std::string MakeSequence(const std::string& name, int frames,
                         const std::string& expression = "jaw_open:0:0.6:0,smile_left:0:0.5:0") {
  const std::string dir = testing::MakeTempDir(name);
  const Outcome t = RunFacefit("synth-template --resolution=2000 --out_mesh=" + dir + "/t.obj");
  EXPECT_EQ(t.exit_code, 0) << t.output;
  const Outcome s = RunFacefit(
      "synth-sequence --seed=5 --resolution=2000 --num_frames=" + std::to_string(frames) +
      " --expression=" + expression + " --out_dir=" + dir + "/seq");
  EXPECT_EQ(s.exit_code, 0) << s.output;
  return dir;
}

double MeanError(const Mesh& fitted, const Mesh& truth) {
  return (fitted.positions - truth.positions).rowwise().norm().mean();
}

std::string Track(const std::string& dir, const std::string& out, const std::string& extra = "") {
  return "track --template=" + dir + "/t.obj --frames='" + dir +
         "/seq/*/scan.ply' --out_dir=" + out + " " + extra;
}

TEST(TrackCli, FollowsTheSequenceAndWritesFramesMetricsAndAnAnimatedGlb) {
  const std::string dir = MakeSequence("track", 12);
  const std::string out = dir + "/out";
  const Outcome run =
      RunFacefit(Track(dir, out, "--flagfile=" + testing::SourceDir() + "/configs/tracking.flags"));
  ASSERT_EQ(run.exit_code, 0) << run.output;
  EXPECT_NE(run.output.find("frames/s, ETA"), std::string::npos) << run.output;

  const Mesh template_mesh = ReadMesh(dir + "/t.obj");
  const nlohmann::json metrics = nlohmann::json::parse(testing::ReadFile(out + "/metrics.json"));
  ASSERT_EQ(metrics.at("frames").size(), 12u);
  EXPECT_EQ(metrics.at("fitted"), 12);
  double first = 0.0, last_error = 0.0, worst = 0.0;
  for (int k = 0; k < 12; ++k) {
    char name[32];
    std::snprintf(name, sizeof(name), "frame_%05d", k);
    const nlohmann::json& frame = metrics.at("frames").at(k);
    // Natural order: frame_00002 before frame_00010 whatever the listing order.
    EXPECT_NE(frame.at("source").get<std::string>().find(name), std::string::npos) << frame;
    EXPECT_NE(frame.at("status"), "skipped") << frame;
    const Mesh fitted = ReadMesh(out + "/" + name + ".obj");
    ASSERT_EQ(fitted.num_vertices(), template_mesh.num_vertices());
    ASSERT_EQ(fitted.num_triangles(), template_mesh.num_triangles());
    const double error = MeanError(fitted, ReadMesh(dir + "/seq/" + name + "/ground_truth.ply"));
    if (k == 0) first = error;
    last_error = error;
    worst = std::max(worst, error);
  }
  // The face returns to neutral: the last frame is as accurate as the first (no drift), and no
  // frame in between loses the face (bench-track measures the rest).
  EXPECT_LT(first, 4.0);
  EXPECT_LT(std::abs(last_error - first), 0.5) << "first " << first << ", last " << last_error;
  EXPECT_LT(worst, first + 3.0) << "first " << first;

  const MorphRig rig = ReadRigGlb(out + "/sequence.glb");
  ASSERT_EQ(rig.targets.size(), 12u);
  EXPECT_EQ(rig.target_names.front(), "frame_00000");
  const Mesh last = ReadMesh(out + "/frame_00011.obj");
  EXPECT_LT((rig.targets.back() - last.positions).cwiseAbs().maxCoeff(), 1e-3);
  FACEFIT_EXPECT_VALID_GLTF(out + "/sequence.glb");
}

TEST(TrackCli, ResumeContinuesAfterTheLastCompleteFrameAndMatchesAWholeRun) {
  const std::string dir = MakeSequence("track_resume", 6);
  // Re-anchoring: the resumed run also restores the first frame's fit as its anchor, and with
  // --track_rest_on_first_fit as the rest shape of the frames after it; with --track_predict,
  // the last two fits that predict frame 3.
  for (const std::string flags :
       {"--track_reanchor", "--track_reanchor --track_rest_on_first_fit",
        "--track_reanchor --track_rest_on_first_fit --track_predict --track_normal_angle_deg=45"}) {
    SCOPED_TRACE(flags);
    fs::remove_all(dir + "/whole");
    fs::remove_all(dir + "/cut");
    ASSERT_EQ(RunFacefit(Track(dir, dir + "/whole", flags)).exit_code, 0);
    // A run that ended after frame 2: its later outputs removed, as a kill before them leaves it.
    ASSERT_EQ(RunFacefit(Track(dir, dir + "/cut", flags)).exit_code, 0);
    for (int k = 3; k < 6; ++k) {
      char name[32];
      std::snprintf(name, sizeof(name), "/cut/frame_%05d", k);
      fs::remove(dir + name + ".obj");
      fs::remove(dir + name + ".json");
    }
    std::ofstream(dir + "/cut/frame_00003.obj.tmp-99-0") << "half a file";
    const Outcome resumed = RunFacefit(Track(dir, dir + "/cut", "--resume " + flags));
    ASSERT_EQ(resumed.exit_code, 0) << resumed.output;
    EXPECT_NE(resumed.output.find("resuming at frame 3"), std::string::npos) << resumed.output;
    EXPECT_FALSE(fs::exists(dir + "/cut/frame_00003.obj.tmp-99-0"));
    // Frames 0-2 are the first run's; 3-5 follow from frame 2's mesh and pose as read back
    // (exact: shortest round-trip numbers), on a fresh shell system where the whole run updated
    // an earlier factor, hence equal to rounding.
    for (int k = 0; k < 6; ++k) {
      char name[32];
      std::snprintf(name, sizeof(name), "/frame_%05d.obj", k);
      const Mesh resumed_mesh = ReadMesh(dir + "/cut" + name),
                 whole = ReadMesh(dir + "/whole" + name);
      EXPECT_LT((resumed_mesh.positions - whole.positions).cwiseAbs().maxCoeff(), 1e-6) << k;
    }
    const nlohmann::json metrics =
        nlohmann::json::parse(testing::ReadFile(dir + "/cut/metrics.json"));
    EXPECT_EQ(
        metrics.at("frames").at(4).at("temporal").at("rest"),
        flags.find("rest_on_first_fit") != std::string::npos ? "first frame's fit" : "template");
  }
}

// A jaw that keeps opening slides the chin down its own surface, where closest points see
// little: a frame started where the last fit was falls behind, and one started where the last two
// fits' motion predicts keeps up.
TEST(TrackCli, APredictedStartFollowsAnOpeningJawCloserThanThePreviousFit) {
  const std::string dir = MakeSequence("track_predict", 10, "jaw_open:0:1");
  double mean_error[2] = {0.0, 0.0};
  int predicted_starts = 0;
  for (const bool predict : {false, true}) {
    const std::string out = dir + (predict ? "/predicted" : "/previous");
    const Outcome run =
        RunFacefit(Track(dir, out,
                         std::string("--track_iterations=10 --track_normal_angle_deg=45") +
                             (predict ? " --track_predict" : "")));
    ASSERT_EQ(run.exit_code, 0) << run.output;
    const nlohmann::json metrics = nlohmann::json::parse(testing::ReadFile(out + "/metrics.json"));
    for (int k = 2; k < 10; ++k) {
      char name[32];
      std::snprintf(name, sizeof(name), "frame_%05d", k);
      mean_error[predict] += MeanError(ReadMesh(out + "/" + name + ".obj"),
                                       ReadMesh(dir + "/seq/" + name + "/ground_truth.ply")) /
                             8.0;
      const nlohmann::json& temporal = metrics.at("frames").at(k).at("temporal");
      EXPECT_EQ(temporal.at("predict"), predict);
      EXPECT_EQ(temporal.at("normal_angle_deg"), 45.0);
      if (temporal.at("start") == "prediction from the last two fits") ++predicted_starts;
    }
  }
  EXPECT_GE(predicted_starts, 4);
  EXPECT_LT(mean_error[1], mean_error[0] - 0.1)
      << "previous " << mean_error[0] << ", predicted " << mean_error[1];
}

// A jaw that opens and closes again: a frame fitted in one stage at the last stiffness leaves the
// lips and chin where closest points hold them, and a stiffer first stage moves them with their
// surroundings first. Same preset otherwise, about as many iterations a frame (15 in one stage,
// 8 in each of two). Measured: 4.11 mm mean over frames 1-9 in one stage, 3.20 in two.
TEST(TrackCli, AStifferFirstStageInEveryFrameFollowsTheJawCloser) {
  const int frames = 10;
  const std::string dir = MakeSequence("track_stages", frames, "jaw_open:0:1:0");
  const std::string preset =
      "--track_reanchor --track_rest_on_first_fit --track_predict --track_normal_angle_deg=45 ";
  const std::string two_stages = "--track_stages=2 --track_iterations=8 --track_stiffness_ratio=4";
  // One stage; two; configs/tracking-fast.flags (4 + 2 iterations on the factor as first made,
  // without updates).
  const std::string runs[3] = {
      "--track_iterations=15", two_stages,
      "--flagfile=" + testing::SourceDir() + "/configs/tracking-fast.flags"};
  double mean_error[3] = {0.0, 0.0, 0.0};
  double update_seconds[3] = {0.0, 0.0, 0.0};
  for (int r = 0; r < 3; ++r) {
    const std::string out = dir + "/run_" + std::to_string(r);
    const Outcome run = RunFacefit(Track(dir, out, preset + runs[r]));
    ASSERT_EQ(run.exit_code, 0) << run.output;
    for (int k = 1; k < frames; ++k) {
      char name[32];
      std::snprintf(name, sizeof(name), "frame_%05d", k);
      mean_error[r] += MeanError(ReadMesh(out + "/" + name + ".obj"),
                                 ReadMesh(dir + "/seq/" + name + "/ground_truth.ply")) /
                       (frames - 1);
    }
    const nlohmann::json metrics = nlohmann::json::parse(testing::ReadFile(out + "/metrics.json"));
    const nlohmann::json& temporal = metrics.at("frames").at(3).at("temporal");
    EXPECT_EQ(temporal.at("shell_stages"), r == 0 ? 1 : 2);
    EXPECT_EQ(temporal.at("stiffness_ratio"), r == 0 ? 1.0 : 4.0);
    EXPECT_EQ(temporal.at("shell_iterations"), r == 0 ? 15 : r == 1 ? 8 : 3);
    EXPECT_EQ(temporal.at("factor_updates"), r != 2);
    // Frame 1 makes the tracked frames' factor; the frames after it update it or not.
    for (int k = 2; k < frames; ++k) {
      update_seconds[r] += metrics.at("frames").at(k).at("update_seconds").get<double>();
    }
  }
  EXPECT_LT(mean_error[1], mean_error[0] - 0.4)
      << "one stage " << mean_error[0] << ", two " << mean_error[1];
  EXPECT_GT(update_seconds[1], 0.0);
  EXPECT_EQ(update_seconds[2], 0.0);
  // With 6 iterations a frame against 15, the fast preset still follows the jaw closer than one
  // stage (measured: 3.668 against 4.110 mm; two stages of 8, 3.202).
  EXPECT_LT(mean_error[2], mean_error[0] - 0.2)
      << "one stage of 15 " << mean_error[0] << ", fast " << mean_error[2];
  const Outcome no_stages = RunFacefit(Track(dir, dir + "/x", "--track_stages=0"));
  EXPECT_EQ(no_stages.exit_code, 2);
  EXPECT_NE(no_stages.output.find("--track_stages"), std::string::npos) << no_stages.output;
  EXPECT_EQ(RunFacefit(Track(dir, dir + "/x", "--track_iteration_taper=1")).exit_code, 2);
  EXPECT_EQ(
      RunFacefit(Track(dir, dir + "/x", "--track_stages=2 --track_stiffness_ratio=0.5")).exit_code,
      2);
}

TEST(TrackCli, UnreadableAndMixedUnitFramesAreSkippedAndReported) {
  const std::string dir = MakeSequence("track_bad", 4);
  // Frame 1 corrupt, frame 2 in metres among millimetres.
  std::ofstream(dir + "/seq/frame_00001/scan.ply", std::ios::trunc) << "ply\nnot a header\n";
  Mesh metres = ReadMesh(dir + "/seq/frame_00002/scan.ply");
  metres.positions *= 0.001;
  WriteMesh(dir + "/seq/frame_00002/scan.ply", metres);
  const Outcome run = RunFacefit(Track(dir, dir + "/out"));
  ASSERT_EQ(run.exit_code, 0) << run.output;
  EXPECT_NE(run.output.find("frame 1 skipped"), std::string::npos) << run.output;
  EXPECT_NE(run.output.find("units of the previous"), std::string::npos) << run.output;
  const nlohmann::json metrics =
      nlohmann::json::parse(testing::ReadFile(dir + "/out/metrics.json"));
  EXPECT_EQ(metrics.at("skipped"), 2);
  EXPECT_EQ(metrics.at("frames").at(1).at("status"), "skipped");
  EXPECT_NE(metrics.at("frames").at(1).at("error").get<std::string>().find("frame_00001"),
            std::string::npos);
  EXPECT_FALSE(fs::exists(dir + "/out/frame_00001.obj"));
  EXPECT_TRUE(fs::exists(dir + "/out/frame_00003.obj"));
  // The glb holds every frame; a skipped one repeats the frame before it.
  const MorphRig rig = ReadRigGlb(dir + "/out/sequence.glb");
  ASSERT_EQ(rig.targets.size(), 4u);
  EXPECT_EQ((rig.targets[1] - rig.targets[0]).cwiseAbs().maxCoeff(), 0.0);

  const Outcome stopped = RunFacefit(Track(dir, dir + "/stop", "--stop_on_error"));
  EXPECT_EQ(stopped.exit_code, 2) << stopped.output;
  EXPECT_NE(stopped.output.find("frame_00001"), std::string::npos) << stopped.output;
  EXPECT_FALSE(fs::exists(dir + "/stop/frame_00002.json"));
  // Frames named like the outputs, in the output folder: refused, and left as they were.
  fs::create_directories(dir + "/inplace");
  WriteMesh(dir + "/inplace/frame_00000.obj", ReadMesh(dir + "/seq/frame_00000/scan.ply"));
  WriteMesh(dir + "/inplace/frame_00001.obj", ReadMesh(dir + "/seq/frame_00003/scan.ply"));
  const std::string before = testing::ReadFile(dir + "/inplace/frame_00001.obj");
  const Outcome inplace = RunFacefit("track --template=" + dir + "/t.obj --frames=" + dir +
                                     "/inplace --out_dir=" + dir + "/inplace");
  EXPECT_EQ(inplace.exit_code, 2) << inplace.output;
  EXPECT_NE(inplace.output.find("never overwritten"), std::string::npos) << inplace.output;
  EXPECT_EQ(testing::ReadFile(dir + "/inplace/frame_00001.obj"), before);
  EXPECT_EQ(RunFacefit(Track(dir, dir + "/x", "--fps=0")).exit_code, 2);
  EXPECT_EQ(RunFacefit(Track(dir, dir + "/x", "--track_iterations=0")).exit_code, 2);
  const Outcome none = RunFacefit("track --template=" + dir + "/t.obj --frames=" + dir +
                                  "/nothing --out_dir=" + dir + "/x");
  EXPECT_EQ(none.exit_code, 2);
  EXPECT_NE(none.output.find("--frames"), std::string::npos) << none.output;
}

// A cut in the recording: frames 2 and 3 turned by 70 degrees about the vertical (the subject
// turned away between frames), frame 4 back. The rigid update cannot follow such a jump, so
// plain tracking loses frames 2 and 3; --track_realign_suspect aligns the frames after each cut
// afresh (2 and 4; 3 follows 2) and every frame ends near the first's accuracy.
TEST(TrackCli, RealignSuspectRecoversFramesTheRigidUpdateCannotFollow) {
  const std::string dir = MakeSequence("track_cut", 5, "jaw_open:0:0.2:0");
  for (const char* name : {"frame_00002", "frame_00003"}) {
    for (const char* file : {"scan.ply", "ground_truth.ply"}) {
      const std::string path = dir + "/seq/" + name + "/" + file;
      Mesh mesh = ReadMesh(path);
      const Eigen::Matrix3d turn =
          Eigen::AngleAxisd(70.0 * M_PI / 180.0, Eigen::Vector3d::UnitY()).toRotationMatrix();
      mesh.positions = mesh.positions * turn.transpose();
      WriteMesh(path, mesh);
    }
  }
  const Outcome plain = RunFacefit(Track(dir, dir + "/plain"));
  ASSERT_EQ(plain.exit_code, 0) << plain.output;
  const Outcome realigned = RunFacefit(Track(dir, dir + "/realigned", "--track_realign_suspect"));
  ASSERT_EQ(realigned.exit_code, 0) << realigned.output;
  EXPECT_NE(realigned.output.find("(tracked fit suspect: realigned)"), std::string::npos)
      << realigned.output;
  const nlohmann::json plain_metrics =
      nlohmann::json::parse(testing::ReadFile(dir + "/plain/metrics.json"));
  const nlohmann::json metrics =
      nlohmann::json::parse(testing::ReadFile(dir + "/realigned/metrics.json"));
  // The jump defeats plain tracking: the shell fit from the previous fit finds no pair.
  EXPECT_EQ(plain_metrics.at("frames").at(2).at("status"), "skipped");
  EXPECT_EQ(plain_metrics.at("frames").at(3).at("status"), "skipped");
  double first = 0.0;
  for (int k = 0; k < 5; ++k) {
    SCOPED_TRACE("frame " + std::to_string(k));
    char name[32];
    std::snprintf(name, sizeof(name), "frame_%05d", k);
    const double error = MeanError(ReadMesh(dir + "/realigned/" + name + ".obj"),
                                   ReadMesh(dir + "/seq/" + name + "/ground_truth.ply"));
    if (k == 0) first = error;
    // A realigned frame is a fit from scratch, within a millimetre of the first frame's on this
    // face (4.14 against 3.63 at the jaw's widest); a lost one would be skipped or far off.
    EXPECT_LT(error, first + 1.0) << "first frame " << first;
    const nlohmann::json& frame = metrics.at("frames").at(k);
    EXPECT_EQ(frame.at("status"), "ok");
    const bool cut = k == 2 || k == 4;
    ASSERT_EQ(frame.at("temporal").contains("realigned"), cut) << frame.at("temporal");
    if (cut) {
      EXPECT_TRUE(frame.at("temporal").at("realigned").at("taken").get<bool>());
    }
  }
  // Frames the tracking follows are left to it.
  EXPECT_EQ(testing::ReadFile(dir + "/plain/frame_00001.obj"),
            testing::ReadFile(dir + "/realigned/frame_00001.obj"));
}

// Re-anchoring alone lets the face jump between its two starts from frame to frame; the
// velocity term (every vertex pulled toward the last fit's face) takes the wobble out at little
// cost in accuracy (here 0.80 -> 0.51 mm of jitter: the RMS of the error's second difference in
// time, as bench-track measures it).
TEST(TrackCli, VelocityWeightTakesOutTheFrameToFrameWobble) {
  const int frames = 12;
  const std::string dir = MakeSequence("track_smooth", frames);
  struct Run {
    double jitter = 0.0, mean = 0.0;
  };
  auto run = [&](const std::string& out, const std::string& extra) {
    const Outcome outcome =
        RunFacefit(Track(dir, out, "--track_reanchor --track_iterations=10 " + extra));
    EXPECT_EQ(outcome.exit_code, 0) << outcome.output;
    std::vector<Points> errors;
    Run result;
    for (int k = 0; k < frames; ++k) {
      char name[32];
      std::snprintf(name, sizeof(name), "frame_%05d", k);
      const Mesh truth = ReadMesh(dir + "/seq/" + name + "/ground_truth.ply");
      const Mesh fitted = ReadMesh(out + "/" + name + ".obj");
      errors.push_back(fitted.positions - truth.positions);
      result.mean += MeanError(fitted, truth) / frames;
    }
    double sum = 0.0;
    for (int k = 1; k + 1 < frames; ++k) {
      sum += (errors[k + 1] - 2.0 * errors[k] + errors[k - 1]).rowwise().squaredNorm().mean();
    }
    result.jitter = std::sqrt(sum / (frames - 2));
    return result;
  };
  const Run plain = run(dir + "/plain", "");
  const Run smooth = run(dir + "/smooth", "--track_velocity_weight=0.03");
  EXPECT_LT(smooth.jitter, 0.8 * plain.jitter)
      << "plain " << plain.jitter << ", smooth " << smooth.jitter;
  EXPECT_LT(smooth.mean, plain.mean + 0.3) << "plain " << plain.mean << ", smooth " << smooth.mean;
  const nlohmann::json metrics =
      nlohmann::json::parse(testing::ReadFile(dir + "/smooth/metrics.json"));
  EXPECT_EQ(metrics.at("frames").at(3).at("temporal").at("velocity_weight"), 0.03);
  EXPECT_EQ(RunFacefit(Track(dir, dir + "/x", "--track_velocity_weight=-1")).exit_code, 2);
  EXPECT_EQ(RunFacefit(Track(dir, dir + "/x", "--track_acceleration_weight=nan")).exit_code, 2);
}

// Landmark files beside the frames (scan.csv beside scan.ply, as BU-4DFE's .bnd beside its
// frames) pull the template's landmark vertices: they end nearer their landmarks than without.
// A file with the wrong count skips its frame, naming the file and both counts.
TEST(TrackCli, LandmarksBesideTheFramesPullTheirVertices) {
  const int frames = 4;
  const std::string dir = MakeSequence("track_landmarks", frames);
  const std::vector<int> vertices = ReadVertexIndexList(dir + "/t.landmarks.txt");
  ASSERT_GE(vertices.size(), 5u);
  std::vector<Points> truth;
  for (int k = 0; k < frames; ++k) {
    const std::string folder = dir + "/seq/frame_0000" + std::to_string(k);
    const Mesh ground_truth = ReadMesh(folder + "/ground_truth.ply");
    Points landmarks(static_cast<Eigen::Index>(vertices.size()), 3);
    for (size_t l = 0; l < vertices.size(); ++l) {
      landmarks.row(l) = ground_truth.positions.row(vertices[l]);
    }
    WriteLandmarkCsv(folder + "/scan.csv", landmarks);
    truth.push_back(landmarks);
  }
  auto landmark_error = [&](const std::string& out) {
    double error = 0.0;
    for (int k = 0; k < frames; ++k) {
      const Mesh fitted = ReadMesh(out + "/frame_0000" + std::to_string(k) + ".obj");
      for (size_t l = 0; l < vertices.size(); ++l) {
        error += (fitted.positions.row(vertices[l]) - truth[k].row(l)).norm() /
                 (frames * vertices.size());
      }
    }
    return error;
  };
  const std::string landmarks_flag = "--template_landmarks=" + dir + "/t.landmarks.txt";
  ASSERT_EQ(RunFacefit(Track(dir, dir + "/plain")).exit_code, 0);
  const Outcome pulled = RunFacefit(Track(dir, dir + "/pulled", landmarks_flag));
  ASSERT_EQ(pulled.exit_code, 0) << pulled.output;
  const double without = landmark_error(dir + "/plain"), with = landmark_error(dir + "/pulled");
  EXPECT_LT(with, 0.5 * without) << "without " << without << ", with " << with;
  const nlohmann::json metrics =
      nlohmann::json::parse(testing::ReadFile(dir + "/pulled/metrics.json"));
  EXPECT_EQ(metrics.at("frames").at(0).at("alignment").at("source"),
            "sicp from the landmarks' similarity");
  EXPECT_NE(metrics.at("frames").at(2).at("landmarks").get<std::string>().find("scan.csv"),
            std::string::npos);

  WriteLandmarkCsv(dir + "/seq/frame_00002/scan.csv", truth[2].topRows(3));
  const Outcome short_file = RunFacefit(Track(dir, dir + "/short", landmarks_flag));
  ASSERT_EQ(short_file.exit_code, 0) << short_file.output;
  EXPECT_NE(short_file.output.find("frame_00002/scan.csv"), std::string::npos) << short_file.output;
  EXPECT_NE(short_file.output.find("(" + std::to_string(vertices.size()) + ")"), std::string::npos)
      << short_file.output;
  EXPECT_NE(short_file.output.find("3 landmarks"), std::string::npos) << short_file.output;
  const nlohmann::json short_metrics =
      nlohmann::json::parse(testing::ReadFile(dir + "/short/metrics.json"));
  EXPECT_EQ(short_metrics.at("frames").at(2).at("status"), "skipped");
  EXPECT_EQ(short_metrics.at("frames").at(3).at("status"), "ok");
}

// bench-track --bench_track_capture scores a capture whose frames share one topology by its own
// correspondence: here the synthetic sequence's ground truths (template topology), so a tracked
// vertex that stays on its point of the face scores near zero.
TEST(BenchTrack, ScoresACaptureByItsOwnCorrespondence) {
  const std::string dir = MakeSequence("bench_capture", 3);
  std::string frames;
  for (int k = 0; k < 3; ++k) {
    frames += (k ? "," : "") + dir + "/seq/frame_0000" + std::to_string(k) + "/ground_truth.ply";
  }
  const std::string bench = "bench-track --bench_track_template=" + dir + "/t.obj ";
  const Outcome run = RunFacefit(bench + "--bench_track_capture=" + frames);
  ASSERT_EQ(run.exit_code, 0) << run.output;
  EXPECT_NE(run.output.find("3 frames of 2"), std::string::npos) << run.output;
  const size_t row = run.output.find("| ground_truth.ply | ");
  ASSERT_NE(row, std::string::npos) << run.output;
  // The first frame's row: its anchors are the fit's own closest points, so the correspondence
  // error is the distance to the surface (both columns), a small fraction of the 80 mm face.
  std::istringstream cells(run.output.substr(row + 20));
  double mean = 0.0, median = 0.0, p90 = 0.0, surface = 0.0;
  char bar = 0;
  cells >> mean >> bar >> median >> bar >> p90 >> bar >> surface;
  EXPECT_LT(mean, 0.2) << run.output.substr(row, 120);
  EXPECT_NEAR(mean, surface, 1e-3) << run.output.substr(row, 120);
  const Outcome mixed = RunFacefit(bench + "--bench_track_capture=" + frames + "," + dir +
                                   "/seq/frame_00000/scan.ply");
  EXPECT_EQ(mixed.exit_code, 2) << mixed.output;
  EXPECT_NE(mixed.output.find("one topology"), std::string::npos) << mixed.output;
  const Outcome lone = RunFacefit("bench-track --bench_track_capture=" + frames);
  EXPECT_EQ(lone.exit_code, 2) << lone.output;
}

// bench-track on a whole head of the shared ict-head model with the ICT template: the sequence
// is made in-process and tracked, with the head's expression names; the two flags go together.
TEST(BenchTrack, TracksAWholeHeadOfTheHeadModel) {
  const Outcome lone = RunFacefit("bench-track --bench_track_head_model=somewhere");
  EXPECT_EQ(lone.exit_code, 2) << lone.output;
  EXPECT_NE(lone.output.find("--bench_track_template"), std::string::npos) << lone.output;
  FACEFIT_REQUIRE_SHARED_DATA();
  const std::string data = testing::SharedDataDir();
  const std::string head =
      "bench-track --bench_track_head_model=" + data + "/ict-head --bench_track_template=" + data +
      "/ict-face/neutral.obj --bench_track_frames=3 --bench_track_from_scratch=false ";
  const Outcome bad = RunFacefit(head + "--bench_track_expression=jaw_open:0:1:0");
  EXPECT_EQ(bad.exit_code, 2) << bad.output;
  EXPECT_NE(bad.output.find("jawOpen"), std::string::npos) << bad.output;  // The valid names.
  const Outcome run = RunFacefit(head + "--bench_track_expression=jawOpen:0:1:0 --track_reanchor");
  ASSERT_EQ(run.exit_code, 0) << run.output;
  EXPECT_NE(run.output.find("3 frames of a head of"), std::string::npos) << run.output;
  EXPECT_NE(run.output.find("9409-vertex template"), std::string::npos) << run.output;
  EXPECT_NE(run.output.find("tracked: mean per-frame error"), std::string::npos) << run.output;
}

}  // namespace
}  // namespace facefit
