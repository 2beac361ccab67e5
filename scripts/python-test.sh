#!/usr/bin/env bash
# The Python package's check (scripts/test.sh step 4; docs/python.md): a fresh virtual environment
# in build-python/venv with Debian's python3, `pip install .` from the repository root (CMake
# through scikit-build-core; the library compiled with the Release build's flags, so through ccache
# its objects come from scripts/build.sh's build), then pytest on python/tests/ against the tools
# in build/. Run scripts/build.sh first. Extra arguments go to pytest.
set -euo pipefail
cd "$(dirname "$0")/.."
root=$PWD
python=${CLPS_TEST_PYTHON:-/usr/bin/python3}  # the interpreter the package is built for
venv=build-python-venv

rm -rf "$venv"
"$python" -m venv "$venv"
# Same generator, build type and warnings as scripts/build.sh, so that ccache sees the same
# compile commands; make (not ninja) needs the parallelism said.
export CMAKE_GENERATOR="Unix Makefiles" CMAKE_BUILD_PARALLEL_LEVEL="$(nproc)"
command -v ccache >/dev/null && export CMAKE_CXX_COMPILER_LAUNCHER=ccache
"$venv/bin/pip" install --quiet --disable-pip-version-check ".[test]" -C cmake.define.CLPS_WERROR=ON
# From the tests' folder, so that `import clps` is the installed package, not python/clps/.
cd python/tests
CLPS_BUILD_DIR="${CLPS_BUILD_DIR:-$root/build}" "$root/$venv/bin/python" -m pytest -q -p no:cacheprovider "$@"
