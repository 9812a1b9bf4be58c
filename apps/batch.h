#pragma once
// `facefit batch`: the scan list and its shards, the done-record of each scan, and the data set's
// summary (D/summary.csv, D/index.html). The worker processes are cmd_batch.cc's.

#include <cstdint>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

namespace facefit::app {

struct BatchScan {
  std::string id;     // Folder under --out_dir: [A-Za-z0-9._-], not starting with '.'.
  std::string input;  // The mesh file.
};

// The paths matching `pattern` (shell wildcards * ? [...] in any folder), folders left out, in
// natural order (util/natural_order.h); none when nothing matches.
std::vector<std::string> GlobFiles(const std::string& pattern);

// Every file matching `pattern` (shell wildcards * ? [...] in any folder of the path) that has a
// mesh extension facefit reads, in natural order of ids; *ignored counts the other matches. An id
// is the match's path relative to the pattern's root (the folders before the first wildcard),
// without its mesh extension, each folder and the name made safe (other characters become '_') and
// joined by '-'. Throws InputError when two matches get the same id.
std::vector<BatchScan> ScansFromGlob(const std::string& pattern, int* ignored);

// A CSV manifest: a header naming the columns `id` and `input` (others are ignored), then one scan
// per line; an input path is relative to the manifest's folder unless absolute. Throws InputError
// naming file and line for a missing column, an unsafe or repeated id, or an empty input.
std::vector<BatchScan> ScansFromManifest(const std::string& path);

// Every count-th scan of the sorted list, starting at index.
struct Shard {
  int index = 0;
  int count = 1;
};
// "K/N" with 0 <= K < N; throws InputError naming `flag` otherwise.
Shard ParseShard(const std::string& text, const std::string& flag);
// The shard of this task inside a Slurm array job (SLURM_ARRAY_TASK_ID, _MIN, _MAX, _STEP,
// _COUNT in `env`), none outside one. Throws InputError when the variables contradict.
std::optional<Shard> SlurmArrayShard(const std::map<std::string, std::string>& env);
std::vector<BatchScan> ShardOf(const std::vector<BatchScan>& scans, const Shard& shard);

// D/<id>/done.json: written last, after every output of the scan, so its presence means the
// scan's outputs are complete; its hashes say which input, template and flags made them.
struct BatchRecord {
  std::string id;
  std::string input;
  std::string status;                // "ok", "suspect" or "failed".
  std::vector<std::string> reasons;  // The verdict's reasons (suspect).
  std::string error;                 // Why it failed (failed).
  // The worker died (signal, or ended without a record): a rerun redoes it whatever the hashes.
  bool crashed = false;
  std::string input_hash;     // Fnv1a64Hex of the input's bytes (empty when unreadable).
  std::string template_hash;  // Of the template's bytes.
  std::string flags_hash;     // Of `flags`.
  std::map<std::string, std::string> flags;  // Every flag that shapes the outputs, name -> value.
  double rms = 0.0;                          // Fit RMS over accepted pairs, scan units.
  double accepted_fraction = 0.0;            // Fit's accepted pairs / template vertices.
  double scale = 0.0;                        // Scale of the pose the fit started from.
  double seconds = 0.0;         // The worker's wall time for this scan, all outputs included.
  double fit_seconds = 0.0;     // Of which reading, aligning, fitting and writing the mesh.
  double peak_memory_mb = 0.0;  // The worker's peak resident memory.
};
nlohmann::json BatchRecordToJson(const BatchRecord& record);
// The record in `dir`, none when it is absent or unreadable (a scan to redo).
std::optional<BatchRecord> ReadBatchRecord(const std::string& dir);

// Deletes the temporary files an interrupted atomic write left in `dir` (files "*.tmp-*").
void RemoveStrayTemporaries(const std::string& dir);

// Writes D/summary.csv (one row per record: id, input, status, reasons or error, rms,
// accepted_fraction, scale, seconds, peak_mb) and D/index.html (a thumbnail per scan, failed and
// suspect first) atomically.
void WriteBatchSummary(const std::string& out_dir, std::vector<BatchRecord> records);

// Every record under `out_dir` (its folders holding a done.json), sorted by id.
std::vector<BatchRecord> ReadAllBatchRecords(const std::string& out_dir);

}  // namespace facefit::app
