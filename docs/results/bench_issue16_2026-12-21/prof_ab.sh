#!/bin/bash
# A/B phase profile, Humanoid K=8, one physics thread; alternated trees
cd /work/dev
for i in 1 2; do for tree in main dev; do
  echo "=== $tree $i $(date +%T)"
  PYTHONPATH=/work/$tree /work/main/.venv/bin/python bench/bench_population.py --task humanoid --k 8 --frames 8192 --num-envs 16 --frames-per-batch 2048 --minibatch-size 64 --sequential-runs 0 --physics-threads 1 --threads 1 --profile $EXTRA 2>&1 | grep -v USDT | tail -25
done; done
