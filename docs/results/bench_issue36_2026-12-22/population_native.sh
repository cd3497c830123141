#!/bin/bash
# issue 36 / 34 benches, alone, one after another
cd "$(git rev-parse --show-toplevel)"  # the repository root
for i in 1 2 3; do
  echo "=== hopper 32k run $i $(date +%T) load $(cut -d' ' -f1 /proc/loadavg)"
  .venv/bin/python bench/bench_population.py --task hopper --k 16 --frames 32768 --num-envs 16 --frames-per-batch 2048 --minibatch-size 64 --sequential-runs 1 --sb3 --processes 2 2>&1 | grep -v Warning
done
echo "=== hopper 8k $(date +%T) load $(cut -d' ' -f1 /proc/loadavg)"
.venv/bin/python bench/bench_population.py --task hopper --k 16 --frames 8192 --num-envs 16 --frames-per-batch 2048 --minibatch-size 64 --sequential-runs 1 --sb3 --processes 2 2>&1 | grep -v Warning
for i in 1 2 3; do
  echo "=== native env run $i $(date +%T)"
  .venv/bin/python bench/bench_native_env.py 2>&1 | tail -4
done
echo "=== done $(date +%T)"
