#!/bin/bash
# issue 34: why SB3 leads at 200k frames on Hopper. A screen on seeds 700-702 (not the evaluation
# seeds 800-804): our default against one change at a time, the learner of the parity snapshot
cd "$(git rev-parse --show-toplevel)"
rm -rf /tmp/parity_src && mkdir -p /tmp/parity_src && git archive 6f984cc revolverl bench | tar -x -C /tmp/parity_src
PYTHONPATH=/tmp/parity_src PARITY_COMMIT=6f984cc4175be42c67e150382d2b89861fe79a8e .venv/bin/python \
  /tmp/parity_src/bench/bench_parity.py --task hopper --frames 200000 --seeds 700-702 --episodes 10 \
  --variants ours,ours_no_anneal,ours_no_norm --out docs/results/ppo_parity/hopper_200k_screen
# then seeds 703-704 for the default and ours_no_anneal only (the first three seeds pointed at annealing)
PYTHONPATH=/tmp/parity_src PARITY_COMMIT=6f984cc4175be42c67e150382d2b89861fe79a8e .venv/bin/python \
  /tmp/parity_src/bench/bench_parity.py --task hopper --frames 200000 --seeds 700-704 --episodes 10 \
  --variants ours,ours_no_anneal --out docs/results/ppo_parity/hopper_200k_screen
# then SB3's distribution (an unsquashed Normal, the env clipping) and SB3's one env, on seeds 700-702
PYTHONPATH=/tmp/parity_src PARITY_COMMIT=6f984cc4175be42c67e150382d2b89861fe79a8e .venv/bin/python \
  /tmp/parity_src/bench/bench_parity.py --task hopper --frames 200000 --seeds 700-702 --episodes 10 \
  --variants ours_normal,ours_1env --out docs/results/ppo_parity/hopper_200k_screen
# then the constant rate, SB3's distribution and no observation normalisation together (a variant of the snapshot)
PYTHONPATH=/tmp/parity_src PARITY_COMMIT=6f984cc4175be42c67e150382d2b89861fe79a8e .venv/bin/python \
  /tmp/parity_src/bench/bench_parity.py --task hopper --frames 200000 --seeds 700-704 --episodes 10 \
  --variants ours_normal_no_norm_no_anneal --out docs/results/ppo_parity/hopper_200k_screen
