#!/bin/bash
# issue 34, 2026-12-22: the same Hopper bench on the code before the new defaults (commit 6f984cc:
# TanhNormal, annealed rate, observation normalisation; both learners built from its PPOConfig),
# from a snapshot put first on PYTHONPATH, alone, right after benches_rerun.sh
cd "$(git rev-parse --show-toplevel)"  # the repository root
S=$(mktemp -d) && git archive 6f984cc revolverl bench | tar -x -C "$S"
P="--k 16 --frames 32768 --num-envs 16 --frames-per-batch 2048 --minibatch-size 64 --sequential-runs 1 --sb3 --processes 2"
echo "=== hopper 32k, the code of 6f984cc $(date +%T) load $(cut -d' ' -f1 /proc/loadavg)"
PYTHONPATH="$S" .venv/bin/python "$S/bench/bench_population.py" --task hopper $P 2>&1 | grep -v -i warning
echo "=== done $(date +%T)"
