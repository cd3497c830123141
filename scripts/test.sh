#!/usr/bin/env bash
# Install everything into ./.venv (scripts/setup.sh) and run the lint, the docs build and the test suite.
# Extra arguments go to pytest, e.g. `bash scripts/test.sh -m slow` for the long learning checks.
# Tests run in parallel (pytest-xdist), one worker per core up to 4, and the tests that share a module
# fixture (marked `xdist_group`) on one worker, which builds it once; PYTEST_WORKERS=0 runs them
# in this process (e.g. to debug one). The 20 slowest tests are listed at the end, to keep CI in budget.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
.venv/bin/ruff check .
.venv/bin/ruff format --check .
.venv/bin/lint-imports  # the layers contract (pyproject.toml [tool.importlinter]): an upward import fails
# the documentation site: a broken link, page or reference fails the build (mkdocs.yml: strict)
site_dir="$(mktemp -d)"
trap 'rm -rf "$site_dir"' EXIT
NO_MKDOCS_2_WARNING=1 .venv/bin/mkdocs build --strict --site-dir "$site_dir"
.venv/bin/python -m pytest -n "${PYTEST_WORKERS:-auto}" --maxprocesses 4 --dist loadgroup --durations=20 "$@"
