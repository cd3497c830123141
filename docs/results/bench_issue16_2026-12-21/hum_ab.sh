#!/bin/bash
# Humanoid, K=16 as 2 x 8, the paper's PPO, 8k frames per learner; alternated
cd /work/dev
run() { echo "=== $1 $2 $(date +%T)"; PYTHONPATH=/work/$1 /work/main/.venv/bin/python bench/bench_population.py --task humanoid --k 16 --frames 8192 --num-envs 16 --frames-per-batch 2048 --minibatch-size 64 --sequential-runs 0 --processes 2 $2 2>&1 | grep -v USDT; }
run dev --compile   # also warms the disk cache
for i in 1 2; do run dev ""; run dev --compile; run main ""; done
echo "=== done $(date +%T)"
