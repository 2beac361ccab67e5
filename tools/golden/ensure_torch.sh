# Sourced by tools/golden/regenerate.sh and bench/peer/run_peer.sh: ensure_torch PYTHON makes
# `import torch, numpy` work for PYTHON (/usr/bin/python3), installing Debian's python3-torch
# with apt-get when it does not (as root, or through sudo).
ensure_torch() {
  local python="$1"
  if "$python" -c "import torch, numpy" 2>/dev/null; then return 0; fi
  echo "installing python3-torch (Debian's PyTorch for $python) ..." >&2
  local sudo=""
  if [ "$(id -u)" != 0 ]; then sudo="sudo"; fi
  $sudo apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends python3-torch python3-numpy >&2
  "$python" -c "import torch, numpy" || { echo "PyTorch still not importable by $python" >&2; return 1; }
}
