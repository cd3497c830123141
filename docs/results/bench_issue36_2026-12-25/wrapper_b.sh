#!/bin/bash
# issue 36, 2026-12-25 (10:00): three runs of the wrapper bench on the current code, alone
cd "$(git rev-parse --show-toplevel)"
for r in 1 2 3; do
  echo "== run $r $(date +%T) load $(cut -d' ' -f1 /proc/loadavg)"
  .venv/bin/python bench/bench_wrapper.py --tasks taxi,hopper
done
echo DONE
