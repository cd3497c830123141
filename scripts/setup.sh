#!/usr/bin/env bash
# Create (or reuse) ./.venv and install RevolveRL with its extras into it; a second call with
# nothing changed installs nothing (about a second).
#
# On a machine without an NVIDIA GPU a CPU build of torch is installed first, so
# the package's open `torch>=2.5` range is already met and pip never pulls a
# multi-GB CUDA build. On a GPU machine pip picks torch as usual.
#
# The install is editable, so edits to revolverl/ need no reinstall. What does need one, a change
# of pyproject.toml or of the settings below, is detected by a stamp (.venv/.revolverl-setup:
# their hash); SETUP_FORCE=1 reinstalls anyway.
#
#   TORCH_SPEC       torch requirement used on CPU machines (default: torch==2.13.0)
#   TORCH_INDEX_URL  extra index to take torch from (e.g. PyTorch's CPU wheel index)
#   EXTRAS           extras to install (default: dev)
#   PYTHON           interpreter to create the venv with (default: python3)
set -euo pipefail
cd "$(dirname "$0")/.."
PYTHON=${PYTHON:-python3}
EXTRAS=${EXTRAS:-dev}
TORCH_SPEC=${TORCH_SPEC:-torch==2.13.0}
STAMP=.venv/.revolverl-setup

if [ ! -x .venv/bin/python ]; then
  "$PYTHON" -m venv .venv
fi
PY=.venv/bin/python
want=$( { cat pyproject.toml; echo "$EXTRAS|$TORCH_SPEC|${TORCH_INDEX_URL:-}|$PWD"; } | sha256sum | cut -d' ' -f1)
if [ "${SETUP_FORCE:-0}" != 1 ] && [ -f "$STAMP" ] && [ "$(cat "$STAMP")" = "$want" ] \
  && $PY -c "import revolverl" 2>/dev/null; then
  echo "setup: .venv is up to date (pyproject.toml and settings unchanged)"
  exit 0
fi

$PY -m pip install -q --upgrade pip setuptools wheel
if ! $PY -c "import torch" 2>/dev/null; then
  if command -v nvidia-smi >/dev/null 2>&1 && nvidia-smi -L >/dev/null 2>&1; then
    echo "setup: GPU found, installing torch from the default index"
    $PY -m pip install -q torch
  else
    echo "setup: no GPU found, installing a CPU torch ($TORCH_SPEC)"
    $PY -m pip install -q ${TORCH_INDEX_URL:+--extra-index-url "$TORCH_INDEX_URL"} "$TORCH_SPEC"
  fi
fi
$PY -m pip install -q -e ".[$EXTRAS]"
$PY -c "import torch, revolverl; print('setup: revolverl', revolverl.__version__, '| torch', torch.__version__, '| CUDA', torch.version.cuda)"
echo "$want" > "$STAMP"
