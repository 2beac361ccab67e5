#!/usr/bin/env bash
# Configures and builds clps into build/ (Release, warnings fatal). Arguments starting with -D go
# to cmake's configure step (e.g. -DCLPS_NATIVE=OFF); the others name the targets to build (none:
# everything, as scripts/test.sh needs). scripts/demo.sh builds only the tools it runs.
set -euo pipefail
cd "$(dirname "$0")/.."
defines=() targets=()
for a in "$@"; do
  case "$a" in
    -D*) defines+=("$a") ;;
    *) targets+=(--target "$a") ;;
  esac
done
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release -DCLPS_WERROR=ON "${defines[@]}" >/dev/null
cmake --build build -j"$(nproc)" "${targets[@]}"
