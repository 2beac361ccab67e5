#!/usr/bin/env bash
# The README's test command: installs what is missing, builds, and runs every test.
#   1. the Release build in build/ with warnings fatal: every test (host and OpenCL on the device),
#      with the data-parallel training tests as two MPI ranks (ctest mpi:training, Open MPI's mpirun);
#   2. an AddressSanitizer + UndefinedBehaviorSanitizer build in build-asan/: the host-side tests
#      (PoCL's JIT and ASan do not mix, so OpenCL tests run in step 1 only);
#   3. the libFuzzer targets for a bounded time (build-fuzz/, clang);
#   4. the Python package: built by pip in a fresh virtual environment (build-python/), its pytest
#      tests against the tools of step 1 (docs/python.md);
#   5. the device tests once more on Oclgrind, the OpenCL simulator, with its race and API checks
#      (scripts/oclgrind-tests.sh: any report fails).
# Every build goes through ccache: the package's build compiles the library with the flags of
# step 1 and so reuses its objects, and a second run of this script recompiles only what changed.
# Exits non-zero when anything fails. Tests that cannot run here (e.g. no DiLiGenT data) are
# reported as skipped by ctest, never dropped silently.
set -euo pipefail
cd "$(dirname "$0")/.."
start=$(date +%s)
jobs=$(nproc)

scripts/bootstrap.sh --test

phase() { echo "== $1 ($(( $(date +%s) - start )) s so far) =="; }

phase "build (Release, -Werror)"
# The three switches undo a scripts/demo.sh configuration of build/ (it leaves them off).
scripts/build.sh -DCMAKE_CXX_COMPILER_LAUNCHER=ccache -DCLPS_BUILD_TESTS=ON -DCLPS_BUILD_BENCH=ON -DCLPS_MPI=ON
phase "tests (all but the Oclgrind pass)"
(cd build && ctest --output-on-failure -j"$jobs" -LE oclgrind)

phase "sanitizer build (ASan + UBSan), host-side tests"
# -O1 -g1: sanitizer builds compile faster and still report file:line.
cmake -S . -B build-asan -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g1" \
  -DCLPS_WERROR=ON -DCLPS_SANITIZE=ON -DCLPS_BUILD_BENCH=OFF -DCLPS_MPI=OFF -DCMAKE_CXX_COMPILER_LAUNCHER=ccache >/dev/null
# Only what the host tests need: their executables and the tools they run (device tests are not
# run under ASan, so building them there would only cost CI time).
host_tests=$(grep -L CLPS_TEST_LABEL_DEVICE tests/*/test_*.cpp | xargs -n1 basename | sed 's/\.cpp$//')
host_tests+=" $(cd tests/fuzz && ls fuzz_*.cpp | sed 's/\.cpp$/_replay/')"  # the fuzz targets' replays (host)
cmake --build build-asan -j"$jobs" --target $host_tests clps-infer clps-eval clps-render clps-calibrate clps-integrate
(cd build-asan && ASAN_OPTIONS=detect_leaks=1 UBSAN_OPTIONS=print_stacktrace=1 ctest --output-on-failure -j"$jobs" -L host)

if ls tests/fuzz/fuzz_*.cpp >/dev/null 2>&1; then
  phase "fuzz targets (libFuzzer, bounded time)"
  CC=clang CXX=clang++ cmake -S . -B build-fuzz -DCMAKE_BUILD_TYPE=RelWithDebInfo \
    -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g1" -DCLPS_FUZZ=ON \
    -DCLPS_BUILD_BENCH=OFF -DCLPS_BUILD_TESTS=ON -DCLPS_MPI=OFF -DCMAKE_CXX_COMPILER_LAUNCHER=ccache >/dev/null
  cmake --build build-fuzz -j"$jobs" --target $(cd tests/fuzz && ls fuzz_*.cpp | sed 's/\.cpp$//')
  (cd build-fuzz && ctest --output-on-failure -j"$jobs" -L fuzz)
fi

phase "Python package (pip install . in a fresh virtual environment, pytest)"
python_start=$(date +%s)
scripts/python-test.sh
echo "Python package: built and tested in $(( $(date +%s) - python_start )) s"

phase "device tests on Oclgrind (races, API errors)"
scripts/oclgrind-tests.sh

echo "== all tests passed in $(( $(date +%s) - start )) s =="
