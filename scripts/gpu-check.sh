#!/usr/bin/env bash
# The one command to run on a machine with an NVIDIA GPU (docs/portability.md): prints clps-info,
# runs the device tests, then clps-bench train-step, conv2d, conv4d and infer at the default
# configuration and clps-bench peak, and leaves everything under OUT (default $OUT, else
# out/gpu-check): clps-info.txt, tests/<executable>.json (GoogleTest's reports) and .log,
# bench/<name>.json, summary.txt.
#
# Such a machine may have NVIDIA's driver (libnvidia-opencl.so.1) but no ICD loader, no ICD file
# and nothing installable. So this script carries both:
#   - the ICD loader: Debian's ocl-icd-libopencl1, unpacked into build-gpu/icd/ (git-ignored) by
#     `scripts/gpu-check.sh --prepare` on the build machine (apt-get download + dpkg -x), put on
#     LD_LIBRARY_PATH; --prepare also copies the binaries the check runs to build-gpu/build/ and
#     the shared libraries they name (OpenCV, matio, libstdc++; not glibc) to build-gpu/lib/
#     (--all-libs: every library they load); about 37 MB in all;
#   - the ICD file: a temporary folder with one file naming the OpenCL library, OCL_ICD_VENDORS
#     pointing at it (for this run only).
# Carry build-gpu/ (or build/) with the checkout to the GPU machine. The binaries find the model
# and the test fixtures through the source folder they were built in: when that folder does not
# exist there, it is linked to the checkout.
#
# Options:
#   --prepare          (build machine) unpack the ICD loader, copy binaries and libraries, exit
#   --all-libs         with --prepare: every library the binaries load, not only those they name
#   --icd LIB          register LIB as the OpenCL implementation (default libnvidia-opencl.so.1);
#                      "system" keeps the machine's own ICD files (/etc/OpenCL/vendors)
#   --device SEL       device selector (default: $CLPS_DEVICE, else the first GPU); e.g. on this
#                      CPU-only machine: scripts/gpu-check.sh --icd libpocl.so.2 --device Portable
#   --quick            shorter benchmark measurements and batch (checking the script itself)
#   OUT                output folder
# When LIB cannot be loaded (no NVIDIA driver here) the script says so and falls back to the
# system's ICD files, so that it can be tested on PoCL.
# Exits non-zero when a test or a benchmark fails; every step still runs.
set -uo pipefail
cd "$(dirname "$0")/.."
root=$(pwd)

prepare=0 all_libs=0 icd=libnvidia-opencl.so.1 device="${CLPS_DEVICE:-}" quick=0 out="${OUT:-}"
while [[ $# -gt 0 ]]; do
  case "$1" in
    --prepare) prepare=1 ;;
    --all-libs) all_libs=1 ;;
    --icd) icd=$2; shift ;;
    --device) device=$2; shift ;;
    --quick) quick=1 ;;
    -h|--help) sed -n '2,34p' "$0"; exit 0 ;;
    -*) echo "gpu-check: unknown option $1" >&2; exit 2 ;;
    *) out=$1 ;;
  esac
  shift
done
out=${out:-$root/out/gpu-check}
carry=$root/build-gpu

device_tests=$(grep -l CLPS_TEST_LABEL_DEVICE tests/*/test_*.cpp | xargs -n1 basename | sed 's/\.cpp$//')
tools=(clps-info clps-bench clps-render clps-infer clps-eval clps-train)

if [[ $prepare -eq 1 ]]; then
  [[ -x build/clps-info ]] || { echo "gpu-check: build first (scripts/build.sh)" >&2; exit 1; }
  rm -rf "$carry" && mkdir -p "$carry/icd" "$carry/lib" "$carry/deb" "$carry/build/tests"
  (cd "$carry/deb" && apt-get download ocl-icd-libopencl1) || { echo "gpu-check: apt-get download failed" >&2; exit 1; }
  dpkg -x "$carry"/deb/ocl-icd-libopencl1_*.deb "$carry/icd"
  rm -rf "$carry/deb"
  # The binaries the check runs (build/ itself, with its objects, is larger than a carry allows).
  for t in "${tools[@]}"; do cp build/$t "$carry/build/"; done
  for t in $device_tests; do cp build/tests/$t "$carry/build/tests/"; done
  cp build/CMakeCache.txt "$carry/build/"
  # Their libraries that a bare machine may lack (glibc, the loader and libOpenCL stay the
  # system's / the carried one): the ones they name directly (OpenCV's core, imgproc, imgcodecs,
  # matio, libstdc++: about 12 MB); with --all-libs every library they load (about 180 MB, too
  # large to carry where the limit is 64 MiB).
  bins=("$carry"/build/clps-* "$carry"/build/tests/test_*)
  if [[ $all_libs -eq 1 ]]; then
    libs=$(ldd "${bins[@]}" 2>/dev/null | awk '/=> \//{print $3}')
  else
    libs=$(for b in "${bins[@]}"; do readelf -d "$b" | awk '/NEEDED/{gsub(/[][]/, "", $5); print $5}'; done |
           sort -u | while read -r n; do ldconfig -p | awk -v n="$n" '$1 == n {print $NF; exit}'; done)
  fi
  for lib in $(echo "$libs" | sort -u | grep -v -E '/(libc|libm|libdl|libpthread|librt|ld-linux[^/]*|libOpenCL)\.so'); do
    cp -L "$lib" "$carry/lib/"
  done
  echo "gpu-check: prepared $carry: ICD loader, ${#tools[@]} tools, $(echo $device_tests | wc -w) test executables," \
       "$(ls "$carry/lib" | wc -l) libraries, $(du -sh "$carry" | cut -f1); carry build-gpu/ with the checkout"
  exit 0
fi

# The binaries: build/ when it has them, else the carried copies (linked as build/, where the
# tool tests look for the tools).
if [[ ! -x build/clps-info && -x "$carry/build/clps-info" ]]; then
  [[ -e build ]] || ln -s "$carry/build" build
fi
[[ -x build/clps-info ]] || { echo "gpu-check: no build/ and no build-gpu/build (scripts/build.sh, --prepare)" >&2; exit 1; }

mkdir -p "$out/tests" "$out/bench"
summary=$out/summary.txt
: > "$summary"
say() { echo "gpu-check: $*" | tee -a "$summary"; }
failures=0

# The binaries name their source folder (model, fixtures): link it here when it is missing.
built_in=$(sed -n 's/^CMAKE_HOME_DIRECTORY:INTERNAL=//p' build/CMakeCache.txt 2>/dev/null)
if [[ -n "$built_in" && "$built_in" != "$root" && ! -e "$built_in" ]]; then
  mkdir -p "$(dirname "$built_in")" && ln -s "$root" "$built_in" && say "linked $built_in -> $root"
fi

# The ICD loader: the carried one when prepared, else the system's.
loader_dir=$(ls -d "$carry"/icd/usr/lib/*/ 2>/dev/null | head -1)
if [[ -n "$loader_dir" && -e "$loader_dir/libOpenCL.so.1" ]]; then
  export LD_LIBRARY_PATH="$loader_dir:$carry/lib${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}"
  say "ICD loader: carried ($loader_dir)"
else
  say "ICD loader: the system's (no build-gpu/icd; scripts/gpu-check.sh --prepare makes one)"
fi

# Whether the dynamic loader can find library $1 (a path, or a name on the usual paths).
loadable() {
  [[ -f "$1" ]] && return 0
  ldconfig -p 2>/dev/null | grep -q " $1 " && return 0
  local d
  for d in ${LD_LIBRARY_PATH//:/ } /usr/lib/x86_64-linux-gnu /usr/lib64 /usr/lib /usr/local/nvidia/lib64 /usr/local/nvidia/lib; do
    [[ -e "$d/$1" ]] && return 0
  done
  return 1
}

# The ICD file, for this run only.
if [[ "$icd" != system ]]; then
  if loadable "$icd"; then
    vendors=$(mktemp -d "${TMPDIR:-/tmp}/clps-icd.XXXXXX")
    trap 'rm -rf "$vendors"' EXIT
    echo "$icd" > "$vendors/gpu-check.icd"
    export OCL_ICD_VENDORS=$vendors
    say "OpenCL implementation: $icd (OCL_ICD_VENDORS=$vendors)"
  else
    say "OpenCL implementation: $icd cannot be loaded here; using the system's ICD files"
  fi
fi
[[ -n "$device" ]] && export CLPS_DEVICE=$device

say "clps-info"
build/clps-info 2>&1 | tee "$out/clps-info.txt" || { say "clps-info FAILED"; failures=$((failures + 1)); }

# Device tests: the executables whose sources carry the device marker (tests/CMakeLists.txt).
for name in $device_tests; do
  exe=build/tests/$name
  [[ -x "$exe" ]] || { say "$name not built"; failures=$((failures + 1)); continue; }
  start=$(date +%s)
  if "$exe" --gtest_output="json:$out/tests/$name.json" > "$out/tests/$name.log" 2>&1; then
    say "test $name passed ($(( $(date +%s) - start )) s)"
  else
    say "test $name FAILED ($(( $(date +%s) - start )) s; $out/tests/$name.log)"
    grep -E '^\[  FAILED  \]' "$out/tests/$name.log" | sort -u | head -20 | tee -a "$summary"
    failures=$((failures + 1))
  fi
done

# Benchmarks at the default configuration (JSON on stdout).
bench() {
  local name=$1
  shift
  local start=$(date +%s)
  if build/clps-bench "$@" > "$out/bench/$name.json" 2> "$out/bench/$name.log"; then
    say "bench $name done ($(( $(date +%s) - start )) s)"
  else
    say "bench $name FAILED ($out/bench/$name.log)"
    failures=$((failures + 1))
  fi
}
short=()
[[ $quick -eq 1 ]] && short=(--seconds 0.2)
bench peak peak
bench train-step train-step "${short[@]}" $([[ $quick -eq 1 ]] && echo --batch 8)
bench conv2d conv2d "${short[@]}" $([[ $quick -eq 1 ]] && echo --batch 8)
bench conv4d conv4d "${short[@]}"
object=$root/../shared/data/diligent/ballPNG
if [[ ! -d "$object" ]]; then  # no DiLiGenT here: a rendered sphere of the same size
  object=$out/bench/sphere
  rm -rf "$object"
  build/clps-render scene --shape sphere --size $([[ $quick -eq 1 ]] && echo 64 || echo 512) --lights 96 "$object" \
    > "$out/bench/render.log" 2>&1 || { say "rendering the infer object FAILED"; failures=$((failures + 1)); }
fi
bench infer infer --object "$object" $([[ $quick -eq 1 ]] && echo --k-test 1 --per-patch-pixels 64)

say "$failures step(s) failed; results in $out"
[[ $failures -eq 0 ]]
