#!/bin/bash
cd /work/dev
for extra in "" "algo.compile=true"; do
  echo "=== evolve ant quick batch=8 gen=1 $extra $(date +%T)"
  s=$(date +%s)
  PYTHONPATH=/work/dev /work/main/.venv/bin/python recipes/evolve.py env=ant experiment=quick evaluator.batch=8 gp.generations=1 logger.mode=disabled $extra 2>&1 | grep -v "WARNING\|^$" | tail -30
  echo "=== wall $(( $(date +%s) - s )) s $(date +%T)"
done
