#!/bin/bash
# issue 34, 2026-12-22: the speed benches with the new PPO defaults (algo.dist=normal, a constant rate,
# no observation normalisation), each alone (the parity streams stopped with SIGSTOP for the span):
# bench_population 2 x 8 on Hopper x3, Ant and Humanoid once each, then bench_ppo once.
cd "$(git rev-parse --show-toplevel)"  # the repository root
P="--k 16 --frames 32768 --num-envs 16 --frames-per-batch 2048 --minibatch-size 64 --sequential-runs 1 --sb3 --processes 2"
echo "=== commit $(git rev-parse --short HEAD)"
for t in hopper hopper hopper ant humanoid; do
  echo "=== $t 32k $(date +%T) load $(cut -d' ' -f1 /proc/loadavg)"
  .venv/bin/python bench/bench_population.py --task $t $P 2>&1 | grep -v -i warning
done
echo "=== bench_ppo $(date +%T) load $(cut -d' ' -f1 /proc/loadavg)"
.venv/bin/python bench/bench_ppo.py 2>&1 | grep -v -i warning
echo "=== done $(date +%T)"
