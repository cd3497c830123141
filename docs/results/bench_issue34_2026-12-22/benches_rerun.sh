#!/bin/bash
# issue 34, 2026-12-22: benches.sh's three Hopper runs were all rejected by the drift probe (the VM's
# speed moved beyond +-15% during a span), so Hopper is rerun twice (issue 36: at most twice), alone
cd "$(git rev-parse --show-toplevel)"  # the repository root
P="--k 16 --frames 32768 --num-envs 16 --frames-per-batch 2048 --minibatch-size 64 --sequential-runs 1 --sb3 --processes 2"
echo "=== commit $(git rev-parse --short HEAD)"
for i in 1 2; do
  echo "=== hopper 32k rerun $i $(date +%T) load $(cut -d' ' -f1 /proc/loadavg)"
  .venv/bin/python bench/bench_population.py --task hopper $P 2>&1 | grep -v -i warning
done
echo "=== done $(date +%T)"
