#!/usr/bin/env bash
# Installs the Debian packages clps needs to build, test and run (docs/dependencies.md says why
# each is there). Prints what it installs; installs nothing that is already present.
set -euo pipefail

# What building and running the library and its tools needs (scripts/demo.sh installs only these).
run_packages=(
  # toolchain
  g++ cmake make pkg-config
  # OpenCL: headers, ICD loader, PoCL (the CPU driver)
  opencl-headers ocl-icd-opencl-dev pocl-opencl-icd
  # numerics, images, MAT files, JSON, command lines
  libeigen3-dev libopencv-core-dev libopencv-imgproc-dev libopencv-imgcodecs-dev libmatio-dev
  nlohmann-json3-dev libcli11-dev
  # mesh scenes of the training data: mesh files (assimp), ray tracing (Embree 3)
  libassimp-dev libembree-dev
)
# What development adds: the tests, MPI training, the fuzz targets, the Python package.
dev_packages=(
  # git for the tree; ccache: scripts/test.sh compiles the library once for the tools and the Python package
  git ccache
  # clinfo for diagnosis; the OpenCL simulator the "oclgrind" tests run on (scripts/oclgrind-tests.sh)
  clinfo oclgrind
  # MPI for data-parallel training on several devices or nodes (mpirun -np N clps-train; the mpi tests)
  libopenmpi-dev openmpi-bin
  # tests: GoogleTest; clang + its runtime for the libFuzzer targets
  libgtest-dev clang libclang-rt-14-dev
  # the Python package (docs/python.md): headers to build the module, venv for its test environment
  python3-dev python3-venv
)
# --test: also what only the tests use (scripts/test.sh): Blender's Cycles, the independent
# renderer the mesh renderer is checked against (tests/render/test_cycles_agreement.cpp); Chromium,
# the headless browser the HTML report is opened in (tests/tools/test_report_browser.cpp).
test_packages=(blender chromium)

case "${1:-}" in
  --demo) packages=("${run_packages[@]}") ;;
  --test) packages=("${run_packages[@]}" "${dev_packages[@]}" "${test_packages[@]}") ;;
  "") packages=("${run_packages[@]}" "${dev_packages[@]}") ;;
  *) echo "bootstrap: unknown option $1 (none: build, run and develop; --demo: build and run only; --test: also the tests' blender and chromium)" >&2; exit 2 ;;
esac

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "bootstrap: all ${#packages[@]} packages already installed"
  exit 0
fi

echo "bootstrap: installing ${#missing[@]} Debian packages: ${missing[*]}"
sudo=""
if [ "$(id -u)" -ne 0 ]; then
  command -v sudo >/dev/null || { echo "bootstrap: not root and no sudo; install as root: apt-get install ${missing[*]}" >&2; exit 1; }
  sudo="sudo"
fi
export DEBIAN_FRONTEND=noninteractive
$sudo apt-get update -q
$sudo apt-get install -y -q --no-install-recommends "${missing[@]}"
echo "bootstrap: done"
