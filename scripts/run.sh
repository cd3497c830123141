#!/usr/bin/env bash
# Install everything into ./.venv (scripts/setup.sh: nothing to do, about a second, when
# pyproject.toml has not changed since the last install) and run the main job: an evolve run.
# Arguments are Hydra overrides of recipes/evolve.py, e.g.
#   bash scripts/run.sh env=taxi experiment=quick
#   bash scripts/run.sh env=ant gp.pop=50
# With no arguments: Taxi on the quick budget with a larger GP (24 programs, 6 generations, one
# seed, 200k frames each), 12 programs per population job (evaluator.batch: one job per core on a
# 2-core machine), successive halving (gp.fidelity.kind=halving: every new program trains 50k frames,
# the best quarter of them go on to 200k); about 5 minutes on 2 CPU cores, and the last line
# compares the best evolved reward's F_post with the original reward's.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
if [ "$#" -eq 0 ]; then
  set -- env=taxi experiment=quick gp.pop=24 gp.generations=6 evaluator.batch=12 gp.fidelity.kind=halving
fi
exec .venv/bin/python recipes/evolve.py "$@"
