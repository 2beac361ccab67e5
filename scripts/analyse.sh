#!/usr/bin/env bash
# Error analysis of the DiLiGenT development objects (docs/inputs.md, "Error analysis"):
#   scripts/analyse.sh [MODEL] [--lstsq-only] [--subset-objects A,B] [--k-test K] [--out DIR]
# MODEL defaults to models/clps-default.safetensors. For each object of $CLPS_DILIGENT_DIR
# (default ../shared/data/diligent: ballPNG, catPNG, catPNG-crop, pot1PNG-crop), with clps-eval
# --analysis, one object per run:
#   - least squares with all lights, --light-subset even:10 and first:40;
#   - the model at K_test = K (default 1) with all lights on every object, then with even:10 and
#     first:40 on ballPNG, catPNG-crop, catPNG, pot1PNG-crop in that order (--subset-objects:
#     only these), unless --lstsq-only.
# Raw outputs (eval.json, eval.csv, <object>/analysis.json and analysis.md: a few kB each) go to
# docs/analysis-raw/<object>/<method>-<subset>/ (unet4d-k<K>-<subset> for K > 1), with
# machine.txt (CPU, cores, date); the summary to docs/analysis.md, every table with the times to
# docs/measurements/<date>-<machine>-analysis.md. With --out DIR (a candidate model, not the
# shipped one) they go to DIR/analysis-raw/, DIR/analysis.md and DIR/measurements/ instead.
# At K_test 12 the all-lights runs of the model are scripts/results.sh's (its K_test 12 runs carry
# --analysis): taken from docs/results-raw/ when it holds them for the same model file and the
# default decoding, else run here.
# Resumable: a run is skipped when its eval.json exists for the same model file
# (docs/analysis-raw/model.sha256); another model starts afresh. About 30 min of unet4d on the
# 2-core AMD EPYC (K_test 1: ~50 s for the ball to ~180 s for pot1 per run).
set -euo pipefail
cd "$(dirname "$0")/.."
model="models/clps-default.safetensors"
lstsq_only=0
k_test=1
out_dir=docs
subset_objects="ballPNG catPNG-crop catPNG pot1PNG-crop"
while [ $# -gt 0 ]; do
  case "$1" in
    --lstsq-only) lstsq_only=1 ;;
    --subset-objects) subset_objects="${2:?analyse: --subset-objects needs a list}"; subset_objects="${subset_objects//,/ }"; shift ;;
    --k-test) k_test="${2:?analyse: --k-test needs a count}"; shift ;;
    --out) out_dir="${2:?analyse: --out needs a folder}"; shift ;;
    *) model="$1" ;;
  esac
  shift
done
build="${CLPS_BUILD_DIR:-build}"
diligent="${CLPS_DILIGENT_DIR:-../shared/data/diligent}"
[[ "$k_test" =~ ^[1-9][0-9]*$ ]] || { echo "analyse: --k-test must be a positive integer, not '$k_test'" >&2; exit 2; }
raw="$out_dir/analysis-raw"
tag=unet4d  # the model's run folders: unet4d-<subset>, unet4d-k<K>-<subset> for K > 1
[ "$k_test" = 1 ] || tag="unet4d-k$k_test"
roots=out/analysis-roots  # one root of one symlink per object: machine-specific, not committed
[ -f "$model" ] || { echo "analyse: no model file $model" >&2; exit 2; }
[ -d "$diligent" ] || { echo "analyse: no DiLiGenT folder $diligent (set CLPS_DILIGENT_DIR)" >&2; exit 2; }
mkdir -p "$out_dir/measurements"
. scripts/raw-outputs.sh
raw_outputs_for "$raw" "$(sha256sum "$model" | cut -d' ' -f1)"
objects=()
for d in "$diligent"/*/; do
  [ -f "$d/filenames.txt" ] && objects+=("$(basename "$d")")
done
run() {  # run OBJECT TAG SUBSET [clps-eval options]; TAG: the method, "-k<K>" added for K_test > 1
  local obj="$1" tag="$2" subset="$3"
  local method="${tag%%-k*}"
  shift 3
  local out="$raw/$obj/$tag-${subset//:/}"
  if [ -f "$out/eval.json" ]; then
    echo "analyse: $obj $tag $subset done, kept"
    return
  fi
  # scripts/results.sh's K_test 12 run of the same model file and decoding is this run (with
  # --analysis): taken, not repeated.
  local results_run="docs/results-raw/diligent-k12/$obj"
  if [ "$tag" = unet4d-k12 ] && [ "$subset" = all ] && [ -f "$results_run/$obj/analysis.json" ] &&
     [ "$(cat docs/results-raw/model.sha256 2>/dev/null)" = "$(results_stamp "$model" 0 log-parabola)" ]; then
    echo "analyse: $obj $tag $subset taken from $results_run"
    mkdir -p "$out"
    cp -r "$results_run/." "$out/"
    return
  fi
  mkdir -p "$roots/$obj"
  ln -sfn "$(realpath "$diligent/$obj")" "$roots/$obj/$obj"
  echo "analyse: $obj $tag $subset"
  "$build/clps-eval" "$roots/$obj" --method "$method" --light-subset "$subset" --analysis -o "$out" "$@" > /dev/null
  record_machine "$out"
}
for obj in "${objects[@]}"; do
  for subset in all even:10 first:40; do run "$obj" lstsq "$subset"; done
done
if [ "$lstsq_only" != 1 ]; then
  # All lights on every object first, then the subsets: the ball and the cat crop (the quick ones)
  # before the full cat and pot1 (so an interrupted run has the most useful part).
  for obj in "${objects[@]}"; do run "$obj" "$tag" all --model "$model" --k-test "$k_test"; done
  for obj in $subset_objects; do
    [ -d "$diligent/$obj" ] || continue
    for subset in even:10 first:40; do run "$obj" "$tag" "$subset" --model "$model" --k-test "$k_test"; done
  done
fi
/usr/bin/python3 - "$raw" "$model" "$out_dir" "$k_test" "$tag" <<'PY'
import json, os, re, sys, datetime
raw, model, out_dir, k_test, tag = sys.argv[1:6]
runs = {}  # (object, method, subset) -> (eval.json's object, analysis.md, machine)
for obj in sorted(os.listdir(raw)):
    if not os.path.isdir(os.path.join(raw, obj)):
        continue
    for run in sorted(os.listdir(os.path.join(raw, obj))):
        d = os.path.join(raw, obj, run)
        if not os.path.exists(os.path.join(d, "eval.json")):
            continue
        e = json.load(open(os.path.join(d, "eval.json")))
        method = e["method"] + (f" K={e['k_test']}" if "k_test" in e else "")
        md = open(os.path.join(d, obj, "analysis.md")).read()
        machine = open(os.path.join(d, "machine.txt")).read().strip() if os.path.exists(os.path.join(d, "machine.txt")) else ""
        runs[(obj, method, e["light_subset"])] = (e["objects"][0], md, machine)
objects = sorted({k[0] for k in runs})
methods = sorted({k[1] for k in runs})
subsets = ["all", "even:10", "first:40"]
# The measurements page is named after the last run's date and its machine's CPU
# (docs/measurements/<date>-<machine>-analysis.md), e.g. "AMD EPYC, 2 cores, 2026-12-18 02:11 UTC".
last = max((m for (_, _, m) in runs.values() if m), key=lambda m: m.rsplit(", ", 1)[-1], default="")
date = last.rsplit(", ", 1)[-1].split(" ")[0] if last else str(datetime.date.today())
name = ", ".join(last.split(", ")[:2]) if last else "unknown machine"  # "AMD EPYC, 2 cores"
cpu = last.split(",")[0] if last else "unknown"
cpu = re.sub(r"\((r|tm)\)|\bcpu\b|\bprocessor\b", " ", cpu.lower())
cpu = "-".join(re.sub(r"[^a-z0-9]+", " ", cpu).split()[:3]) or "unknown"
page = f"{date}-{cpu}-analysis.md"
# docs/analysis.md: the reference summary
S = ["# Error analysis of the development objects", ""]
args = model + (f" --k-test {k_test}" if k_test != "1" else "") + (f" --out {out_dir}" if out_dir != "docs" else "")
S.append(f"Generated by `scripts/analyse.sh {args}`: the mean angular error of each run; raw outputs in")
S.append(f"`{raw}/`. How the tables are defined: docs/inputs.md, \"Error analysis\" and \"Light")
S.append(f"subsets\". Every table of every run, with the machine and times: [measurements/{page}](measurements/{page}).")
S.append("")
S.append("## Mean angular error (degrees)")
S.append("")
S.append("| object | " + " | ".join(f"{m}, {s}" for m in methods for s in subsets) + " |")
S.append("|---|" + "---|" * (len(methods) * len(subsets)))
for o in objects:
    cells = [f"{runs[(o, m, s)][0]['mean_deg']:.2f}" if (o, m, s) in runs else "" for m in methods for s in subsets]
    S.append(f"| {o} | " + " | ".join(cells) + " |")
# docs/measurements/<page>: the machine, the times and every table
L = [f"# Measurements, {date}, {name}: the error analysis of the development objects", ""]
L.append(f"Generated by `scripts/analyse.sh {args}`, which runs, one object per run (raw outputs in")
L.append(f"`{raw}/`; the summary: {out_dir}/analysis.md):")
L.append("")
L.append(f"    build/clps-eval out/analysis-roots/OBJECT --method lstsq --light-subset SUBSET --analysis -o {raw}/OBJECT/lstsq-SUBSET")
L.append(f"    build/clps-eval out/analysis-roots/OBJECT --method unet4d --light-subset SUBSET --analysis -o {raw}/OBJECT/{tag}-SUBSET \\")
L.append(f"        --model {model} --k-test {k_test}")
L.append("")
L.append("(SUBSET `all`, `even:10`, `first:40`; the folder name drops the colon.)")
L.append("")
L.append("## Time (clps-eval's solve time, seconds) and machine")
L.append("")
L.append("| object | method | lights | pixels | seconds | machine |")
L.append("|---|---|---|---|---|---|")
for (o, m, s), (row, _, machine) in sorted(runs.items()):
    L.append(f"| {o} | {m} | {s} | {row['pixels']} | {row['seconds']:.1f} | {machine} |")
L.append("")
L.append("## Tables")
for (o, m, s), (_, md, _) in sorted(runs.items()):
    L.append("")
    L.append(md.rstrip())
for path, lines in ((os.path.join(out_dir, "measurements", page), L), (os.path.join(out_dir, "analysis.md"), S)):
    open(path + ".tmp", "w").write("\n".join(lines) + "\n")
    os.replace(path + ".tmp", path)  # never a half-written page
print("\n".join(S))
PY
