#!/usr/bin/env bash
# Install the platform from a clone: `tools/install.sh` (core) or `tools/install.sh --dev` (with tests).
# PyTorch: if none is installed, take $OVNAV_TORCH (default torch==2.13.0, the CPU build that these
# machines keep on local disk). Install your own torch first (a CUDA build, a Jetson wheel) to keep it.
set -euo pipefail
cd "$(dirname "$0")/.."
PYTHON=${PYTHON:-python3}
extras=""
[ "${1:-}" = "--dev" ] && extras="[dev]"
if ! "$PYTHON" -c "import torch" 2>/dev/null; then
  "$PYTHON" -m pip install -q "${OVNAV_TORCH:-torch==2.13.0}"
fi
"$PYTHON" -m pip install -q -e ".${extras}"
