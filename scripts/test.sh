#!/usr/bin/env bash
# Install everything into ./.venv (scripts/setup.sh) and run the lint and the test suite.
# Extra arguments go to pytest, e.g. `bash scripts/test.sh -m slow` for the long learning checks.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
.venv/bin/ruff check .
.venv/bin/ruff format --check .
.venv/bin/python -m pytest "$@"
