#!/bin/bash
# issue 36, 2026-12-24: Hopper population runs (compile auto, the default), then the wrapper bench, each alone:
# run between two results of issue 35's re-run, nothing else on the machine. The first set (16:07-16:16) ran
# bench_population.py as it was at 0a5ed32 (no probe around the SB3 run); the second set (benches_b.log) at
# a6793f8, which probes the SB3 run's span too and prints the ratio at one machine speed.
cd "$(git rev-parse --show-toplevel)"  # the repository root
P="--k 16 --frames 32768 --num-envs 16 --frames-per-batch 2048 --minibatch-size 64 --sequential-runs 1 --sb3 --processes 2"
for i in 1 2 3; do
  echo "=== hopper 32k run $i $(date +%T) load $(cut -d' ' -f1 /proc/loadavg)"
  .venv/bin/python bench/bench_population.py --task hopper $P 2>&1 | grep -v -i warning
done
for i in 1 2 3; do
  echo "=== wrapper run $i $(date +%T) load $(cut -d' ' -f1 /proc/loadavg)"
  .venv/bin/python bench/bench_wrapper.py 2>&1 | grep -v -i warning
done
echo "=== done $(date +%T)"
