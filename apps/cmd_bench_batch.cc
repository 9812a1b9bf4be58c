// facefit bench-batch: the throughput of `facefit batch` and its overhead over the bare fits a
// shell loop of `facefit fit` runs, on synthetic 100k-point scans with default flags. Both run
// the same scans with the same number of processes at a time, alternating which goes first; the
// ratio is within one run. Also: what the machinery costs inside a worker (hashing, metrics,
// thumbnail, done-record), the peak memory per job, and a rerun with every scan done.

#include <gflags/gflags.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "apps/batch.h"
#include "apps/command.h"
#include "apps/flags_common.h"
#include "apps/run_self.h"
#include "facefit/io/file_bytes.h"
#include "facefit/io/read_mesh.h"
#include "facefit/util/atomic_file.h"
#include "facefit/util/errors.h"
#include "facefit/util/stopwatch.h"

DEFINE_int32(bench_batch_scans, 6, "Scans in the data set (>= 1).");
DEFINE_int32(bench_batch_points, 100000,
             "Points per scan (the virtual scanner's grid is scaled to give about this many; "
             ">= 5000).");
DEFINE_string(bench_batch_jobs, "1,2", "Processes at a time to measure, comma-separated (>= 1).");
DEFINE_int32(
    bench_batch_rounds, 2,
    "Rounds per job count (>= 1); even rounds run the batch first, odd ones the bare fits.");
DEFINE_string(
    bench_batch_work_dir, "",
    "Folder for the scans and outputs (created; kept). Default: a fresh temporary folder, "
    "removed at the end.");

namespace facefit::app {
namespace {

namespace fs = std::filesystem;

double Median(std::vector<double> values) {
  std::sort(values.begin(), values.end());
  const size_t n = values.size();
  return n % 2 == 1 ? values[n / 2] : 0.5 * (values[n / 2 - 1] + values[n / 2]);
}

int RunBenchBatch(const std::vector<std::string>& positional) {
  if (!positional.empty())
    ThrowExpected("facefit bench-batch", "flags only", "'" + positional[0] + "'");
  if (FLAGS_bench_batch_scans < 1) {
    ThrowExpected("--bench_batch_scans", ">= 1", std::to_string(FLAGS_bench_batch_scans));
  }
  if (FLAGS_bench_batch_points < 5000) {
    ThrowExpected("--bench_batch_points", ">= 5000", std::to_string(FLAGS_bench_batch_points));
  }
  if (FLAGS_bench_batch_rounds < 1) {
    ThrowExpected("--bench_batch_rounds", ">= 1", std::to_string(FLAGS_bench_batch_rounds));
  }
  std::vector<int> job_counts;
  for (const std::string& entry : SplitList(FLAGS_bench_batch_jobs, "--bench_batch_jobs", {})) {
    long long jobs = 0;
    if (!ParseInt(entry, &jobs) || jobs < 1)
      ThrowExpected("--bench_batch_jobs", "integers >= 1", "'" + entry + "'");
    job_counts.push_back(static_cast<int>(jobs));
  }
  const bool temporary = FLAGS_bench_batch_work_dir.empty();
  const fs::path work =
      temporary ? fs::temp_directory_path() / ("facefit_bench_batch." + std::to_string(getpid()))
                : fs::path(FLAGS_bench_batch_work_dir);
  MakeDirectories(work.string());
  const std::string log = (work / "runs.log").string();

  // The 8k synthetic template and the scans: the scanner's grid scaled from 480 x 640 (67k points
  // at 0.7 mm) at a fixed field of view, as in make bench's scan-size section.
  const double f = std::sqrt(FLAGS_bench_batch_points / 66800.0);
  const std::string template_path = (work / "template.obj").string();
  std::vector<std::vector<std::string>> synth = {
      {"synth-template", "--resolution=8000", "--out_mesh=" + template_path}};
  std::vector<std::string> scans;
  for (int seed = 1; seed <= FLAGS_bench_batch_scans; ++seed) {
    const std::string dir = (work / "scans" / ("scan_" + std::to_string(seed))).string();
    synth.push_back({"synth-scan", "--seed=" + std::to_string(seed), "--resolution=8000",
                     "--scanner_rows=" + std::to_string(std::lround(480 * f)),
                     "--scanner_cols=" + std::to_string(std::lround(640 * f)),
                     "--scanner_pixel_mm=" + std::to_string(0.7 / f), "--out_dir=" + dir});
    scans.push_back(dir + "/scan.ply");
  }
  RunSelf(synth, 2, log);
  int points = 0;
  for (const std::string& scan : scans) points += ReadMesh(scan).num_vertices();
  std::printf(
      "facefit bench-batch: %d synthetic scans of %d points on average, 8k-vertex "
      "template (%d vertices), default flags\n",
      FLAGS_bench_batch_scans, points / FLAGS_bench_batch_scans,
      ReadMesh(template_path).num_vertices());
  std::printf(
      "bare: `facefit fit --out_mesh --out_metrics` per scan, J at a time; batch: `facefit "
      "batch --jobs=J` (fitted.obj, metrics.json, thumbnail, done-record, log)\n\n");
  std::printf(
      "| jobs | round | first | bare fits s | batch s | batch / bare | batch scans/hour |\n");
  std::printf("|---|---|---|---|---|---|---|\n");

  const std::string inputs = (work / "scans" / "*" / "scan.ply").string();
  std::map<int, std::vector<double>> ratios, throughput;
  std::string last_out;
  for (const int jobs : job_counts) {
    for (int round = 0; round < FLAGS_bench_batch_rounds; ++round) {
      const std::string bare_dir = (work / ("bare_" + std::to_string(jobs))).string();
      const std::string out = (work / ("batch_" + std::to_string(jobs))).string();
      fs::remove_all(bare_dir);
      fs::remove_all(out);
      MakeDirectories(bare_dir);
      std::vector<std::vector<std::string>> bare;
      for (size_t k = 0; k < scans.size(); ++k) {
        const std::string stem = bare_dir + "/" + std::to_string(k);
        bare.push_back({"fit", "--template=" + template_path, "--scan=" + scans[k],
                        "--out_mesh=" + stem + ".obj", "--out_metrics=" + stem + ".json"});
      }
      const std::vector<std::vector<std::string>> batch = {
          {"batch", "--template=" + template_path, "--inputs=" + inputs, "--out_dir=" + out,
           "--jobs=" + std::to_string(jobs)}};
      const bool batch_first = round % 2 == 0;
      double bare_seconds = 0.0, batch_seconds = 0.0;
      if (batch_first) batch_seconds = RunSelf(batch, 1, log);
      bare_seconds = RunSelf(bare, jobs, log);
      if (!batch_first) batch_seconds = RunSelf(batch, 1, log);
      ratios[jobs].push_back(batch_seconds / bare_seconds);
      throughput[jobs].push_back(3600.0 * scans.size() / batch_seconds);
      std::printf("| %d | %d | %s | %.2f | %.2f | %.3f | %.0f |\n", jobs, round + 1,
                  batch_first ? "batch" : "bare", bare_seconds, batch_seconds,
                  batch_seconds / bare_seconds, 3600.0 * scans.size() / batch_seconds);
      std::fflush(stdout);
      // The same fitted vertices either way.
      for (size_t k = 0; k < scans.size(); ++k) {
        const Mesh a = ReadMesh(bare_dir + "/" + std::to_string(k) + ".obj");
        const Mesh b = ReadMesh(out + "/scan_" + std::to_string(k + 1) + "-scan/fitted.obj");
        if (a.positions != b.positions) {
          throw std::runtime_error("bench-batch: batch and fit disagree on scan " + scans[k]);
        }
      }
      last_out = out;
    }
  }
  std::printf("\n");
  for (const int jobs : job_counts) {
    std::printf("jobs %d: batch / bare median %.3f (overhead %+.1f %%), %.0f scans/hour\n", jobs,
                Median(ratios[jobs]), 100.0 * (Median(ratios[jobs]) - 1.0),
                Median(throughput[jobs]));
  }
  // Inside the workers of the last run: the machinery around each fit.
  const std::vector<BatchRecord> records = ReadAllBatchRecords(last_out);
  double seconds = 0.0, fit_seconds = 0.0, peak = 0.0;
  for (const BatchRecord& r : records) {
    seconds += r.seconds;
    fit_seconds += r.fit_seconds;
    peak = std::max(peak, r.peak_memory_mb);
  }
  std::printf(
      "per scan in a worker: %.3f s, of which reading, aligning, fitting and writing the "
      "mesh %.3f s; the rest (hash, metrics, thumbnail, done-record) %.1f %% of the fit; "
      "peak memory per job %.0f MB\n",
      seconds / records.size(), fit_seconds / records.size(),
      100.0 * (seconds - fit_seconds) / fit_seconds, peak);
  const double rerun = RunSelf(
      {{"batch", "--template=" + template_path, "--inputs=" + inputs, "--out_dir=" + last_out}}, 1,
      log);
  std::printf(
      "rerun with every scan done (hashes checked, nothing fitted): %.3f s, %.1f ms per "
      "scan\n",
      rerun, 1000.0 * rerun / scans.size());
  std::printf("fitted vertices of batch and fit: identical on every scan and run\n");
  if (temporary) fs::remove_all(work);
  return 0;
}

}  // namespace

FACEFIT_REGISTER_COMMAND(
    "bench-batch", "Benchmark facefit batch: throughput and overhead over bare fits",
    "[--bench_batch_scans=6] [--bench_batch_points=100000] [--bench_batch_jobs=1,2] "
    "[--bench_batch_rounds=2] [--bench_batch_work_dir=D]",
    {"cmd_bench_batch.cc"}, RunBenchBatch);

}  // namespace facefit::app
