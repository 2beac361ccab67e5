#!/usr/bin/env bash
# The Python package's check (scripts/test.sh step 4; docs/python.md): a fresh virtual environment
# in build-python-venv/ with Debian's python3, `pip install .` from the repository root (CMake
# through scikit-build-core; the library compiled with the Release build's flags, so through ccache
# its objects come from scripts/build.sh's build), then pytest on python/tests/ against the tools
# in build/. Run scripts/build.sh first. Extra arguments go to pytest.
set -euo pipefail
cd "$(dirname "$0")/.."
root=$PWD
python=${CLPS_TEST_PYTHON:-/usr/bin/python3}  # the interpreter the package is built for
venv=build-python-venv

t0=$(date +%s)
rm -rf "$venv"
"$python" -m venv "$venv"
# The compiler, generator, build type and warnings of scripts/build.sh, so that ccache sees the
# same compile commands (it hashes the compiler's name too: pip's build would pick g++, build/ has
# c++); make (not ninja) needs the parallelism said.
cxx=$(sed -n 's/^CMAKE_CXX_COMPILER:FILEPATH=//p' build/CMakeCache.txt 2>/dev/null || true)
[ -n "$cxx" ] && export CXX="$cxx"
export CMAKE_GENERATOR="Unix Makefiles" CMAKE_BUILD_PARALLEL_LEVEL="$(nproc)"
command -v ccache >/dev/null && export CMAKE_CXX_COMPILER_LAUNCHER=ccache
export SKBUILD_CMAKE_DEFINE="CLPS_WERROR=ON"  # scikit-build-core's -C cmake.define (Debian's pip 23.0 has no -C)
# The build folder beside build/, at the same depth: ccache with a base_dir hashes paths relative
# to the build folder, so only there are the compile commands those of scripts/build.sh.
export SKBUILD_BUILD_DIR=build-python
# The build requirements go into the venv itself (--no-build-isolation): pip's isolated build
# environment is a new temporary folder each time, and pybind11's headers from there would make
# the module's compile command new each time, so ccache could never reuse it.
pip=("$venv/bin/pip" --quiet --disable-pip-version-check)
"${pip[@]}" install $("$venv/bin/python" -c 'import tomllib; print(*tomllib.load(open("pyproject.toml", "rb"))["build-system"]["requires"])')
t1=$(date +%s)
"${pip[@]}" install --no-build-isolation ".[test]"
t2=$(date +%s)
echo "python-test: virtual environment and build requirements $((t1 - t0)) s, pip install . $((t2 - t1)) s"
# From the tests' folder, so that `import clps` is the installed package, not python/clps/.
cd python/tests
CLPS_BUILD_DIR="${CLPS_BUILD_DIR:-$root/build}" "$root/$venv/bin/python" -m pytest -q -rs -p no:cacheprovider "$@"  # -rs: each skip with its reason
