#!/usr/bin/env bash
# Regenerates the committed test fixtures written by Python:
#   tests/fixtures/golden_unet4d_small.safetensors  (make_golden_fixture.py: the whole network in PyTorch)
#   tests/fixtures/numpy_sample.safetensors         (make_numpy_sample.py: a safetensors file written by numpy)
# One command: tools/golden/regenerate.sh. Installs what it needs first: Debian's python3-torch
# (PyTorch 1.13 for /usr/bin/python3, about 120 packages, a few minutes; no venv or pip needed).
# The outputs are deterministic for a given PyTorch build (seeded generators, float64 arithmetic).
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
repo="$(cd "$here/../.." && pwd)"
python=/usr/bin/python3

source "$here/ensure_torch.sh"
ensure_torch "$python"

mkdir -p "$repo/tests/fixtures"
"$python" "$here/make_numpy_sample.py" "$repo/tests/fixtures/numpy_sample.safetensors"
"$python" "$here/make_golden_fixture.py" "$repo/tests/fixtures/golden_unet4d_small.safetensors"
