#!/usr/bin/env bash
# The PyTorch peer benchmark in one command: installs Debian's PyTorch for /usr/bin/python3 when
# missing (tools/golden/ensure_torch.sh), then runs bench/peer/pytorch_peer.py (JSON on stdout;
# arguments are passed on, e.g. --seconds 10).
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
source "$here/../../tools/golden/ensure_torch.sh"
ensure_torch /usr/bin/python3
exec /usr/bin/python3 "$here/pytorch_peer.py" "$@"
