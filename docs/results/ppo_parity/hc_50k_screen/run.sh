#!/bin/bash
# issue 34, 2026-12-22 17:47: HalfCheetah at 50k, seeds 700-704 (not the evaluation seeds 800-809): the new
# default (no observation normalisation) against the same with normalisation on, one stream per variant
cd "$(git rev-parse --show-toplevel)"
for v in ours_normal_no_norm_no_anneal ours_normal_no_anneal; do
  PARITY_COMMIT=25f0120cf37030c8e2a09fb979bbcae49420311e .venv/bin/python bench/bench_parity.py --task half_cheetah --frames 50000 --seeds 700-704 \
      --episodes 10 --variants $v --out docs/results/ppo_parity/hc_50k_screen > /tmp/hc_screen_$v.log 2>&1 &
done
wait
