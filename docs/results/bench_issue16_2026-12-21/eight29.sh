#!/bin/bash
# all eight MuJoCo tasks, the table's command with --compile (default warm-up: one rollout), each alone
cd /work/dev
for t in hopper half_cheetah swimmer inverted_pendulum inverted_double_pendulum ant humanoid humanoid_standup; do
  echo "=== $t $(date +%T)"
  PYTHONPATH=/work/dev /work/main/.venv/bin/python bench/bench_population.py --task $t --k 16 --frames 8192 --num-envs 16 --frames-per-batch 2048 --minibatch-size 64 --sequential-runs 2 --sb3 --processes 2 --compile 2>&1 | grep -v USDT
done
for i in 1 2; do
  echo "=== humanoid repeat $i $(date +%T)"
  PYTHONPATH=/work/dev /work/main/.venv/bin/python bench/bench_population.py --task humanoid --k 16 --frames 8192 --num-envs 16 --frames-per-batch 2048 --minibatch-size 64 --sequential-runs 0 --processes 2 --compile 2>&1 | grep -v USDT
done
echo "=== done $(date +%T)"
