#!/usr/bin/env bash
# Install everything into ./.venv (scripts/setup.sh) and run the main job: an evolve run.
# Arguments are Hydra overrides of recipes/evolve.py, e.g.
#   bash scripts/run.sh env=taxi experiment=quick
#   bash scripts/run.sh env=ant gp.pop=50
# With no arguments: CartPole on the quick budget (8 programs, 4 generations, 50k frames each;
# about 4 minutes on 2 CPU cores).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
if [ "$#" -eq 0 ]; then
  set -- env=cartpole experiment=quick
fi
exec .venv/bin/python recipes/evolve.py "$@"
