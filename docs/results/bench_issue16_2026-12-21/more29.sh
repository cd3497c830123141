#!/bin/bash
cd /work/dev
B="bench/bench_population.py --k 16 --num-envs 16 --frames-per-batch 2048 --minibatch-size 64 --processes 2"
run() { echo "=== $* $(date +%T)"; PYTHONPATH=/work/dev /work/main/.venv/bin/python $B "$@" 2>&1 | grep -v "USDT\|WARNING\|^$\|^: compiler"; }
run --task hopper --frames 32768 --sequential-runs 2 --sb3
run --task ant --frames 8192 --sequential-runs 1 --sb3 --compile
run --task humanoid_standup --frames 8192 --sequential-runs 1 --sb3 --compile
run --task humanoid --frames 8192 --sequential-runs 1 --sb3 --compile
run --task humanoid --frames 8192 --sequential-runs 0
echo "=== done $(date +%T)"
