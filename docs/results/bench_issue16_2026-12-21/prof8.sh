#!/bin/bash
# the update's share per task, compiled, one population of 16 (the bench's --profile second run)
cd /work/dev
for t in hopper half_cheetah swimmer inverted_pendulum inverted_double_pendulum ant humanoid humanoid_standup; do
  echo "=== $t $(date +%T)"
  PYTHONPATH=/work/dev /work/main/.venv/bin/python bench/bench_population.py --task $t --k 16 --frames 8192 --num-envs 16 --frames-per-batch 2048 --minibatch-size 64 --sequential-runs 0 --compile --profile 2>&1 | grep -v "USDT\|WARNING\|^$\|^: compiler"
done
echo "=== done $(date +%T)"
