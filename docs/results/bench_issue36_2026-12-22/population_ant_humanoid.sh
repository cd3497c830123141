#!/bin/bash
# issue 36: Ant and Humanoid, one run each, alone, the paper's PPO settings, compile auto
cd "$(git rev-parse --show-toplevel)"  # the repository root
for t in ant humanoid; do
  echo "=== $t 32k $(date +%T) load $(cut -d' ' -f1 /proc/loadavg)"
  .venv/bin/python bench/bench_population.py --task $t --k 16 --frames 32768 --num-envs 16 --frames-per-batch 2048 --minibatch-size 64 --sequential-runs 1 --sb3 --processes 2 2>&1 | grep -v -i warning
done
echo "=== done $(date +%T)"
