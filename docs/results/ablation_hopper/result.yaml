name: ablation_hopper
env: hopper
budget: 2 modes x 5 GP seeds x 16 programs x 6 generations (population jobs, halving)
  x 1 seed x 30k frames
paper_budget: 2 modes x 50 programs x 100 generations x 10 seeds x 1M frames (Ant,
  Humanoid)
bounds: null
ablation:
  modes:
  - total
  - post
  gp_seeds:
  - 0
  - 1
  - 2
  - 3
  - 4
  level: 1.2
  evolve:
  - experiment=quick
  - compare_original=false
  - gp.pop=16
  - gp.generations=6
  - evaluator.batch=16
  - gp.fidelity.kind=halving
  - algo.frames=30000
command: python recipes/reproduce.py result=ablation_hopper
