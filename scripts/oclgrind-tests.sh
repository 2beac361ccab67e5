#!/usr/bin/env bash
# Runs every device test executable of build/ on Oclgrind, the OpenCL simulator, with its
# data-race and API checks: the CTest label "oclgrind" (tests/CMakeLists.txt), each executable
# through scripts/oclgrind-run.sh, which registers Oclgrind's ICD for that run only and fails on
# any Oclgrind report. Tests choose smaller shapes there (clps::testing::onSimulator()); the cases
# left out, each with its reason, are listed in tests/CMakeLists.txt (CLPS_OCLGRIND_SKIP_*).
# Needs a build (scripts/build.sh) and Debian's oclgrind (scripts/bootstrap.sh). Extra arguments
# go to ctest, e.g. scripts/oclgrind-tests.sh -R conv2d.
set -euo pipefail
cd "$(dirname "$0")/.."
[[ -f build/CTestTestfile.cmake ]] || { echo "oclgrind-tests: no build/ (run scripts/build.sh first)" >&2; exit 1; }
start=$(date +%s)
(cd build && ctest --output-on-failure -j"$(nproc)" -L oclgrind "$@")
echo "oclgrind-tests: passed in $(( $(date +%s) - start )) s"
