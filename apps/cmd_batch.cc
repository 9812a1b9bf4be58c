// facefit batch: fits every scan of a data set as `facefit fit` would, each in its own worker
// process, --jobs at a time. Resumable (a scan is done when its done-record matches the input's
// bytes, the template and the flags), shardable (--shard=K/N, or the task of a Slurm array), and
// summarised in D/summary.csv and D/index.html.

#include <fcntl.h>
#include <gflags/gflags.h>
#include <sched.h>
#include <sys/prctl.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "apps/batch.h"
#include "apps/command.h"
#include "apps/flags_common.h"
#include "apps/flags_fit.h"
#include "apps/flags_sicp.h"
#include "apps/flags_texture.h"
#include "apps/scan_fit.h"
#include "facefit/io/file_bytes.h"
#include "facefit/io/image.h"
#include "facefit/io/read_mesh.h"
#include "facefit/pipeline/texture.h"
#include "facefit/render/mesh_pictures.h"
#include "facefit/util/atomic_file.h"
#include "facefit/util/errors.h"
#include "facefit/util/hash.h"
#include "facefit/util/parallel.h"
#include "facefit/util/stopwatch.h"

DEFINE_string(inputs, "",
              "The scans: a quoted shell pattern that facefit expands, wildcards * ? [...] in any "
              "folder (e.g. 'scans/*.ply', 'frgc/*/*.abs.gz'); files without a mesh extension "
              "(.obj .ply .abs .abs.gz .wrl) are ignored. A scan's id is its path below the "
              "pattern's first wildcard folder, extension dropped, '/' as '-'. Or --manifest.");
DEFINE_string(manifest, "",
              "The scans as a CSV file: a header naming the columns id and input (others are "
              "ignored), one scan per line; ids of letters, digits, '.', '_', '-'; inputs "
              "relative to the manifest's folder. Or --inputs.");
DEFINE_int32(jobs, 0,
             "Scans fitted at a time, each in its own process (>= 0; 0 = the CPUs this process "
             "may run on, i.e. a Slurm task's allocation). Each job holds one scan: its memory "
             "is the fit's (peak_mb in summary.csv).");
DEFINE_string(shard, "",
              "K/N (0 <= K < N): fit every N-th scan of the sorted list, starting at the K-th. "
              "Unset inside a Slurm array job: the task's place in the array. Shards write into "
              "the same --out_dir; --merge then builds the summary.");
DEFINE_bool(texture, false,
            "Also reconstruct each scan's texture (eq. 6) into D/<id>/texture/ (the scans need "
            "colours or a texture image; --atlas_size, --atlas_sample_spacing).");
DEFINE_bool(merge, false,
            "Only rebuild D/summary.csv and D/index.html from every done-record in --out_dir "
            "(after the shards of a Slurm array); no fitting.");
DEFINE_bool(retry_failed, false,
            "Also redo the scans recorded as failed (by default a scan that failed on its input "
            "is done until its input or the flags change; crashed workers are always redone).");

namespace facefit::app {
namespace {

namespace fs = std::filesystem;

struct BatchContext {
  std::string out_dir;
  std::string template_path;
  const Mesh* template_mesh = nullptr;
  std::string template_hash;
  std::map<std::string, std::string> flags;
  std::string flags_hash;
  ScanFitOptions options;
  TextureOptions texture_options;
  int threads_per_job = 1;
};

// Every flag that shapes a scan's outputs, current values (defaults included, so a new default
// redoes the scans too).
std::map<std::string, std::string> OutputFlags() {
  std::vector<gflags::CommandLineFlagInfo> all;
  gflags::GetAllFlags(&all);
  std::map<std::string, std::string> flags;
  for (const gflags::CommandLineFlagInfo& flag : all) {
    const std::string file = fs::path(flag.filename).filename().string();
    const bool fit = file == "flags_fit.cc" || file == "flags_sicp.cc" || file == "flags_loss.cc";
    const bool texture =
        FLAGS_texture && (flag.name == "atlas_size" || flag.name == "atlas_sample_spacing");
    if (fit || texture || flag.name == "texture" || flag.name == "scan_uv_v_down") {
      flags[flag.name] = flag.current_value;
    }
  }
  return flags;
}

std::string FlagsHash(const std::map<std::string, std::string>& flags) {
  std::string text;
  for (const auto& [name, value] : flags) text += name + "=" + value + "\n";
  return Fnv1a64Hex(text);
}

int AvailableCpus() {
  cpu_set_t set;
  if (sched_getaffinity(0, sizeof(set), &set) == 0) return std::max(1, CPU_COUNT(&set));
  return std::max(1u, std::thread::hardware_concurrency());
}

std::string ScanDir(const BatchContext& context, const BatchScan& scan) {
  return (fs::path(context.out_dir) / scan.id).string();
}

BatchRecord NewRecord(const BatchContext& context, const BatchScan& scan) {
  BatchRecord record;
  record.id = scan.id;
  record.input = scan.input;
  record.template_hash = context.template_hash;
  record.flags_hash = context.flags_hash;
  record.flags = context.flags;
  return record;
}

// The fitted face (blue) over the scan (grey), front view, for index.html.
void WriteThumbnail(const std::string& path, const Mesh& scan, const Mesh& fitted,
                    const Sim3& scan_from_template) {
  PictureOptions options;
  options.width = 200;
  options.height = 200;
  options.supersample = 1;
  const ViewFrame frame = ViewFrame().Rotated(scan_from_template.rotation);
  WritePng(path, OverlayPicture(scan, fitted, frame, View::kFront, options));
}

// One scan, as `facefit fit` does it, plus the thumbnail; runs in the worker process.
BatchRecord FitScan(const BatchContext& context, const BatchScan& scan) {
  const Stopwatch clock;
  const fs::path dir = ScanDir(context, scan);
  BatchRecord record = NewRecord(context, scan);
  try {
    record.input_hash = Fnv1a64Hex(ReadFileBytes(scan.input));
    Mesh scan_mesh = ReadMesh(scan.input);
    ApplyScanUvFlags(&scan_mesh);
    std::unique_ptr<ScanAppearance> appearance;
    if (FLAGS_texture) {
      appearance = std::make_unique<ScanAppearance>(scan_mesh, scan.input, context.texture_options);
    }
    std::printf("facefit batch: %s: template %s (%d vertices), scan %s (%d vertices)\n",
                scan.id.c_str(), context.template_path.c_str(),
                context.template_mesh->num_vertices(), scan.input.c_str(),
                scan_mesh.num_vertices());
    const ScanFit result = AlignAndFitScan(*context.template_mesh, scan_mesh, context.options);
    const FitResult& fit = result.run.fit;
    WriteMesh((dir / "fitted.obj").string(), fit.fitted);
    record.fit_seconds = clock.Seconds();
    nlohmann::json metrics = ScanFitMetrics(result, context.options, context.template_path,
                                            scan.input, *context.template_mesh, scan_mesh);
    if (appearance != nullptr) {
      const std::string texture_dir = (dir / "texture").string();
      MakeDirectories(texture_dir);
      const TextureRun texture = TextureOfFit(texture_dir, fit, *appearance, scan_mesh,
                                              context.options.fit, context.texture_options);
      metrics["texture"] = TextureRunToJson(texture, texture_dir);
    }
    WriteFileAtomically((dir / "metrics.json").string(), metrics.dump(2) + "\n");
    WriteThumbnail((dir / "thumbnail.png").string(), scan_mesh, fit.fitted,
                   result.align.scan_from_template);
    record.status = result.verdict.at("status").get<std::string>();
    record.reasons = result.verdict.at("reasons").get<std::vector<std::string>>();
    record.rms = fit.rms;
    record.accepted_fraction = fit.accepted_fraction;
    record.scale = result.align.scan_from_template.scale;
  } catch (const InputError& error) {
    record.status = "failed";
    record.error = error.what();
    std::fprintf(stderr, "facefit batch: %s: error: %s\n", scan.id.c_str(), error.what());
  } catch (const std::exception& error) {
    record.status = "failed";
    record.error = std::string("internal error: ") + error.what();
    record.crashed = true;  // Not the input's fault: a rerun tries again.
    std::fprintf(stderr, "facefit batch: %s: %s\n", scan.id.c_str(), record.error.c_str());
  }
  record.seconds = clock.Seconds();
  record.peak_memory_mb = PeakMemoryMb();
  return record;
}

std::string LogTemporary(const std::string& dir) { return dir + "/log.txt.tmp-worker"; }

// Forks the worker of `scan` into a fresh D/<id>/. The worker writes its outputs, its log, and
// its done-record last; it dies with the batch (PR_SET_PDEATHSIG), so a killed batch leaves no
// worker writing behind a rerun.
pid_t StartWorker(const BatchContext& context, const BatchScan& scan) {
  const std::string dir = ScanDir(context, scan);
  std::error_code error;
  fs::remove_all(dir, error);  // Outputs of other flags or inputs, or of an interrupted run.
  MakeDirectories(dir);
  std::fflush(stdout);
  std::fflush(stderr);
  const pid_t parent = getpid();
  const pid_t pid = fork();
  if (pid < 0) throw std::runtime_error(std::string("fork: ") + std::strerror(errno));
  if (pid > 0) return pid;
  prctl(PR_SET_PDEATHSIG, SIGKILL);
  if (getppid() != parent) _exit(1);  // The batch died before prctl took effect.
  const int log = open(LogTemporary(dir).c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  if (log >= 0) {
    dup2(log, STDOUT_FILENO);
    dup2(log, STDERR_FILENO);
    close(log);
  }
  SetMaxThreads(context.threads_per_job);
  const BatchRecord record = FitScan(context, scan);
  std::fflush(stdout);
  std::fflush(stderr);
  std::rename(LogTemporary(dir).c_str(), (dir + "/log.txt").c_str());
  try {
    WriteFileAtomically(dir + "/done.json", BatchRecordToJson(record).dump(2) + "\n");
  } catch (const std::exception&) {
    _exit(1);
  }
  _exit(0);  // No static destructors or atexit handlers of the parent's state.
}

// The record of a worker that ended without writing one (killed, out of memory, crashed).
BatchRecord RecordOfDeadWorker(const BatchContext& context, const BatchScan& scan, int status,
                               const rusage& usage) {
  BatchRecord record = NewRecord(context, scan);
  record.status = "failed";
  record.crashed = true;
  record.error =
      WIFSIGNALED(status)
          ? std::string("the worker was killed by signal ") + std::to_string(WTERMSIG(status)) +
                " (" + strsignal(WTERMSIG(status)) + ")"
          : "the worker exited with code " + std::to_string(WEXITSTATUS(status)) + " and no record";
  record.peak_memory_mb = usage.ru_maxrss / 1024.0;
  const std::string dir = ScanDir(context, scan);
  std::rename(LogTemporary(dir).c_str(), (dir + "/log.txt").c_str());
  RemoveStrayTemporaries(dir);
  WriteFileAtomically(dir + "/done.json", BatchRecordToJson(record).dump(2) + "\n");
  return record;
}

// True when D/<id> holds complete outputs of this input, template and flags.
bool IsDone(const BatchContext& context, const BatchScan& scan, const BatchRecord& record) {
  if (record.crashed || record.id != scan.id || record.template_hash != context.template_hash ||
      record.flags_hash != context.flags_hash ||
      (FLAGS_retry_failed && record.status == "failed")) {
    return false;
  }
  const fs::path dir = ScanDir(context, scan);
  if (record.status != "failed") {
    for (const char* name : {"fitted.obj", "metrics.json", "thumbnail.png"}) {
      if (!fs::is_regular_file(dir / name)) return false;
    }
  }
  try {
    return Fnv1a64Hex(ReadFileBytes(scan.input)) == record.input_hash;
  } catch (const InputError&) {
    return false;  // Unreadable now: fit again, to record why.
  }
}

int ExitCode(const std::vector<BatchRecord>& records) {
  const bool all_ok = std::all_of(records.begin(), records.end(),
                                  [](const BatchRecord& r) { return r.status == "ok"; });
  return all_ok ? 0 : 3;
}

void PrintCounts(const char* what, const std::vector<BatchRecord>& records) {
  int ok = 0, suspect = 0, failed = 0;
  for (const BatchRecord& r : records) {
    (r.status == "ok" ? ok : r.status == "suspect" ? suspect : failed)++;
  }
  std::printf("%s: %zu scan%s, %d ok, %d suspect, %d failed\n", what, records.size(),
              records.size() == 1 ? "" : "s", ok, suspect, failed);
}

int RunMerge() {
  const std::vector<BatchRecord> records = ReadAllBatchRecords(FLAGS_out_dir);
  if (records.empty()) {
    ThrowExpected("--out_dir", "a batch output folder with done-records (D/<id>/done.json)",
                  "'" + FLAGS_out_dir + "' without any");
  }
  WriteBatchSummary(FLAGS_out_dir, records);
  PrintCounts("facefit batch --merge", records);
  std::printf("wrote %s/summary.csv, %s/index.html\n", FLAGS_out_dir.c_str(),
              FLAGS_out_dir.c_str());
  return ExitCode(records);
}

std::map<std::string, std::string> Environment() {
  std::map<std::string, std::string> env;
  for (char** entry = environ; *entry != nullptr; ++entry) {
    const std::string text = *entry;
    const size_t equals = text.find('=');
    if (equals != std::string::npos) env[text.substr(0, equals)] = text.substr(equals + 1);
  }
  return env;
}

// Refuses an input (a scan or the template) inside a folder D/<id> of this run, whose contents a
// redone scan replaces.
void CheckInputsOutsideOutputs(const BatchContext& context, const std::vector<BatchScan>& scans) {
  std::set<std::string> ids;
  for (const BatchScan& scan : scans) ids.insert(scan.id);
  const fs::path out = fs::weakly_canonical(context.out_dir);
  std::vector<std::string> inputs = {context.template_path};
  for (const BatchScan& scan : scans) inputs.push_back(scan.input);
  for (const std::string& path : inputs) {
    const fs::path input = fs::weakly_canonical(path);
    const auto [end, inside] = std::mismatch(out.begin(), out.end(), input.begin(), input.end());
    if (end != out.end() || inside == input.end()) continue;  // Not below D.
    if (ids.count(inside->string()) > 0) {
      ThrowExpected(path,
                    "an input outside the output folder " + (out / *inside).string() +
                        " (its contents are replaced)",
                    "an input inside it");
    }
  }
}

int RunBatch(const std::vector<std::string>& positional) {
  if (!positional.empty()) ThrowExpected("facefit batch", "flags only", "'" + positional[0] + "'");
  if (FLAGS_out_dir.empty()) ThrowExpected("--out_dir", "an output folder", "nothing");
  if (FLAGS_merge) return RunMerge();
  if (FLAGS_template.empty()) ThrowExpected("--template", "a template mesh path", "nothing");
  if (FLAGS_inputs.empty() == FLAGS_manifest.empty()) {
    ThrowExpected("--inputs / --manifest", "exactly one of them",
                  FLAGS_inputs.empty() ? "neither" : "both");
  }
  if (FLAGS_jobs < 0) ThrowExpected("--jobs", ">= 0", std::to_string(FLAGS_jobs));

  BatchContext context;
  context.out_dir = FLAGS_out_dir;
  context.template_path = FLAGS_template;
  context.options.fit = ShellFitOptionsFromFlags();
  context.options.sicp = SicpOptionsFromFlags();
  context.options.refine = PoseRefineOptionsFromFlags();
  context.options.stretched_rest = StretchedRestFromFlags();
  context.texture_options = TextureOptionsFromFlags();
  context.flags = OutputFlags();
  context.flags_hash = FlagsHash(context.flags);

  int ignored = 0;
  const std::vector<BatchScan> all = FLAGS_inputs.empty() ? ScansFromManifest(FLAGS_manifest)
                                                          : ScansFromGlob(FLAGS_inputs, &ignored);
  if (all.empty()) {
    ThrowExpected(FLAGS_inputs.empty() ? FLAGS_manifest : "--inputs='" + FLAGS_inputs + "'",
                  "at least one scan",
                  "none" + (ignored > 0 ? " (" + std::to_string(ignored) +
                                              " matches without a mesh extension)"
                                        : std::string()));
  }
  const std::map<std::string, std::string> env = Environment();
  std::optional<Shard> shard;
  if (!FLAGS_shard.empty()) {
    shard = ParseShard(FLAGS_shard, "--shard");
  } else {
    shard = SlurmArrayShard(env);
  }
  const std::vector<BatchScan> scans = shard ? ShardOf(all, *shard) : all;
  CheckInputsOutsideOutputs(context, scans);
  int cpus = AvailableCpus();
  long long slurm_cpus = 0;  // A Slurm task may run on more CPUs than it was given.
  if (env.count("SLURM_CPUS_PER_TASK") && ParseInt(env.at("SLURM_CPUS_PER_TASK"), &slurm_cpus) &&
      slurm_cpus > 0) {
    cpus = std::min<int>(cpus, slurm_cpus);
  }

  const Mesh template_mesh = ReadMesh(FLAGS_template);
  context.template_mesh = &template_mesh;
  context.template_hash = Fnv1a64Hex(ReadFileBytes(FLAGS_template));
  MakeDirectories(FLAGS_out_dir);
  RemoveStrayTemporaries(FLAGS_out_dir);

  std::vector<BatchRecord> records;
  std::vector<BatchScan> queue;
  for (const BatchScan& scan : scans) {
    const std::optional<BatchRecord> record = ReadBatchRecord(ScanDir(context, scan));
    if (record && IsDone(context, scan, *record)) {
      RemoveStrayTemporaries(ScanDir(context, scan));
      records.push_back(*record);
    } else {
      queue.push_back(scan);
    }
  }
  // No more jobs than scans to fit, so a short queue gets more threads per scan.
  const int jobs = std::clamp(FLAGS_jobs > 0 ? FLAGS_jobs : cpus, 1,
                              std::max<int>(1, static_cast<int>(queue.size())));
  context.threads_per_job = std::max(1, cpus / jobs);
  std::printf("facefit batch: %zu scan%s", all.size(), all.size() == 1 ? "" : "s");
  if (shard) std::printf(", shard %d/%d: %zu of them", shard->index, shard->count, scans.size());
  std::printf("; %zu done already, %zu to fit, %d at a time (%d thread%s each)\n", records.size(),
              queue.size(), jobs, context.threads_per_job, context.threads_per_job > 1 ? "s" : "");

  const Stopwatch clock;
  std::map<pid_t, size_t> running;
  size_t started = 0, finished = 0;
  while (finished < queue.size()) {
    while (running.size() < static_cast<size_t>(jobs) && started < queue.size()) {
      running[StartWorker(context, queue[started])] = started;
      ++started;
    }
    int status = 0;
    rusage usage{};
    const pid_t pid = wait4(-1, &status, 0, &usage);
    if (pid < 0) {
      if (errno == EINTR) continue;
      throw std::runtime_error(std::string("wait4: ") + std::strerror(errno));
    }
    const auto it = running.find(pid);
    if (it == running.end()) continue;
    const BatchScan& scan = queue[it->second];
    running.erase(it);
    std::optional<BatchRecord> record = ReadBatchRecord(ScanDir(context, scan));
    if (!record || !WIFEXITED(status) || WEXITSTATUS(status) != 0) {
      record = RecordOfDeadWorker(context, scan, status, usage);
    }
    records.push_back(*record);
    ++finished;
    const double elapsed = clock.Seconds();
    const std::string why = record->status == "failed" ? ": " + record->error
                            : record->reasons.empty()  ? ""
                                                       : ": " + record->reasons.front();
    std::printf("[%zu/%zu] %s %s%s (%.1f s); %.2f scans/min, ETA %s\n", finished, queue.size(),
                scan.id.c_str(), record->status.c_str(), why.c_str(), record->seconds,
                60.0 * finished / elapsed,
                FormatClock(elapsed / finished * (queue.size() - finished)).c_str());
    std::fflush(stdout);
  }

  PrintCounts("facefit batch", records);
  if (shard && shard->count > 1) {
    std::printf("shard %d/%d done; once every shard is: facefit batch --merge --out_dir=%s\n",
                shard->index, shard->count, FLAGS_out_dir.c_str());
  } else {
    WriteBatchSummary(FLAGS_out_dir, records);
    std::printf("wrote %s/summary.csv, %s/index.html\n", FLAGS_out_dir.c_str(),
                FLAGS_out_dir.c_str());
  }
  return ExitCode(records);
}

}  // namespace

FACEFIT_REGISTER_COMMAND(
    "batch", "Fit every scan of a data set, resumable, --jobs at a time or sharded (Slurm arrays)",
    "--template=T.obj (--inputs='DIR/*.ply' | --manifest=M.csv) --out_dir=D [--jobs=J] "
    "[--shard=K/N] [--texture] [--retry_failed] [--flagfile=configs/NAME.flags] | --merge "
    "--out_dir=D. Exit codes: 0 every scan ok, 3 some failed or suspect (summary.csv says "
    "which), 2 bad flags or no scans, 1 internal failure",
    {"cmd_batch.cc", "flags_fit.cc", "flags_sicp.cc", "flags_loss.cc", "atlas_size",
     "atlas_sample_spacing", "scan_uv_v_down", "template", "out_dir"},
    RunBatch);

}  // namespace facefit::app
