#!/usr/bin/env bash
# Mean angular error of several model files on the DiLiGenT development objects, as a Markdown
# table (one row per model), for choosing between checkpoints and recipes (docs/model-card.md):
#   scripts/compare-models.sh [--k-test K] MODEL...
# Each object of $CLPS_DILIGENT_DIR (default ../shared/data/diligent) with ground truth, all
# lights, `clps-infer --method unet4d --model MODEL --k-test K` (default K 1: about 2 min per
# model at w = 32 on the 2-core AMD EPYC for the four objects). The binaries come from
# $CLPS_BUILD_DIR (default build/). Outputs go to a temporary folder, removed at the end.
set -euo pipefail
cd "$(dirname "$0")/.."
k_test=1
models=()
while [ $# -gt 0 ]; do
  case "$1" in
    --k-test) k_test="${2:?compare-models: --k-test needs a count}"; shift ;;
    *) models+=("$1") ;;
  esac
  shift
done
[ ${#models[@]} -gt 0 ] || { echo "usage: scripts/compare-models.sh [--k-test K] MODEL..." >&2; exit 2; }
[[ "$k_test" =~ ^[1-9][0-9]*$ ]] || { echo "compare-models: --k-test must be a positive integer, not '$k_test'" >&2; exit 2; }
build="${CLPS_BUILD_DIR:-build}"
diligent="${CLPS_DILIGENT_DIR:-../shared/data/diligent}"
[ -d "$diligent" ] || { echo "compare-models: no DiLiGenT folder $diligent (set CLPS_DILIGENT_DIR)" >&2; exit 2; }
for m in "${models[@]}"; do [ -f "$m" ] || { echo "compare-models: no model file $m" >&2; exit 2; }; done
objects=()
for d in "$diligent"/*/; do
  [ -f "$d/filenames.txt" ] && objects+=("$(basename "$d")")
done
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
header="| model (K_test $k_test) |"
rule="|---|"
for o in "${objects[@]}"; do header+=" $o |"; rule+="---|"; done
echo "$header mean |"
echo "$rule---|"
for m in "${models[@]}"; do
  stats=()
  for o in "${objects[@]}"; do
    "$build/clps-infer" "$diligent/$o" --method unet4d --model "$m" --k-test "$k_test" -o "$tmp/$o" > /dev/null 2>&1 ||
      { echo "compare-models: clps-infer failed on $o with $m (run it alone to see why)" >&2; exit 1; }
    stats+=("$tmp/$o/stats.json")
  done
  /usr/bin/python3 - "$m" "${stats[@]}" <<'PY'
import json, sys
means = [json.load(open(f))["stats"]["mean_deg"] for f in sys.argv[2:]]
print("| " + sys.argv[1] + " | " + " | ".join(f"{x:.2f}" for x in means) + f" | {sum(means) / len(means):.2f} |")
PY
  rm -rf "${tmp:?}"/*
done
