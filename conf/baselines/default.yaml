# Settings of the baselines that recipes/compare.py runs by name in rewards=[...] (revolverl/baselines/):
# baselines.lisr.*, baselines.eorp.*, baselines.relara.*, baselines.rosa.*. Each key, its default and its
# source (the method's paper or official code, or ours) is declared once, in the module's `Config`;
# `schema` is those defaults (stored by recipes/_common.py). Every final policy trains with the same
# algo (PPO), envs, seeds and algo.frames. Departures from the papers: docs/baselines.md.
defaults:
  - schema
  - _self_
