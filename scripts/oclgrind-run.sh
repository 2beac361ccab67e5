#!/usr/bin/env bash
# Runs one command (a test executable and its arguments) on Oclgrind, the OpenCL simulator, with
# its data-race and API checks on; used by the "oclgrind" CTest label (tests/CMakeLists.txt) and
# scripts/oclgrind-tests.sh. Oclgrind's ICD is registered for this command only: OCL_ICD_VENDORS
# points at a temporary folder holding one .icd file that names Debian's liboclgrind-rt-icd.so, so
# the ICD loader sees Oclgrind alone and normal device selection elsewhere is unaffected;
# CLPS_DEVICE=Oclgrind selects it.
#
# Fails (status 1) when the command fails or when Oclgrind reported anything: every report
# (invalid or out-of-bounds access, data race, API error, unsupported instruction, fatal error)
# goes to the log file OCLGRIND_LOG, which must stay empty; it is printed on failure.
#
# Not enabled: OCLGRIND_UNINITIALIZED. Oclgrind 21.10's uninitialised-value plugin stops with a
# fatal error ("Unsupported instruction: freeze") on code its own compiler emits at the default
# optimisation level, for kernels as simple as heatmap_target.
#
# Environment: OCLGRIND_ICD overrides the library's path; OCLGRIND_NUM_THREADS as in Oclgrind;
# OCLGRIND_BESIDE_SYSTEM_ICDS=1 registers the system's ICDs (/etc/OpenCL/vendors) too and leaves
# CLPS_DEVICE as it is (a test that runs on PoCL and checks Oclgrind beside it).
set -uo pipefail

if [[ $# -lt 1 ]]; then
  echo "usage: $0 COMMAND [ARGS...]" >&2
  exit 2
fi

icd=${OCLGRIND_ICD:-}
if [[ -z "$icd" ]]; then
  for candidate in /usr/lib/oclgrind/liboclgrind-rt-icd.so /usr/lib/x86_64-linux-gnu/oclgrind/liboclgrind-rt-icd.so \
      $(dpkg -L oclgrind 2>/dev/null | grep 'liboclgrind-rt-icd\.so$'); do
    if [[ -f "$candidate" ]]; then icd=$candidate; break; fi
  done
fi
if [[ -z "$icd" || ! -f "$icd" ]]; then
  echo "oclgrind-run: Oclgrind's ICD library (liboclgrind-rt-icd.so) not found; install Debian's oclgrind" \
       "(scripts/bootstrap.sh) or set OCLGRIND_ICD" >&2
  exit 1
fi

tmp=$(mktemp -d "${TMPDIR:-/tmp}/clps-oclgrind.XXXXXX")
trap 'rm -rf "$tmp"' EXIT
echo "$icd" > "$tmp/oclgrind.icd"
log="$tmp/oclgrind.log"
device=Oclgrind
if [[ "${OCLGRIND_BESIDE_SYSTEM_ICDS:-}" == 1 ]]; then
  cp /etc/OpenCL/vendors/*.icd "$tmp/" 2>/dev/null || true
  device=${CLPS_DEVICE:-Oclgrind}
fi

OCL_ICD_VENDORS="$tmp" OCL_ICD_FILENAMES="" CLPS_DEVICE="$device" \
  OCLGRIND_DATA_RACES=1 OCLGRIND_UNIFORM_WRITES=1 OCLGRIND_CHECK_API=1 OCLGRIND_LOG="$log" \
  "$@"
status=$?

if [[ -s "$log" ]]; then
  echo "oclgrind-run: Oclgrind reported problems ($(grep -c -E '^[A-Z][^\t].*' "$log") report lines):" >&2
  # One line per kind of report with its count, then the first reports in full.
  grep -E '^(Invalid|Write-write|Read-write|Uninitialized|Oclgrind|OCLGRIND|Work-group|Unsupported|Undefined|Work-item|Kernel:|	Kernel:)' "$log" \
    | sed 's/ at .*//; s/address 0x[0-9a-f]*/address .../; s/of size [0-9]*/of size N/' | sort | uniq -c | sort -rn | head -40 >&2
  echo "---- first reports ----" >&2
  head -c 12000 "$log" >&2
  [[ $status -eq 0 ]] && status=1
elif [[ $status -ne 0 ]]; then
  echo "oclgrind-run: the command exited with status $status (no Oclgrind report)" >&2
fi
exit $status
