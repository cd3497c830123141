name: levers_hopper
env: hopper
budget: 3 arms (plain, seeded, reward_scale) x 3 GP seeds x 16 programs x 4 generations
  (population jobs, halving) x 1 seed x 30k frames, validation 4 programs + original
  x 3 seeds x 30k
paper_budget: not in the paper
bounds: null
ablation:
  arms:
    plain: []
    seeded:
    - gp.seed_programs=[original]
    reward_scale:
    - algo.normalize_reward=true
  gp_seeds:
  - 0
  - 1
  - 2
  evolve:
  - experiment=quick
  - gp.pop=16
  - gp.generations=4
  - evaluator.batch=16
  - gp.fidelity.kind=halving
  - algo.frames=30000
  - algo.compile=false
command: python recipes/reproduce.py result=levers_hopper progress=false
