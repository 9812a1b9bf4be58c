#!/usr/bin/env bash
# Builds the libFuzzer targets with clang (-DFACEFIT_FUZZ=ON), writes their seed corpora, and runs
# each target in turn, one at a time, printing executions, seconds and executions per second.
#
# Usage: tests/fuzz/run_fuzzers.sh BUILD_DIR runs N      (each target for N executions)
#        tests/fuzz/run_fuzzers.sh BUILD_DIR seconds S   (each target for S seconds)
# Env:   JOBS (build parallelism, default 2), FUZZERS (space-separated subset of the targets),
#        FUZZ_TIMEOUT (seconds one input may take before it counts as a hang, default 60: generous
#        because a niced fuzzer on a busy machine can stall for seconds without any fault),
#        FUZZ_MAX_SECONDS (runs mode: also stop each target after this many seconds; a target
#        stopped short of N executions is reported as "short of N", with the count it reached).
# Corpora grow in BUILD_DIR/fuzz/corpus/<target>; crashing inputs land in
# BUILD_DIR/fuzz/artifacts/<target>/ (copy them to tests/fuzz/regressions/<target>/ once fixed).
# Exits 1 when any target crashed, leaked, timed out or ran out of memory.
set -euo pipefail
cd "$(dirname "$0")/../.."

if [[ $# -ne 3 || ( "$2" != runs && "$2" != seconds ) ]]; then
  echo "usage: $0 BUILD_DIR runs N | BUILD_DIR seconds S" >&2
  exit 2
fi
build_dir=$1
mode=$2
amount=$3
jobs=${JOBS:-2}
all_fuzzers="ply obj frgc_abs frgc_abs_gz vrml bnd landmark_csv index_list image transform_json"
fuzzers=${FUZZERS:-$all_fuzzers}
timeout=${FUZZ_TIMEOUT:-60}
max_seconds=${FUZZ_MAX_SECONDS:-}

# Optimised but with assertions on (Eigen's bounds checks and CHECKs stay active).
cmake -S . -B "$build_dir" -DCMAKE_BUILD_TYPE=Debug -DCMAKE_CXX_FLAGS_DEBUG="-g -O1" \
  -DCMAKE_CXX_COMPILER=clang++ -DFACEFIT_FUZZ=ON > /dev/null
cmake --build "$build_dir" --target fuzzers -j "$jobs"

work=$build_dir/fuzz
rm -rf "$work/seeds"
"$build_dir/tests/fuzz/make_fuzz_seeds" "$work/seeds" > /dev/null

if [[ $mode == runs ]]; then limit=(-runs="$amount"); else limit=(-max_total_time="$amount"); fi
[[ $mode == runs && -n $max_seconds ]] && limit+=(-max_total_time="$max_seconds")
failed=()
printf '%-16s %12s %10s %10s  %s\n' target executions seconds exec/s result
for name in $fuzzers; do
  corpus=$work/corpus/$name
  artifacts=$work/artifacts/$name
  mkdir -p "$corpus" "$artifacts"
  regressions=tests/fuzz/regressions/$name
  extra=()
  [[ -d $regressions ]] && extra+=("$regressions")
  log=$work/$name.log
  start=$(date +%s.%N)
  status=0
  # New inputs go to the first corpus folder; the seeds and regressions are read only.
  "$build_dir/tests/fuzz/${name}_fuzzer" "$corpus" "$work/seeds/$name" "${extra[@]}" \
    "${limit[@]}" -timeout="$timeout" -rss_limit_mb=2048 -max_len=8192 -print_final_stats=1 \
    -artifact_prefix="$artifacts/" > "$log" 2>&1 || status=$?
  end=$(date +%s.%N)
  executions=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -n 1)
  executions=${executions:-0}
  seconds=$(awk -v a="$start" -v b="$end" 'BEGIN { printf "%.1f", b - a }')
  rate=$(awk -v n="$executions" -v s="$seconds" 'BEGIN { printf "%d", n / (s + 0.001) }')
  result=ok
  if [[ $mode == runs && $executions -lt $amount ]]; then result="ok, short of $amount (time cap)"; fi
  if [[ $status -ne 0 ]]; then
    result="FAILED (exit $status; see $log and $artifacts/)"
    failed+=("$name")
  fi
  printf '%-16s %12s %10s %10s  %s\n' "$name" "$executions" "$seconds" "$rate" "$result"
done
if [[ ${#failed[@]} -gt 0 ]]; then
  echo "fuzz: failures in ${failed[*]}" >&2
  exit 1
fi
