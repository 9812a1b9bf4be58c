#!/usr/bin/env bash
# The benchmark suite (`make bench`): a fixed set of cases, run once, written to a generated
# Markdown report (date, machine, every command, the tables) and echoed to stdout.
#
#   1. stages     align + fit of the default case (8k-vertex synthetic template, 67k-point scan):
#                 time per stage, setup / pairs / solve, peak memory; accuracy against ground
#                 truth from `facefit bench-fit --bench_fit_sets=synth`.
#   2. compare    `facefit compare` on a 2k-vertex case: every solver variant side by side.
#   3. scan size  10k .. 1M scan points (the virtual scanner's resolution), 8k template.
#   4. template   1k .. 40k template vertices (`synth-template --resolution`), 67k-point scans.
#                 3 and 4 use 2 stages x 2 iterations (time per iteration is what grows),
#                 split the fit into pairs, numeric factorisation, triangular solves and the
#                 rest, and fit power laws t = a n^b to each (least squares on log t, log n).
#   5. real data  `facefit bench-fit` on ../shared/data (MeshMonk, ICT-FaceKit, demoFace), and
#                 on 8 whole heads of other people (ict-head) from the exact and SICP's pose,
#                 with the pose penalty; `facefit bench-align` on 32 whole heads and 32 face-only
#                 captures (success, pose penalty, verdict flags, the true face alone's floor); `facefit bench-transfer` (expression transfer: exactness,
#                 speed, 8 heads); `facefit bench-texture` (colour error and atlas PSNR on
#                 synthetic faces; time on a 100k-point scan and the Lee Perry-Smith atlas when
#                 the data is there); skipped with a message when the folder is absent.
#   6. robust     every robust loss at several scales on scans with outliers (hair without
#                 dropout, a background wall close behind the head, extra noise, range-scanner
#                 spikes), mean vertex error against ground truth; configs/robust.flags holds the
#                 choice.
#   7. batch      `facefit bench-batch`: `facefit batch` against a loop of `facefit fit` on six
#                 100k-point scans, 1 and 2 at a time; throughput, overhead, memory per job.
#   8. tracking   `facefit bench-track`: a 50-frame synthetic sequence (jaw 0 -> 1 -> 0, smiling)
#                 tracked with configs/tracking.flags against a fit of every frame from scratch;
#                 with ../shared, 50 frames of a whole head (ict-head) on the ICT template (83k
#                 points a frame; and at 30k with configs/tracking-fast.flags) and the real
#                 4-frame capture of spacetime-faces (correspondence error).
# 13-15 minutes on the 2-core reference machine (shared with other jobs). Needs python3 (standard
# library only) for the tables and the power-law fits.
#
# Usage: scripts/bench.sh BUILD_DIR [REPORT.md]   (run from the checkout; default
#        docs/benchmarks.md)
#        BENCH_SECTIONS=robust scripts/bench.sh ...   runs only section 6 (~6 min) and replaces
#        that section and its commands in an existing REPORT.md, for retuning configs/robust.flags
#        without the whole suite.
set -euo pipefail
build=${1:-build}
report=${2:-docs/benchmarks.md}
facefit="$build/facefit"
[[ -x "$facefit" ]] || { echo "bench: $facefit not built" >&2; exit 1; }
command -v python3 > /dev/null || { echo "bench: needs python3 for the tables" >&2; exit 1; }
data_dir=../shared/data
sections=${BENCH_SECTIONS:-all}
[[ $sections == all || $sections == robust ]] || {
  echo "bench: BENCH_SECTIONS must be all or robust, not '$sections'" >&2
  exit 1
}
[[ $sections == all || -f $report ]] || {
  echo "bench: BENCH_SECTIONS=robust updates an existing $report; it is missing" >&2
  exit 1
}

work=$(mktemp -d "${TMPDIR:-/tmp}/facefit_bench.XXXXXX")
# Kept when a step fails, for a look at the outputs.
trap 'if [[ $? -eq 0 ]]; then rm -rf "$work"; else echo "bench: outputs kept in $work" >&2; fi' EXIT
log="$work/commands.txt"
: > "$log"

# Runs a facefit command, recording it (work paths shown as <tmp>) and keeping its output.
# Usage: run NAME facefit-arguments...   (output in $work/NAME.out)
run() {
  local name=$1
  shift
  echo "facefit $*" | sed "s|$work|<tmp>|g" >> "$log"
  echo "[bench] facefit $*" | sed "s|$work|<tmp>|g" >&2
  "$facefit" "$@" > "$work/$name.out" 2>&1 || {
    cat "$work/$name.out" >&2
    echo "bench: facefit $1 failed (above)" >&2
    exit 1
  }
}
start_seconds=$SECONDS

# The 2k-vertex template and case of section 2, also the clean case of section 6.
run template_2k synth-template --resolution=2000 --out_mesh="$work/t2000.obj"
run scan_2k synth-scan --seed=1 --resolution=2000 --out_dir="$work/case_2k"

if [[ $sections == all ]]; then
# --- 1. stages: the default case --------------------------------------------------------------
run template_8k synth-template --resolution=8000 --out_mesh="$work/t8000.obj"
run scan_8k synth-scan --seed=1 --resolution=8000 --out_dir="$work/case_8k"
run fit_8k fit --template="$work/t8000.obj" --scan="$work/case_8k/scan.ply" \
  --out_mesh="$work/fit_8k.ply" --out_metrics="$work/fit_8k.json"
run accuracy bench-fit --bench_fit_sets=synth --bench_fit_cases=3 --bench_fit_poses=exact,sicp \
  --bench_fit_solvers=closed_form --bench_fit_energies=paper,variational
run closest bench-closest

# --- 2. compare: every variant on one case ----------------------------------------------------
run compare compare --template="$work/t2000.obj" --scan="$work/case_2k/scan.ply" \
  --ground_truth="$work/case_2k/ground_truth.ply" --out_csv="$work/compare.csv"

# --- 3. scan size: the scanner's pixel grid at a fixed field of view (0.7 mm at 640 x 480) ----
# rows x cols scale by sqrt(points / 67k); the pixel footprint by its inverse.
for points in 10000 30000 100000 300000 1000000; do
  read -r rows cols pixel < <(python3 -c "
import math; f = math.sqrt($points / 66800.0)
print(round(480 * f), round(640 * f), 0.7 / f)")
  run "scan_size_$points" synth-scan --seed=1 --resolution=8000 --scanner_rows="$rows" \
    --scanner_cols="$cols" --scanner_pixel_mm="$pixel" --out_dir="$work/scan_$points"
  run "fit_scan_$points" fit --template="$work/t8000.obj" --scan="$work/scan_$points/scan.ply" \
    --stages=2 --iterations_per_stage=2 --out_mesh="$work/fit_scan_$points.ply" \
    --out_metrics="$work/fit_scan_$points.json"
done

# --- 4. template size: from the true pose (the alignment's cost is the scan's, see 3) ----------
for vertices in 1000 3000 10000 40000; do
  run "template_$vertices" synth-template --resolution="$vertices" \
    --out_mesh="$work/t$vertices.obj"
  run "scan_template_$vertices" synth-scan --seed=1 --resolution="$vertices" \
    --out_dir="$work/case_t$vertices"
  run "fit_template_$vertices" fit --template="$work/t$vertices.obj" \
    --scan="$work/case_t$vertices/scan.ply" --transform="$work/case_t$vertices/ground_truth.json" \
    --stages=2 --iterations_per_stage=2 --out_mesh="$work/fit_template_$vertices.ply" \
    --out_metrics="$work/fit_template_$vertices.json"
done

# --- 5. real data ------------------------------------------------------------------------------
if [[ -d "$data_dir/meshmonk" && -d "$data_dir/ict-face" ]]; then
  run real bench-fit --bench_fit_sets=meshmonk,ict,demoface,speed --bench_fit_cases=2 \
    --bench_fit_poses=sicp --bench_fit_solvers=closed_form --bench_fit_energies=paper,variational
  if [[ -d "$data_dir/ict-head" ]]; then
    run heads bench-fit --bench_fit_sets=head --bench_fit_cases=8 --bench_fit_poses=exact,sicp \
      --bench_fit_solvers=closed_form --bench_fit_energies=paper
    run align_heads bench-align --bench_align_sets=head,face_capture --bench_align_per_set=32 \
      --bench_align_configs=default
    run transfer bench-transfer --bench_transfer_heads=8 --bench_transfer_data_dir="$data_dir"
  else
    echo "whole heads: skipped, $data_dir/ict-head is absent" > "$work/heads.out"
    echo "alignment of whole heads: skipped, $data_dir/ict-head is absent" > "$work/align_heads.out"
    echo "expression transfer: skipped, $data_dir/ict-head is absent" > "$work/transfer.out"
  fi
else
  echo "whole heads: skipped with the rest of the real data" > "$work/heads.out"
  echo "alignment of whole heads: skipped with the rest of the real data" > "$work/align_heads.out"
  echo "expression transfer: skipped with the rest of the real data" > "$work/transfer.out"
  echo "real data: skipped, $data_dir (meshmonk/, ict-face/) is absent" > "$work/real.out"
fi

# --- 7. batch runs: facefit batch against a loop of facefit fit, same scans, same processes ----
run batch bench-batch --bench_batch_scans=6 --bench_batch_points=100000 --bench_batch_jobs=1,2 \
  --bench_batch_rounds=2

# --- 8. tracking: a synthetic sequence that opens the jaw, smiling, and closes it again ---------
run track bench-track --bench_track_frames=50 --bench_track_expression=jaw_open:0:1:0,smile_left:0:0.8:0 \
  --flagfile=configs/tracking.flags
# ... and a whole head of another person (ict-head) on the ICT template, tracking only.
if [[ -d "$data_dir/ict-head" && -d "$data_dir/ict-face" ]]; then
  run track_head bench-track --bench_track_head_model="$data_dir/ict-head" \
    --bench_track_template="$data_dir/ict-face/neutral.obj" --bench_track_frames=50 \
    --bench_track_expression=jawOpen:0:1:0,mouthSmile_L:0:0.8:0 --bench_track_from_scratch=false \
    --flagfile=configs/tracking.flags
  # ... the same head at 30k points a frame (issue 17's speed goal) with the fast preset.
  run track_head_fast bench-track --bench_track_head_model="$data_dir/ict-head" \
    --bench_track_template="$data_dir/ict-face/neutral.obj" --bench_track_frames=50 \
    --bench_track_expression=jawOpen:0:1:0,mouthSmile_L:0:0.8:0 --bench_track_from_scratch=false \
    --bench_track_pixel_mm=1.15 --flagfile=configs/tracking-fast.flags
else
  echo "whole-head sequence: skipped, $data_dir/ict-head is absent" > "$work/track_head.out"
  cp "$work/track_head.out" "$work/track_head_fast.out"
fi
# ... and the real capture of spacetime-faces: neutral fitted, the three expressions tracked.
if [[ -d "$data_dir/spacetime-faces" && -d "$data_dir/ict-face" ]]; then
  capture="$data_dir/spacetime-faces"
  run track_capture bench-track --bench_track_template="$data_dir/ict-face/neutral.obj" \
    --bench_track_capture="$capture/neutral.ply,$capture/smile.ply,$capture/disgust.ply,$capture/surprise.ply" \
    --flagfile=configs/tracking.flags
else
  echo "real capture: skipped, $data_dir/spacetime-faces is absent" > "$work/track_capture.out"
fi
fi

# --- texture (section 5; its synthetic part needs no shared data) ------------------------------
if [[ $sections == all ]]; then
  if [[ -d "$data_dir/ict-face" && -d "$data_dir/lee-perry-smith" ]]; then
    run texture bench-texture --bench_texture_data_dir="$data_dir" --bench_texture_out_dir="$work/texture"
  else
    run texture bench-texture --bench_texture_sets=synthetic --bench_texture_out_dir="$work/texture"
  fi
fi

# --- 6. robust losses on scans with outliers ---------------------------------------------------
losses="huber cauchy tukey soft_l1 arctan"
scales="0.005 0.01 0.02 0.04"
variants=fit_reference
for loss in $losses; do
  for scale in $scales; do variants+=",fit_${loss}@${scale}"; done
done
# name seed synth-scan flags: hair everywhere (no dropout), a wall 90-150 mm behind the nose tip
# (just behind the face's outline, where the fit's distance test still sees it), extra noise,
# spikes (1.5 % and 2 % of the measured pixels, 3-60 mm along the ray, clusters of 1-4 pixels:
# the synth-scan defaults).
robust_cases=(
  "hair_wall90 21 --background --background_gap_mm=90 --hair_dropout=0"
  "hair_wall150_noise 22 --background --background_gap_mm=150 --hair_dropout=0 --noise_sigma=0.6"
  "hair_wall120 23 --background --background_gap_mm=120 --hair_dropout=0 --hole_count=8"
  "spikes 24 --spike_fraction=0.015"
  "hair_wall120_spikes 25 --background --background_gap_mm=120 --hair_dropout=0 --spike_fraction=0.02"
)
# The same study on the clean 2k case of section 2: a loss must not cost accuracy there.
run robust_clean compare --template="$work/t2000.obj" --scan="$work/case_2k/scan.ply" \
  --ground_truth="$work/case_2k/ground_truth.ply" --variants="$variants" \
  --out_csv="$work/robust_clean.csv"
for spec in "${robust_cases[@]}"; do
  read -r name seed flags <<< "$spec"
  # shellcheck disable=SC2086  # flags are words by design.
  run "robust_scan_$name" synth-scan --seed="$seed" --resolution=2000 $flags \
    --out_dir="$work/robust_$name"
  run "robust_$name" compare --template="$work/t2000.obj" --scan="$work/robust_$name/scan.ply" \
    --ground_truth="$work/robust_$name/ground_truth.ply" --variants="$variants" \
    --out_csv="$work/robust_$name.csv"
done

# --- the report --------------------------------------------------------------------------------
WORK="$work" LOG="$log" REPORT="$report" BUILD="$build" SECONDS_TOTAL=$((SECONDS - start_seconds)) \
  SECTIONS="$sections" \
  ROBUST_CASES="$(printf '%s\n' "${robust_cases[@]}")" python3 - <<'PY'
import csv, datetime, json, math, os, platform, re, subprocess

work, report = os.environ["WORK"], os.environ["REPORT"]
out = []

def emit(line=""):
    out.append(line)

def table(header, rows):
    emit("| " + " | ".join(header) + " |")
    emit("|" + "|".join("---" for _ in header) + "|")
    for r in rows:
        emit("| " + " | ".join(str(c) for c in r) + " |")
    emit()

def load(name):
    with open(os.path.join(work, name)) as f:
        return json.load(f)

def text(name):
    with open(os.path.join(work, name)) as f:
        return f.read().rstrip()

def iteration_split(m):
    """A fit's time after setup: pairs, numeric factorisation, factor updates, triangular solves
    and the rest (energies, normals, extrapolation), in seconds."""
    split = {"pairs": m["pair_seconds"], "factorisation": m["factorization_seconds"],
             "updates": m["update_seconds"], "triangular solves": m["triangular_solve_seconds"]}
    split["fit"] = m["seconds"] - m["setup_seconds"]
    split["rest"] = split["fit"] - sum(split[k] for k in ("pairs", "factorisation", "updates",
                                                           "triangular solves"))
    return split

def power_law(ns, ts):
    """Least-squares fit of log t = log a + b log n; returns b."""
    xs, ys = [math.log(n) for n in ns], [math.log(max(t, 1e-6)) for t in ts]
    mx, my = sum(xs) / len(xs), sum(ys) / len(ys)
    return sum((x - mx) * (y - my) for x, y in zip(xs, ys)) / sum((x - mx) ** 2 for x in xs)

def cpu_model():
    try:
        for line in open("/proc/cpuinfo"):
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"

def memory_gb():
    try:
        for line in open("/proc/meminfo"):
            if line.startswith("MemTotal"):
                return "%.0f GB" % (int(line.split()[1]) / 1024 / 1024)
    except OSError:
        pass
    return "unknown"

def git_commit():
    try:
        return subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True,
                              text=True, check=True).stdout.strip()
    except Exception:
        return "unknown"

sections_all = os.environ["SECTIONS"] == "all"
if sections_all:
    emit("# facefit benchmarks")
    emit()
    emit("Generated by `make bench` (scripts/bench.sh); do not edit by hand.")
    emit()
    emit("- date: %s" % datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC"))
    emit("- machine: %s, %d cores, %s RAM, %s %s" % (cpu_model(), os.cpu_count(), memory_gb(),
                                                    platform.system(), platform.machine()))
    emit("- commit: %s (build dir `%s`; uncommitted changes are not recorded)" %
         (git_commit(), os.environ["BUILD"]))
    emit("- total time of the suite: %d s wall" % int(os.environ["SECONDS_TOTAL"]))
    emit("- times are wall seconds on a machine shared with other jobs; treat differences under "
         "~20% as noise")
    emit()

    # 1. stages
    m = load("fit_8k.json")
    emit("## 1. Time per stage and memory (default case)")
    emit()
    emit("Synthetic 8k-vertex template on a %d-point scan, default flags (%d stages, %s iterations, "
         "eq. 5, CHOLMOD, %d factorisations, %d of them made during the stage before): alignment "
         "%.3f s (%d SICP iterations), fit %.3f s (setup %.3f, pairs %.3f, solve %.3f), peak "
         "memory %.0f MB." %
         (m["scan_vertices"], len(m["stages"]),
          ", ".join(str(s["iterations"]) for s in m["stages"]), m["factorizations"],
          m["factorizations_ahead"],
          m["alignment"]["seconds"], m["alignment"]["iterations"], m["seconds"],
          m["setup_seconds"], m["pair_seconds"], m["solve_seconds"], m["peak_memory_mb"]))
    emit()
    per = 1e3 / m["iterations"]
    split = iteration_split(m)
    emit("Per fit iteration (%d): %s ms." %
         (m["iterations"], " + ".join("%s %.1f" % (k, per * v) for k, v in split.items() if k != "fit")
          + " = %.1f" % (per * split["fit"])))
    emit()
    table(["stage", "ks", "kb", "iterations", "seconds", "rms (mm)", "accepted %", "energy"],
          [[s["stage"], "%.3g" % s["ks"], "%.3g" % s["kb"], s["iterations"], "%.3f" % s["seconds"],
            "%.4f" % s["rms"], "%.1f" % (100 * s["accepted_fraction"]), "%.4g" % s["energy"]]
           for s in m["stages"]])
    emit("Accuracy against ground truth (3 synthetic faces, errors in mm):")
    emit()
    emit("```")
    emit(text("accuracy.out"))
    emit("```")
    emit()
    emit("Closest points on a 100k-point synthetic scan (`bench-closest`; the fit's pairs are the "
         "'near, moved' row: queries near the scan, each answered again after a small move from "
         "what the last call kept):")
    emit()
    emit("```")
    emit(text("closest.out"))
    emit("```")
    emit()

    # 2. compare
    emit("## 2. Solver variants side by side (`facefit compare`, 2k-vertex case)")
    emit()
    emit("linear_* rows solve the fit's first linear problem (same pairs) and are compared with "
         "CHOLMOD; fit_* rows are whole fits compared with the closed-form fit. max_rel_diff = "
         "max_i |d_i - dref_i| / max_i |dref_i| (d: displacements); errors in mm.")
    emit()
    with open(os.path.join(work, "compare.csv")) as f:
        rows = list(csv.DictReader(f))
    def fmt(value, spec):
        return spec % float(value) if value != "" else ""
    table(["variant", "solver", "linear solver", "energy", "loss", "seconds", "iterations",
           "final energy", "max rel diff", "mean abs diff", "gt mean", "gt p95", "status"],
          [[r["variant"], r["solver"], r["linear_solver"], r["energy"], r["loss"],
            fmt(r["seconds"], "%.3f"), r["iterations"], fmt(r["final_energy"], "%.6g"),
            fmt(r["max_rel_diff_vs_reference"], "%.2g"), fmt(r["mean_abs_diff_vs_reference"], "%.2g"),
            fmt(r["gt_mean_error"], "%.4f"), fmt(r["gt_p95_error"], "%.4f"), r["status"]]
           for r in rows])

    # 3 and 4: scaling
    def scaling(title, prefix, sizes, size_name, parts):
        emit(title)
        emit()
        rows, series = [], {p: [] for p, _ in parts}
        for n in sizes:
            m = load("%s_%d.json" % (prefix, n))
            actual = m["scan_vertices"] if size_name == "scan points" else m["template_vertices"]
            values = {}
            sicp = m["alignment"].get("source") == "sicp"
            values["align"] = m["alignment"]["seconds"] if sicp else float("nan")
            values["setup"] = m["setup_seconds"]
            values.update(iteration_split(m))
            values["fit"] = m["seconds"]
            for p, _ in parts:
                series[p].append((actual, values[p]))
            rows.append([actual] + ["%.3f" % values[p] for p, _ in parts] +
                        ["%.0f" % m["peak_memory_mb"], "%.4f" % m["rms"]])
        table([size_name] + [label for _, label in parts] + ["peak MB", "rms (mm)"], rows)
        emit("Fitted exponents b of t = a n^b (n = %s): %s." %
             (size_name, ", ".join("%s %.2f" % (label, power_law([n for n, _ in series[p]],
                                                                  [t for _, t in series[p]]))
                                   for p, label in parts)))
        emit()

    scaling("## 3. Time against scan size (8k template, SICP + 2 stages x 2 iterations)",
            "fit_scan", [10000, 30000, 100000, 300000, 1000000], "scan points",
            [("align", "align s"), ("setup", "setup s (incl. index)"), ("pairs", "pairs s"),
             ("factorisation", "factorisation s"), ("triangular solves", "triangular solves s"),
             ("rest", "rest s"), ("fit", "fit s")])
    scaling("## 4. Time against template size (67k-point scans, true pose, 2 stages x 2 iterations)",
            "fit_template", [1000, 3000, 10000, 40000], "template vertices",
            [("setup", "setup s"), ("pairs", "pairs s"), ("factorisation", "factorisation s"),
             ("triangular solves", "triangular solves s"), ("rest", "rest s"), ("fit", "fit s")])

    # 5. real data
    emit("## 5. Real data (../shared/data)")
    emit()
    emit("```")
    emit(text("real.out"))
    emit("```")
    emit()
    emit("Whole heads of other people (ict-head), from the exact pose and from SICP's:")
    emit()
    emit("```")
    emit(text("heads.out"))
    emit("```")
    emit()
    emit("The alignment on 32 whole heads and 32 face-only captures in a random frame "
         "(`bench-align`): success against the true similarity, and the pose penalty (what the "
         "pose costs the default fit), with the verdict's flags; the reference rows align the "
         "true face alone (no scalp, holes or noise), the floor of a pose taken from the face's "
         "surface:")
    emit()
    # Its glog warnings (data files without materials) are not part of the tables.
    emit("\n".join(l for l in text("align_heads.out").splitlines()
                   if not re.match(r"[IWEF]\d{8} ", l)))
    emit()
    emit("Expression transfer (`bench-transfer`): exactness, speed, and 8 whole heads fitted from "
         "facefit's own pose, each of the 57 ICT expressions transferred and compared with the "
         "person wearing it:")
    emit()
    # Its own headings sit two levels down, under this section's.
    for line in text("transfer.out").splitlines():
        emit("##" + line if line.startswith("#") else line)
    emit()
    emit("Texture reconstruction (`bench-texture`): colour error and atlas PSNR on synthetic faces, "
         "time against the fit on a 100k-point scan, and the Lee Perry-Smith head's atlas:")
    emit()
    emit("```")
    emit(text("texture.out").replace(work, "<tmp>"))  # Its report's path.
    emit("```")
    emit()

# 6. robust losses
emit("## 6. Robust losses on scans with outliers")
emit()
cases = [line.split()[0] for line in os.environ["ROBUST_CASES"].splitlines() if line.strip()]
emit("2k-vertex template, closed form with IRLS (3 reweighted solves per iteration), "
     "default schedule. Cases (synth-scan flags): " +
     "; ".join("`%s`: %s" % (line.split()[0], " ".join(line.split()[2:]))
               for line in os.environ["ROBUST_CASES"].splitlines() if line.strip()) +
     "; `clean`: the scan of section 2 (hair with dropout, no wall). Scale: a fraction of "
     "the template size (RMS radius, ~67 mm here). Mean / p95 vertex "
     "error against ground truth, mm.")
emit()
def read_errors(case):
    errors = {}
    with open(os.path.join(work, "robust_%s.csv" % case)) as f:
        for r in csv.DictReader(f):
            if r["gt_mean_error"] != "":
                errors[r["variant"]] = (float(r["gt_mean_error"]), float(r["gt_p95_error"]),
                                        float(r["seconds"]))
    return errors
results = {case: read_errors(case) for case in cases}
clean = read_errors("clean")
variants = [v for v in clean if all(v in results[c] for c in cases)]
def mean(values):
    return sum(values) / len(values)
def outlier_mean(v, k=0):
    return mean([results[c][v][k] for c in cases])
# Ranked by the outlier cases; the clean column shows what each choice costs without outliers.
ranked = sorted(variants, key=outlier_mean)
table(["variant"] + ["%s mean / p95" % c for c in cases] +
      ["outlier avg mean", "outlier avg p95", "clean mean / p95", "avg s"],
      [[v] + ["%.3f / %.3f" % results[c][v][:2] for c in cases] +
       ["%.3f" % outlier_mean(v), "%.3f" % outlier_mean(v, 1),
        "%.3f / %.3f" % clean[v][:2], "%.2f" % outlier_mean(v, 2)] for v in ranked])
if ranked:
    best, none = ranked[0], "fit_reference"
    emit("Lowest mean error on the outlier cases: **%s** (%.3f mm against %.3f mm without a "
         "loss; clean case %.3f against %.3f mm)." %
         (best, outlier_mean(best), outlier_mean(none), clean[best][0], clean[none][0]))
    emit()
    spiked = [c for c in cases if "spikes" in c]
    if spiked:
        def spike_mean(v, k=0):
            return mean([results[c][v][k] for c in spiked])
        best = min(variants, key=spike_mean)
        emit("Lowest mean error on the cases with spikes (%s): **%s** (%.3f / %.3f mm mean / "
             "p95 against %.3f / %.3f mm without a loss)." %
             (", ".join(spiked), best, spike_mean(best), spike_mean(best, 1), spike_mean(none),
              spike_mean(none, 1)))
        emit()

if sections_all:
    emit("## 7. Batch runs (`facefit batch`)")
    emit()
    for line in text("batch.out").splitlines():
        emit(line)
    emit()
    emit("## 8. Tracking (`facefit track`)")
    emit()
    # The per-frame progress lines of the tracked run stay in the log; the tables are the report.
    for name in ("track.out", "track_head.out", "track_head_fast.out", "track_capture.out"):
        parts = text(name).split("facefit bench-track:", 1)
        emit("facefit bench-track:" + parts[1] if len(parts) == 2 else parts[0])
        emit()

commands = text("commands.txt").splitlines()
if sections_all:
    emit("## Commands")
    emit()
    emit("```")
    emit("\n".join(commands))
    emit("```")
else:
    # Section 6 alone: it replaces section 6 of the existing report, and its commands replace
    # the old report's section 6 commands (those naming a robust_ output); the rest is kept.
    with open(report) as f:
        old = f.read().split("\n")
    begin = next(i for i, l in enumerate(old) if l.startswith("## 6. "))
    after = next(i for i in range(begin + 1, len(old)) if old[i].startswith("## "))
    end = next(i for i, l in enumerate(old) if l == "## Commands")
    fence = [i for i, l in enumerate(old) if l == "```" and i > end]
    kept = [l for l in old[fence[0] + 1:fence[1]] if "robust_" not in l]
    merged = kept + [l for l in commands if l not in kept]
    note = ("- section 6 regenerated alone (`BENCH_SECTIONS=robust`) on %s in %d s wall" %
            (datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC"),
             int(os.environ["SECONDS_TOTAL"])))
    header = [l for l in old[:begin] if not l.startswith("- section 6 regenerated alone")]
    last_item = max(i for i, l in enumerate(header) if l.startswith("- "))
    header.insert(last_item + 1, note)
    out = (header + out + old[after:end] + ["## Commands", "", "```"] + merged + ["```"] +
           old[fence[1] + 1:])
    while out and out[-1] == "":
        out.pop()

with open(report + ".tmp", "w") as f:
    f.write("\n".join(out) + "\n")
os.replace(report + ".tmp", report)
print("\n".join(out))
PY
echo "bench: wrote $report ($((SECONDS - start_seconds)) s)" >&2
