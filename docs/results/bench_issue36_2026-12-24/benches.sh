#!/bin/bash
# issue 36, 2026-12-24: Hopper population runs (compile auto, the default), each alone: run between two
# results of issue 35's re-run, nothing else on the machine
cd "$(git rev-parse --show-toplevel)"  # the repository root
P="--k 16 --frames 32768 --num-envs 16 --frames-per-batch 2048 --minibatch-size 64 --sequential-runs 1 --sb3 --processes 2"
for i in 1 2 3; do
  echo "=== hopper 32k run $i $(date +%T) load $(cut -d' ' -f1 /proc/loadavg)"
  .venv/bin/python bench/bench_population.py --task hopper $P 2>&1 | grep -v -i warning
done
echo "=== done $(date +%T)"
