#!/usr/bin/env bash
# Every benchmark of clps and the PyTorch peer in one run, side by side on this machine:
#   bench/run_all.sh OUT [--quick]
# writes OUT/<benchmark>.json (clps-bench peak, conv2d, conv4d, ops, train-step, pipeline, ps,
# infer, and bench/peer/run_peer.sh) and OUT/summary.json with the ratios the issues ask for.
# Expects a built tree (scripts/build.sh). Run it on a quiet machine: figures are wall-clock.
set -euo pipefail
cd "$(dirname "$0")/.."
out="${1:?usage: bench/run_all.sh OUT [--quick]}"
secs=3
[ "${2:-}" = "--quick" ] && secs=1
mkdir -p "$out"
bench="${CLPS_BUILD_DIR:-build}/clps-bench"  # CLPS_BUILD_DIR: another build folder
run() {
  local name="$1"; shift
  echo "== $name: $*" >&2
  "$@" > "$out/$name.json.tmp" && mv "$out/$name.json.tmp" "$out/$name.json"
}
run peak $bench peak
run conv2d $bench conv2d --batch 64 256 --seconds "$secs"
run conv4d $bench conv4d --batch 64 256 --seconds "$secs"
run ops $bench ops --seconds "$secs"
run train-step $bench train-step --batch 128 --seconds $((secs * 3))
run peer bench/peer/run_peer.sh --batch 128 --seconds $((secs * 3))
run pipeline $bench pipeline --seconds $((secs * 3))
run ps $bench ps --seconds "$secs"
run infer $bench infer --k-test 1 12
/usr/bin/python3 - "$out" <<'PY'
import json, os, sys
out = sys.argv[1]
j = {n: json.load(open(os.path.join(out, n + ".json"))) for n in ["train-step", "peer", "infer", "pipeline"]}
ts, peer, inf = j["train-step"], j["peer"], j["infer"]
fc = {r["k_test"]: r["pixels_per_s"] for r in inf["runs"] if r["path"] == "fully_convolutional"}
summary = {
    "train_samples_per_s": ts["train_samples_per_s"],
    "peer_train_samples_per_s": peer["train_samples_per_s"],
    "train_ratio_vs_peer": ts["train_samples_per_s"] / peer["train_samples_per_s"],
    "forward_ratio_vs_peer": ts["forward_samples_per_s"] / peer["forward_samples_per_s"],
    "peer_per_patch_samples_per_s": peer["per_patch_samples_per_s"],
    "infer_pixels_per_s": fc,
    # The peer evaluates one patch per call and K rotations cost it K patches per pixel.
    "infer_ratio_vs_peer_per_patch": {k: v * k / peer["per_patch_samples_per_s"] for k, v in fc.items()},
    "infer_peak_rss_mib": inf["peak_rss_mib"],
    "pipeline_samples_per_s": {r["threads"]: r["samples_per_s"] for r in j["pipeline"]["runs"]},
}
json.dump(summary, open(os.path.join(out, "summary.json"), "w"), indent=2)
print(json.dumps(summary, indent=2))
PY
