#!/bin/bash
# issue 36, afternoon of 2026-12-22: the wrapper bench x3, then Ant and Humanoid runs 2 and 3, then
# three more Hopper runs, each alone (other work on the machine stopped with SIGSTOP for the span)
cd "$(git rev-parse --show-toplevel)"  # the repository root
P="--k 16 --frames 32768 --num-envs 16 --frames-per-batch 2048 --minibatch-size 64 --sequential-runs 1 --sb3 --processes 2"
for i in 1 2 3; do
  echo "=== wrapper run $i $(date +%T) load $(cut -d' ' -f1 /proc/loadavg)"
  .venv/bin/python bench/bench_wrapper.py 2>&1 | grep -v -i warning
done
for t in ant humanoid; do
  for i in 2 3; do
    echo "=== $t 32k run $i $(date +%T) load $(cut -d' ' -f1 /proc/loadavg)"
    .venv/bin/python bench/bench_population.py --task $t $P 2>&1 | grep -v -i warning
  done
done
for i in 4 5 6; do
  echo "=== hopper 32k run $i $(date +%T) load $(cut -d' ' -f1 /proc/loadavg)"
  .venv/bin/python bench/bench_population.py --task hopper $P 2>&1 | grep -v -i warning
done
echo "=== done $(date +%T)"
