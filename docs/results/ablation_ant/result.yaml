name: ablation_ant
env: ant
budget: 2 modes x 8 GP seeds x 16 programs x 8 generations (population jobs, halving)
  x 1 seed x 30k frames
paper_budget: 2 modes x 50 programs x 100 generations x 10 seeds x 1M frames (Ant,
  Humanoid)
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
  - 5
  - 6
  - 7
  level: 2.0
  evolve:
  - experiment=quick
  - select.top_k=0
  - compare_original=false
  - gp.pop=16
  - gp.generations=8
  - evaluator.batch=16
  - gp.fidelity.kind=halving
  - algo.frames=30000
  - algo.compile=false
command: python recipes/reproduce.py result=ablation_ant progress=false
bounds: null
