#!/usr/bin/env bash
# The README's main command: installs what is missing, builds, and estimates the normals of an
# embedded default object with the shipped model on this machine's default OpenCL device.
#   1. renders a non-Lambertian test object (the suite's turtle-like shape, specular materials,
#      96 lights, cast shadows, inter-reflections, sensor noise) into demo/object (DiLiGenT layout);
#   2. clps-infer --method unet4d with models/clps-default.safetensors (K_test 12), and the
#      least-squares baseline beside it: normal maps, error maps and statistics in demo/unet4d and
#      demo/lstsq.
# Extra arguments go to the unet4d run (e.g. --k-test 4, --device 0).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/bootstrap.sh --demo
# Only what this script runs (the library and three tools): the tests, benchmarks, MPI and their
# packages are scripts/test.sh's, which configures them back on.
scripts/build.sh -DCLPS_BUILD_TESTS=OFF -DCLPS_BUILD_BENCH=OFF -DCLPS_MPI=OFF clps-info clps-render clps-infer
out=demo
echo "== clps-info =="
build/clps-info
if [ ! -f "$out/object/filenames.txt" ]; then
  rm -rf "$out/object"
  mkdir -p "$out"
  echo "== clps-render: a specular test object =="
  build/clps-render scene "$out/object" --shape turtle --material specular --size 160 --lights 96 --seed 7 \
    --full-well 20000 --read-noise 0.002
fi
echo "== clps-infer --method lstsq =="
build/clps-infer "$out/object" -o "$out/lstsq" --method lstsq
echo "== clps-infer --method unet4d (models/clps-default.safetensors) =="
build/clps-infer "$out/object" -o "$out/unet4d" --method unet4d "$@"
echo "outputs: $out/unet4d/{normal.png,normal16.png,normal.npy,error.png,stats.json} (and $out/lstsq/)"
