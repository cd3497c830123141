#!/usr/bin/env bash
# Install everything into ./.venv (scripts/setup.sh) and run the main job.
# Today that is one PPO training with the train recipe; arguments are Hydra overrides, e.g.
#   bash scripts/run.sh env=taxi "reward='expr:-1.0'" algo.frames=1000000
# With no arguments: CartPole, original reward, the quick budget (about a minute on 2 CPU cores).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
if [ "$#" -eq 0 ]; then
  set -- env=cartpole experiment=quick
fi
exec .venv/bin/python recipes/train.py "$@"
