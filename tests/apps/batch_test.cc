// facefit batch: every scan fitted as `facefit fit` fits it, the summary and index, reruns that
// skip what is done and redo what changed, faults that become failed rows, a batch killed midway
// and rerun, shards merged, the exit codes; and an array job on a real Slurm cluster.

#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "facefit/io/read_mesh.h"
#include "support/test_data.h"

namespace facefit {
namespace {

namespace fs = std::filesystem;

using testing::Outcome;
using testing::RunFacefit;

// A 2000-vertex template and `count` synthetic scans of other faces (about 19k points each) in
// dir/scans/sN/scan.ply.
std::string MakeDataSet(const std::string& name, int count) {
  const std::string dir = testing::MakeTempDir(name);
  const Outcome t = RunFacefit("synth-template --resolution=2000 --out_mesh=" + dir + "/t.obj");
  EXPECT_EQ(t.exit_code, 0) << t.output;
  for (int seed = 1; seed <= count; ++seed) {
    const Outcome s = RunFacefit("synth-scan --seed=" + std::to_string(seed) +
                                 " --resolution=2000 --scanner_rows=120 --scanner_cols=160 "
                                 "--scanner_pixel_mm=2.8 --out_dir=" +
                                 dir + "/scans/s" + std::to_string(seed));
    EXPECT_EQ(s.exit_code, 0) << s.output;
  }
  return dir;
}

// A short schedule keeps the test quick; the batch machinery does not depend on it.
const char* kQuick = " --stages=2 --iterations_per_stage=3";

std::string Batch(const std::string& data, const std::string& out, const std::string& extra = "") {
  return "batch --template=" + data + "/t.obj --inputs='" + data +
         "/scans/*/scan.ply' --out_dir=" + out + kQuick + " " + extra;
}

// summary.csv as id -> its fields.
std::map<std::string, std::vector<std::string>> ReadSummary(const std::string& out) {
  std::map<std::string, std::vector<std::string>> rows;
  std::istringstream text(testing::ReadFile(out + "/summary.csv"));
  std::string line;
  std::getline(text, line);
  EXPECT_EQ(line, "id,input,status,reasons,rms,accepted_fraction,scale,seconds,peak_mb");
  while (std::getline(text, line)) {
    std::vector<std::string> fields;
    std::stringstream stream(line);
    std::string field;
    while (std::getline(stream, field, ',')) fields.push_back(field);
    rows[fields.at(0)] = fields;
  }
  return rows;
}

// Every file under `dir`, relative paths.
std::set<std::string> FilesUnder(const std::string& dir) {
  std::set<std::string> files;
  for (const auto& entry : fs::recursive_directory_iterator(dir)) {
    if (entry.is_regular_file()) files.insert(fs::relative(entry.path(), dir).string());
  }
  return files;
}

TEST(BatchCli, FitsEveryScanAsFitDoesAndWritesSummaryAndIndex) {
  const std::string data = MakeDataSet("batch_local", 3);
  const std::string out = data + "/out";
  const Outcome run = RunFacefit(Batch(data, out, "--jobs=2"));
  ASSERT_EQ(run.exit_code, 0) << run.output;
  EXPECT_NE(run.output.find("0 done already, 3 to fit, 2 at a time"), std::string::npos)
      << run.output;
  EXPECT_NE(run.output.find("[3/3]"), std::string::npos) << run.output;

  const auto rows = ReadSummary(out);
  ASSERT_EQ(rows.size(), 3u);
  const std::string html = testing::ReadFile(out + "/index.html");
  for (const std::string id : {"s1-scan", "s2-scan", "s3-scan"}) {
    ASSERT_EQ(rows.count(id), 1u) << id;
    EXPECT_EQ(rows.at(id).at(2), "ok");
    EXPECT_GT(std::stod(rows.at(id).at(4)), 0.0);  // rms
    EXPECT_NE(html.find("<img src=\"" + id + "/thumbnail.png\""), std::string::npos);
    for (const char* name :
         {"fitted.obj", "metrics.json", "thumbnail.png", "log.txt", "done.json"}) {
      EXPECT_TRUE(fs::is_regular_file(out + "/" + id + "/" + name)) << id << "/" << name;
    }
    const nlohmann::json metrics =
        nlohmann::json::parse(testing::ReadFile(out + "/" + id + "/metrics.json"));
    EXPECT_EQ(metrics.at("verdict").at("status"), "ok");
  }

  // --texture adds the texture step's outputs (and, being a flag of the outputs, redoes the scan).
  const Outcome textured =
      RunFacefit(Batch(data, out, "--texture --inputs='" + data + "/scans/s1/scan.ply'"));
  ASSERT_EQ(textured.exit_code, 0) << textured.output;
  EXPECT_TRUE(fs::is_regular_file(out + "/scan/texture/atlas.png")) << textured.output;
  EXPECT_TRUE(
      nlohmann::json::parse(testing::ReadFile(out + "/scan/metrics.json")).contains("texture"));

  // The same fit as `facefit fit` with the same flags, vertex for vertex.
  const Outcome fit = RunFacefit("fit --template=" + data + "/t.obj --scan=" + data +
                                 "/scans/s2/scan.ply --out_mesh=" + data + "/alone.obj" + kQuick);
  ASSERT_EQ(fit.exit_code, 0) << fit.output;
  const Mesh alone = ReadMesh(data + "/alone.obj");
  const Mesh batched = ReadMesh(out + "/s2-scan/fitted.obj");
  ASSERT_EQ(alone.num_vertices(), batched.num_vertices());
  EXPECT_EQ((alone.positions - batched.positions).cwiseAbs().maxCoeff(), 0.0);
}

TEST(BatchCli, RerunSkipsDoneScansAndRedoesChangedInputsAndFlags) {
  const std::string data = MakeDataSet("batch_rerun", 2);
  const std::string out = data + "/out";
  ASSERT_EQ(RunFacefit(Batch(data, out)).exit_code, 0);
  const std::string first = testing::ReadFile(out + "/s1-scan/fitted.obj");

  Outcome again = RunFacefit(Batch(data, out));
  ASSERT_EQ(again.exit_code, 0) << again.output;
  EXPECT_NE(again.output.find("2 done already, 0 to fit"), std::string::npos) << again.output;
  EXPECT_EQ(testing::ReadFile(out + "/s1-scan/fitted.obj"), first);

  // Another scan's bytes under s1's name: only s1 is fitted again.
  fs::copy_file(data + "/scans/s2/scan.ply", data + "/scans/s1/scan.ply",
                fs::copy_options::overwrite_existing);
  again = RunFacefit(Batch(data, out));
  ASSERT_EQ(again.exit_code, 0) << again.output;
  EXPECT_NE(again.output.find("1 done already, 1 to fit"), std::string::npos) << again.output;
  EXPECT_EQ(testing::ReadFile(out + "/s1-scan/fitted.obj"),
            testing::ReadFile(out + "/s2-scan/fitted.obj"));

  // A flag that changes the fit redoes every scan; one that does not (--jobs) redoes none.
  again = RunFacefit(Batch(data, out, "--kc=3"));
  EXPECT_NE(again.output.find("0 done already, 2 to fit"), std::string::npos) << again.output;
  again = RunFacefit(Batch(data, out, "--kc=3 --jobs=1"));
  EXPECT_NE(again.output.find("2 done already, 0 to fit"), std::string::npos) << again.output;
}

TEST(BatchCli, CorruptAndUnreadableScansBecomeFailedRowsWhileTheRestFinish) {
  const std::string data = MakeDataSet("batch_faults", 2);
  std::ofstream(data + "/scans/corrupt.ply")
      << "ply\nformat ascii 1.0\nelement vertex 3\nend_header\n1 2\n";
  fs::create_symlink(data + "/nowhere.ply", data + "/scans/unreadable.ply");  // Dangling.
  const std::string out = data + "/out";
  const std::string batch = "batch --template=" + data + "/t.obj --inputs='" + data +
                            "/scans/*' --out_dir=" + out + kQuick;
  // The glob also matches the scan folders, which are ignored (no mesh extension).
  const Outcome run = RunFacefit(batch);
  ASSERT_EQ(run.exit_code, 3) << run.output;
  Outcome again = RunFacefit("batch --template=" + data + "/t.obj --inputs='" + data +
                             "/scans/*/scan.ply' --out_dir=" + data + "/good" + kQuick);
  ASSERT_EQ(again.exit_code, 0) << again.output;

  const auto rows = ReadSummary(out);
  ASSERT_EQ(rows.size(), 2u);  // corrupt and unreadable; the scans in subfolders are not matched.
  EXPECT_EQ(rows.at("corrupt").at(2), "failed");
  EXPECT_NE(rows.at("corrupt").at(3).find("corrupt.ply"), std::string::npos);
  EXPECT_EQ(rows.at("unreadable").at(2), "failed");
  EXPECT_NE(rows.at("unreadable").at(3).find("cannot open"), std::string::npos);

  // Among good ones, through a manifest: the good scans finish, the bad rows say why.
  std::ofstream(data + "/m.csv") << "input,id,note\n"
                                 << "scans/corrupt.ply,corrupt,x\n"
                                 << "scans/s1/scan.ply,first,\n"
                                 << "scans/unreadable.ply,unreadable,\n"
                                 << "scans/s2/scan.ply,second,\n";
  const std::string manifest = "batch --template=" + data + "/t.obj --manifest=" + data +
                               "/m.csv --out_dir=" + data + "/mixed --jobs=2" + kQuick;
  const Outcome mixed = RunFacefit(manifest);
  ASSERT_EQ(mixed.exit_code, 3) << mixed.output;
  const auto mixed_rows = ReadSummary(data + "/mixed");
  EXPECT_EQ(mixed_rows.at("first").at(2), "ok");
  EXPECT_EQ(mixed_rows.at("second").at(2), "ok");
  EXPECT_EQ(mixed_rows.at("corrupt").at(2), "failed");
  EXPECT_EQ(mixed_rows.at("unreadable").at(2), "failed");
  EXPECT_EQ(testing::ReadFile(data + "/mixed/first/fitted.obj").size(),
            testing::ReadFile(data + "/good/s1-scan/fitted.obj").size());
  const std::string html = testing::ReadFile(data + "/mixed/index.html");
  EXPECT_LT(html.find(">corrupt<"), html.find(">first<"));  // Failed rows first.

  // A scan that failed on its bytes is done until they change, unless --retry_failed; one that
  // could not be read is tried again (it may be readable now).
  again = RunFacefit(manifest);
  EXPECT_NE(again.output.find("3 done already, 1 to fit"), std::string::npos) << again.output;
  again = RunFacefit(manifest + " --retry_failed");
  EXPECT_NE(again.output.find("2 done already, 2 to fit"), std::string::npos) << again.output;
}

TEST(BatchCli, ABatchKilledMidwayAndRerunEndsAsAnUninterruptedRun) {
  const std::string data = MakeDataSet("batch_kill", 4);
  const std::string whole = data + "/whole", killed = data + "/killed";
  ASSERT_EQ(RunFacefit(Batch(data, whole, "--jobs=2")).exit_code, 0);

  const pid_t pid = fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    const std::string command = testing::FacefitBinary() + " " + Batch(data, killed, "--jobs=2") +
                                " > " + data + "/killed.log 2>&1";
    execl("/bin/sh", "sh", "-c", ("exec " + command).c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
  // Kill it once the first scan is done and others are in flight.
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(120);
  while (!fs::exists(killed + "/s1-scan/done.json") &&
         std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  ASSERT_EQ(kill(pid, SIGKILL), 0);
  int status = 0;
  waitpid(pid, &status, 0);
  ASSERT_TRUE(WIFSIGNALED(status)) << testing::ReadFile(data + "/killed.log");
  std::this_thread::sleep_for(std::chrono::milliseconds(200));  // Workers die with the batch.
  EXPECT_FALSE(fs::exists(killed + "/summary.csv"));

  const Outcome rerun = RunFacefit(Batch(data, killed, "--jobs=2"));
  ASSERT_EQ(rerun.exit_code, 0) << rerun.output;
  EXPECT_EQ(rerun.output.find("0 done already"), std::string::npos) << rerun.output;

  std::set<std::string> files = FilesUnder(killed), expected = FilesUnder(whole);
  EXPECT_EQ(files, expected);
  for (const std::string& file : files) {
    EXPECT_EQ(file.find(".tmp-"), std::string::npos) << file;
    if (file.size() > 10 && file.substr(file.size() - 10) == "fitted.obj") {
      EXPECT_EQ(testing::ReadFile(killed + "/" + file), testing::ReadFile(whole + "/" + file))
          << file;
    }
  }
}

TEST(BatchCli, ShardsMergedEqualOneRunAndSlurmArrayVariablesPickTheShard) {
  const std::string data = MakeDataSet("batch_shards", 4);
  const std::string whole = data + "/whole", sharded = data + "/sharded";
  ASSERT_EQ(RunFacefit(Batch(data, whole, "--jobs=2")).exit_code, 0);
  Outcome shard = RunFacefit(Batch(data, sharded, "--shard=0/3"));
  ASSERT_EQ(shard.exit_code, 0) << shard.output;
  EXPECT_NE(shard.output.find("shard 0/3: 2 of them"), std::string::npos) << shard.output;
  EXPECT_FALSE(fs::exists(sharded + "/summary.csv"));  // --merge writes it.
  // Tasks 1 and 2 of an array 0-2, as Slurm describes them.
  for (const char* task : {"1", "2"}) {
    shard.exit_code = testing::RunCommand(
        std::string("SLURM_ARRAY_TASK_ID=") + task +
            " SLURM_ARRAY_TASK_MIN=0 SLURM_ARRAY_TASK_MAX=2 SLURM_ARRAY_TASK_COUNT=3 " +
            testing::FacefitBinary() + " " + Batch(data, sharded),
        &shard.output);
    ASSERT_EQ(shard.exit_code, 0) << shard.output;
    EXPECT_NE(shard.output.find(std::string("shard ") + task + "/3: 1 of them"), std::string::npos)
        << shard.output;
  }
  const Outcome merge = RunFacefit("batch --merge --out_dir=" + sharded);
  ASSERT_EQ(merge.exit_code, 0) << merge.output;
  const auto rows = ReadSummary(sharded), expected = ReadSummary(whole);
  ASSERT_EQ(rows.size(), expected.size());
  for (const auto& [id, fields] : expected) {
    for (int column : {0, 1, 2, 3, 4, 5, 6})
      EXPECT_EQ(rows.at(id).at(column), fields.at(column)) << id;
    EXPECT_EQ(testing::ReadFile(sharded + "/" + id + "/fitted.obj"),
              testing::ReadFile(whole + "/" + id + "/fitted.obj"));
  }
}

TEST(BatchCli, ScanWithoutAFaceIsSuspectAndBadRequestsAreExitTwo) {
  const std::string data = MakeDataSet("batch_codes", 1);
  fs::create_directories(data + "/odd");
  WriteMesh(data + "/odd/ball.ply", testing::MakeSphere(40, 80, 90.0));
  const Outcome ball = RunFacefit("batch --template=" + data + "/t.obj --inputs='" + data +
                                  "/odd/*.ply' --out_dir=" + data + "/out" + kQuick);
  EXPECT_EQ(ball.exit_code, 3) << ball.output;
  EXPECT_EQ(ReadSummary(data + "/out").at("ball").at(2), "suspect");

  const std::string t = " --template=" + data + "/t.obj";
  std::ofstream(data + "/scans/inside.csv") << "id,input\ns1,s1/scan.ply\n";  // D/s1 holds it.
  const struct {
    std::string arguments, expected;
  } refused[] = {
      {"batch" + t + " --out_dir=" + data + "/x", "exactly one of them"},
      {"batch" + t + " --inputs='a/*.ply' --manifest=m.csv --out_dir=" + data + "/x", "both"},
      {"batch" + t + " --inputs='" + data + "/none/*.ply' --out_dir=" + data + "/x",
       "at least one scan"},
      {"batch" + t + " --inputs='" + data + "/scans/*/scan.ply'", "--out_dir"},
      {"batch" + t + " --inputs='" + data + "/scans/*/scan.ply' --out_dir=" + data +
           "/x --shard=2/2",
       "K/N"},
      {"batch" + t + " --inputs='" + data + "/scans/*/scan.ply' --out_dir=" + data + "/x --jobs=-1",
       "--jobs"},
      {"batch" + t + " --inputs='" + data + "/scans/*/scan.ply' --out_dir=" + data +
           "/x --stages=0",
       "stages"},
      {"batch --merge --out_dir=" + data + "/scans", "done-records"},
      {"batch" + t + " --manifest=" + data + "/nothere.csv --out_dir=" + data + "/x",
       "nothere.csv"},
      {"batch" + t + " --manifest=" + data + "/scans/inside.csv --out_dir=" + data + "/scans",
       "outside the output folder"},
  };
  for (const auto& c : refused) {
    const Outcome outcome = RunFacefit(c.arguments);
    EXPECT_EQ(outcome.exit_code, 2) << c.arguments << "\n" << outcome.output;
    EXPECT_NE(outcome.output.find(c.expected), std::string::npos) << c.arguments << "\n"
                                                                  << outcome.output;
  }
  // The template inside the folder of a scan the run would redo.
  fs::create_directories(data + "/out2/s1-scan");
  fs::copy_file(data + "/t.obj", data + "/out2/s1-scan/t.obj");
  const Outcome template_inside =
      RunFacefit("batch --template=" + data + "/out2/s1-scan/t.obj --inputs='" + data +
                 "/scans/*/scan.ply' --out_dir=" + data + "/out2");
  EXPECT_EQ(template_inside.exit_code, 2) << template_inside.output;
  EXPECT_TRUE(fs::exists(data + "/out2/s1-scan/t.obj"));
  std::ofstream(data + "/bad_id.csv") << "id,input\n../up,scans/s1/scan.ply\n";
  const Outcome bad_id =
      RunFacefit("batch" + t + " --manifest=" + data + "/bad_id.csv --out_dir=" + data + "/x");
  EXPECT_EQ(bad_id.exit_code, 2);
  EXPECT_NE(bad_id.output.find("bad_id.csv:2"), std::string::npos) << bad_id.output;
  std::ofstream(data + "/twice.csv") << "id,input\na,scans/s1/scan.ply\na,scans/s1/scan.ply\n";
  const Outcome twice =
      RunFacefit("batch" + t + " --manifest=" + data + "/twice.csv --out_dir=" + data + "/x");
  EXPECT_EQ(twice.exit_code, 2);
  EXPECT_NE(twice.output.find("one scan per id"), std::string::npos) << twice.output;
}

// A single-node Slurm cluster on localhost (Debian's slurm-wlm and munge; munged, slurmctld and
// slurmd started in a scratch folder by tests/tools/slurm_localhost.sh, stopped at the end) runs
// scripts/slurm/facefit-array.sbatch as an array of 3 tasks over 12 scans; merged, the outputs
// equal a local --jobs=2 run's. Where Slurm cannot start, the failure shows the daemons' logs.
TEST(BatchSlurm, AnArrayOfThreeTasksMergedEqualsALocalRun) {
  const std::string cluster = testing::MakeTempDir("slurm_cluster");
  const std::string control = testing::SourceDir() + "/tests/tools/slurm_localhost.sh";
  struct StopCluster {
    std::string command;
    ~StopCluster() { testing::RunCommand(command); }
  } stop{control + " stop " + cluster};
  std::string started;
  ASSERT_EQ(testing::RunCommand(control + " start " + cluster, &started), 0)
      << "the Slurm cluster did not start:\n"
      << started;

  const std::string data = MakeDataSet("batch_slurm", 12);
  const std::string flags = " --template=" + data + "/t.obj --inputs='" + data +
                            "/scans/*/scan.ply' --out_dir=" + data + "/cluster" + kQuick;
  std::string submitted;
  const int code = testing::RunCommand(
      "SLURM_CONF=" + cluster + "/slurm.conf FACEFIT=" + testing::FacefitBinary() +
          " timeout 600 sbatch --wait --array=0-2 --cpus-per-task=1 --output=" + data +
          "/task_%a.out " + testing::SourceDir() + "/scripts/slurm/facefit-array.sbatch" + flags,
      &submitted);
  std::string tasks;
  for (int task = 0; task < 3; ++task) {
    const std::string log = testing::ReadFile(data + "/task_" + std::to_string(task) + ".out");
    tasks += "--- task " + std::to_string(task) + ":\n" + log;
    EXPECT_NE(log.find("shard " + std::to_string(task) + "/3: 4 of them"), std::string::npos)
        << log;
  }
  // sbatch --wait returns the tasks' highest exit code: 3 when a scan is suspect.
  ASSERT_TRUE(code == 0 || code == 3) << code << "\n" << submitted << tasks;
  EXPECT_FALSE(fs::exists(data + "/cluster/summary.csv"));
  const Outcome merge = RunFacefit("batch --merge --out_dir=" + data + "/cluster");
  EXPECT_EQ(merge.exit_code, code) << merge.output;

  const Outcome local = RunFacefit(Batch(data, data + "/local", "--jobs=2"));
  EXPECT_EQ(local.exit_code, code) << local.output;
  const auto rows = ReadSummary(data + "/cluster"), expected = ReadSummary(data + "/local");
  ASSERT_EQ(rows.size(), 12u);
  ASSERT_EQ(expected.size(), 12u);
  for (const auto& [id, fields] : expected) {
    for (int column : {0, 1, 2, 3, 4, 5, 6})
      EXPECT_EQ(rows.at(id).at(column), fields.at(column)) << id;
    const Mesh on_cluster = ReadMesh(data + "/cluster/" + id + "/fitted.obj");
    const Mesh here = ReadMesh(data + "/local/" + id + "/fitted.obj");
    ASSERT_EQ(on_cluster.num_vertices(), here.num_vertices());
    EXPECT_EQ((on_cluster.positions - here.positions).cwiseAbs().maxCoeff(), 0.0) << id;
  }
}

}  // namespace
}  // namespace facefit
