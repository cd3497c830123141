#!/bin/bash
# issue 36, 2026-12-25: the population benches, alone (nothing else on the machine), compile auto (the default),
# three adjacent rounds per task (each: SB3, then ours, every span probed), then Hopper at 8k frames per learner.
cd "$(git rev-parse --show-toplevel)"  # the repository root
P="--k 16 --num-envs 16 --frames-per-batch 2048 --minibatch-size 64 --sequential-runs 1 --sb3 --processes 2"
for task in hopper ant humanoid; do
  echo "=== $task 32k, 3 rounds $(date +%T) load $(cut -d' ' -f1 /proc/loadavg)"
  .venv/bin/python bench/bench_population.py --task $task --frames 32768 $P --rounds 3 2>&1 | grep -v -i warning
done
echo "=== hopper 8k $(date +%T) load $(cut -d' ' -f1 /proc/loadavg)"
.venv/bin/python bench/bench_population.py --task hopper --frames 8192 $P 2>&1 | grep -v -i warning
echo "=== done $(date +%T)"
