#!/usr/bin/env bash
# Configures and builds clps into build/ (Release, warnings fatal). Extra arguments go to cmake's
# configure step, e.g. scripts/build.sh -DCLPS_NATIVE=OFF.
set -euo pipefail
cd "$(dirname "$0")/.."
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release -DCLPS_WERROR=ON "$@" >/dev/null
cmake --build build -j"$(nproc)"
