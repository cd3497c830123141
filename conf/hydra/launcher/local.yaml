# Hydra multirun jobs in parallel on this machine (hydra-joblib-launcher, extra `launchers`):
#   python recipes/evolve.py -m hydra/launcher=local env=taxi,blackjack seed=0,1
# Each job runs its own evaluator: give each fewer workers (evaluator.workers) when jobs share the cores.
defaults:
  - joblib
n_jobs: 2
