#!/usr/bin/env bash
# Regenerates docs/results.md from the tools of this project:
#   scripts/results.sh [MODEL] [--quick] [--decoder com|log-parabola]
# MODEL defaults to models/clps-default.safetensors, --decoder to log-parabola (clps-eval's default).
# Evaluates, with clps-eval:
#   - the DiLiGenT development objects ($CLPS_DILIGENT_DIR, default ../shared/data/diligent) by
#     least squares and by the model at K_test = 12 (alone, for its time; with --analysis, whose
#     tables scripts/analyse.sh --k-test 12 takes instead of running it again), then 1, 4, 8, 16
#     in one pass (rotations they share evaluated once: 16 instead of 29; K_test 20 was dropped
#     after two models measured it within 0.04 deg of 16 at twice the time), one object
#     per clps-eval run (so a run resumes object by object), the DiLiGenT objects before the suite;
#   - the fixed synthetic test suite (clps-render suite, rendered into out/suite when missing),
#     17 and 305 lights, by least squares and by the model at K_test = 12, scored on every 3rd row
#     and column (per-patch path: a ninth of the pixels, each with its full-resolution patch);
# and writes the tables, the inference time per object and the commands to docs/results.md.
# Each evaluation records the machine it ran on (machine.txt: CPU, cores, date), which the time
# table shows. Resumable: each evaluation is skipped when its eval.json exists for the same model file and
# decoder (docs/results-raw/model.sha256); another model or decoder starts afresh. About 1.5 h on
# the 2-core machine for w = 32, about twice that for w = 48.
# --quick: K_test 1 and 4 only, the suite's specular scenes only (a smoke run; the page says so).
# Raw clps-eval outputs (eval.json, eval.csv: a few kB each) are committed in docs/results-raw/, so
# the page can be checked against them and a run can be resumed on another checkout.
set -euo pipefail
cd "$(dirname "$0")/.."
model="models/clps-default.safetensors"
quick=0
default_decoder=log-parabola  # clps-eval's default; the page names --decoder only when another
decoder=$default_decoder
while [ $# -gt 0 ]; do
  case "$1" in
    --quick) quick=1 ;;
    --decoder) decoder="${2:?results: --decoder needs com or log-parabola}"; shift ;;
    *) model="$1" ;;
  esac
  shift
done
case "$decoder" in com|log-parabola) ;; *) echo "results: --decoder $decoder: expected com or log-parabola" >&2; exit 2 ;; esac
build="${CLPS_BUILD_DIR:-build}"
diligent="${CLPS_DILIGENT_DIR:-../shared/data/diligent}"
raw=docs/results-raw
roots=out/results-roots  # evaluation roots of symlinks (into out/suite, the DiLiGenT folder): machine-specific, not committed
[ -f "$model" ] || { echo "results: no model file $model" >&2; exit 2; }
. scripts/raw-outputs.sh
raw_outputs_for "$raw" "$(results_stamp "$model" "$quick" "$decoder")"
# Runs clps-eval unless the output folder already holds its result (eval.json is written last,
# atomically; with several --k-test values the last sub-folder is the marker).
evaluate() {
  local out="$1" marker="$2"
  shift 2
  if [ -f "$raw/$marker/eval.json" ]; then
    echo "results: $marker done, kept"
    return
  fi
  echo "results: clps-eval $* -o $raw/$out"
  "$build/clps-eval" "$@" -o "$raw/$out" > /dev/null
  record_machine "$raw/$out"
}
if [ -d "$diligent" ]; then
  evaluate diligent-lstsq diligent-lstsq "$diligent" --method lstsq
  # One root per object (a symlink), so each clps-eval run is one object.
  objects=$(/usr/bin/python3 -c "import json,sys;print(' '.join(o['object'] for o in json.load(open(sys.argv[1]))['objects']))" \
    "$raw/diligent-lstsq/eval.json")
  for obj in $objects; do
    mkdir -p "$roots/diligent-$obj"
    ln -sfn "$(realpath "$diligent/$obj")" "$roots/diligent-$obj/$obj"
    root="$roots/diligent-$obj"
    if [ "$quick" = 1 ]; then
      evaluate "diligent-ks/$obj" "diligent-ks/$obj/k_test_4" "$root" --method unet4d --decoder "$decoder" --model "$model" --k-test 1 4
    else
      evaluate "diligent-k12/$obj" "diligent-k12/$obj" "$root" --method unet4d --decoder "$decoder" --model "$model" --k-test 12 \
        --analysis
    fi
  done
  if [ "$quick" != 1 ]; then
    for obj in $objects; do
      root="$roots/diligent-$obj"
      evaluate "diligent-ks/$obj" "diligent-ks/$obj/k_test_16" "$root" --method unet4d --decoder "$decoder" \
        --model "$model" --k-test 1 4 8 16
    done
  fi
fi
if [ ! -f out/suite/suite.json ]; then
  "$build/clps-render" suite out/suite
fi
stride=3
for mat in specular metallic; do
  [ "$quick" = 1 ] && [ "$mat" = metallic ] && continue
  # The suite as one root per material (clps-eval evaluates every object under a root).
  mkdir -p "$roots/$mat"
  for d in out/suite/*_"$mat"_17 out/suite/*_"$mat"_305; do ln -sfn "$(realpath "$d")" "$roots/$mat/$(basename "$d")"; done
  evaluate "suite-$mat-lstsq" "suite-$mat-lstsq" "$roots/$mat" --method lstsq --eval-stride $stride
  evaluate "suite-$mat-unet4d" "suite-$mat-unet4d" "$roots/$mat" --method unet4d --decoder "$decoder" --model "$model" \
    --k-test "$([ $quick = 1 ] && echo 4 || echo 12)" --per-patch --eval-stride $stride
done
/usr/bin/python3 - "$raw" "$model" "$quick" "$diligent" "$decoder" "$default_decoder" <<'PY'
import json, os, subprocess, sys, datetime
raw, model, quick, diligent, decoder, default_decoder = sys.argv[1], sys.argv[2], sys.argv[3] == "1", sys.argv[4], sys.argv[5], sys.argv[6]
def load(name):
    p = os.path.join(raw, name, "eval.json")
    return json.load(open(p)) if os.path.exists(p) else None
def machine(name):
    p = os.path.join(raw, name, "machine.txt")
    return open(p).read().strip() if os.path.exists(p) else ""
def run_of(o, k):  # the evaluation holding object o at K_test k: alone (12) or the one-pass run
    return f"diligent-k12/{o}" if k == 12 else f"diligent-ks/{o}/k_test_{k}"
def net_object(o, k):  # object o by the model at K_test k (its eval.json's one object), or None
    j = load(run_of(o, k))
    return j["objects"][0] if j else None
meta = {}
try:
    out = subprocess.run(["/usr/bin/python3", "-c", "import json,struct,sys;b=open(sys.argv[1],'rb').read();n=struct.unpack('<Q',b[:8])[0];print(json.dumps(json.loads(b[8:8+n])['__metadata__']))", model], capture_output=True, text=True, check=True)
    meta = json.loads(out.stdout)
except Exception:
    pass
cpu = subprocess.run(["sh", "-c", "lscpu | sed -n 's/^Model name: *//p' | head -1"], capture_output=True, text=True).stdout.strip()
L = []
L.append("# Results")
L.append("")
L.append(f"Generated by `scripts/results.sh {model}{' --quick' if quick else ''}{'' if decoder == default_decoder else ' --decoder ' + decoder}` on {datetime.date.today()} ({cpu}, {os.cpu_count()} cores, PoCL).")
if meta:
    cfg = json.loads(meta.get("config", "{}")) if isinstance(meta.get("config"), str) else meta.get("config", {})
    L.append(f"Model: `{model}`, config {json.dumps(cfg)}, step {meta.get('step')}, {meta.get('samples_seen')} samples seen; heat-map decoding `{decoder}`.")
if quick:
    L.append("")
    L.append("**Quick run**: K_test 1 and 4 only, specular suite only (`--quick`); not the full protocol.")
L.append("")
# The paper's K_test = 12 figures, on the full 16-bit objects (a crop shows its object's figure).
paper = {"ballPNG": 2.49, "catPNG": 4.69, "catPNG-crop": 4.69, "pot1PNG-crop": 5.10}
lst = load("diligent-lstsq")
if lst:
    names = [o["object"] for o in lst["objects"]]
    ks = [k for k in [1, 4, 8, 12, 16] if all(net_object(o, k) for o in names)]
    L.append("## DiLiGenT development objects (mean angular error, degrees)")
    L.append("")
    L.append("| object | lstsq | " + " | ".join(f"unet4d K={k}" for k in ks) + " | paper K=12 |")
    L.append("|---|---|" + "---|" * len(ks) + "---|")
    for i, o in enumerate(lst["objects"]):
        row = [o["object"], f"{o['mean_deg']:.2f}"]
        for k in ks:
            row.append(f"{net_object(o['object'], k)['mean_deg']:.2f}")
        row.append(str(paper.get(o["object"], "")))
        L.append("| " + " | ".join(row) + " |")
    mean_of = lambda k: sum(net_object(o, k)["mean_deg"] for o in names) / len(names)
    shown = [paper[o] for o in names if o in paper]
    row = ["mean", f"{lst['mean']['mean_deg']:.2f}"] + [f"{mean_of(k):.2f}" for k in ks] + [f"{sum(shown) / len(shown):.2f}" if shown else ""]
    L.append("| " + " | ".join(row) + " |")
    L.append("")
    L.append("catPNG is the full 16-bit cat; the crops (cat, pot1) are 8-bit, and the paper's figures are on the full 16-bit images.")
    L.append("")
    L.append("### Inference time per object (clps-eval's solve time, fully-convolutional path, tile 24)")
    L.append("")
    L.append("K_test 12 alone; the other values came from one pass over the 16 rotations of K_test 1, 4, 8 and 16")
    L.append("(the time of that pass, and per rotation). Wall-clock times: where the K=12 time is well above 12 x the")
    L.append("per-rotation time, other work shared the machine during it. Each object is one clps-eval run; the")
    L.append("machine column says where and when each ran.")
    L.append("")
    L.append("| object | pixels | K=12 (s) | one pass (s) | per rotation (s) | machine (K=12; one pass) |")
    L.append("|---|---|---|---|---|---|")
    last_k = 16 if not quick else 4
    rotations_in_pass = 16 if not quick else 4
    for o in lst["objects"]:
        n = o["object"]
        k12, tp = net_object(n, 12), net_object(n, last_k)
        where = "; ".join(m for m in [machine(f"diligent-k12/{n}"), machine(f"diligent-ks/{n}")] if m)
        L.append("| " + " | ".join([n, str(o["pixels"]), f"{k12['seconds']:.1f}" if k12 else "",
                                     f"{tp['seconds']:.1f}" if tp else "",
                                     f"{tp['seconds'] / rotations_in_pass:.2f}" if tp else "", where]) + " |")
    L.append("")
L.append("## Synthetic test suite (`clps-render suite`; mean angular error, degrees)")
L.append("")
L.append("Paper, CyclesPS test set, for orientation only (other renderer, other shapes): 13.6 on 17 lights, 5.4 on 305;")
L.append("CyclesPS least-squares baseline 26.8 / 28.0.")
L.append("")
L.append("Both methods are scored on the same pixels: every 3rd row and column of each scene (`--eval-stride 3`;")
L.append("the network sees each scored pixel's full-resolution patch, per-patch path).")
L.append("")
L.append("| material | lights | lstsq | unet4d | scenes |")
L.append("|---|---|---|---|---|")
detail = []
for mat in ["specular", "metallic"]:
    a, b = load(f"suite-{mat}-lstsq"), load(f"suite-{mat}-unet4d")
    if not a or not b:
        continue
    for lights in ["17", "305", "diligent96"]:
        pairs = [(x, y) for x, y in zip(a["objects"], b["objects"]) if x["object"].endswith("_" + lights)]
        if not pairs:
            continue
        la = sum(x["mean_deg"] for x, _ in pairs) / len(pairs)
        lb = sum(y["mean_deg"] for _, y in pairs) / len(pairs)
        L.append(f"| {mat} | {lights} | {la:.2f} | {lb:.2f} (K={b.get('k_test')}) | {len(pairs)} |")
    for x, y in zip(a["objects"], b["objects"]):
        detail.append(f"| {x['object']} | {x['pixels']} | {x['mean_deg']:.2f} | {y['mean_deg']:.2f} | {y['seconds']:.1f} |")
L.append("")
where = "; ".join(f"{mat}: {machine(f'suite-{mat}-unet4d')}" for mat in ["specular", "metallic"] if machine(f"suite-{mat}-unet4d"))
L.append(f"Per scene (mean angular error, degrees; unet4d time in seconds{', on ' + where if where else ''}):")
L.append("")
L.append("| scene | pixels | lstsq | unet4d | seconds |")
L.append("|---|---|---|---|---|")
L.extend(detail)
L.append("")
L.append("Raw outputs: `docs/results-raw/*/eval.json` (committed with this page; `model.sha256` names the model file and decoder).")
open("docs/results.md.tmp", "w").write("\n".join(L) + "\n")
os.replace("docs/results.md.tmp", "docs/results.md")  # never a half-written page
print("\n".join(L))
PY
