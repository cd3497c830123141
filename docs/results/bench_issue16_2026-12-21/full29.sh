#!/bin/bash
cd /work/dev
echo "=== humanoid 32k compile $(date +%T)"
PYTHONPATH=/work/dev /work/main/.venv/bin/python bench/bench_population.py --task humanoid --k 16 --frames 32768 --num-envs 16 --frames-per-batch 2048 --minibatch-size 64 --sequential-runs 1 --sb3 --processes 2 --compile 2>&1 | grep -v USDT
echo "=== hopper 32k compile $(date +%T)"
PYTHONPATH=/work/dev /work/main/.venv/bin/python bench/bench_population.py --task hopper --k 16 --frames 32768 --num-envs 16 --frames-per-batch 2048 --minibatch-size 64 --sequential-runs 2 --sb3 --processes 2 --compile 2>&1 | grep -v USDT
echo "=== done $(date +%T)"
