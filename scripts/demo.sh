#!/usr/bin/env bash
# The README's main command: installs what is missing, builds, and runs clps on this machine's
# default OpenCL device. For now it shows the device (clps-info) and measures its peaks
# (clps-bench peak); it grows into normal estimation on an embedded test object.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/bootstrap.sh
scripts/build.sh
echo "== clps-info =="
build/clps-info
echo "== clps-bench peak =="
build/clps-bench peak
