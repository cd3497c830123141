name: reward_scale_taxi
env: taxi
budget: 2 arms (plain, reward_scale) x 3 GP seeds x 24 programs x 6 generations (halving)
  x 1 seed x 200k frames, validation 4 programs + original x 3 seeds x 200k
paper_budget: not in the paper
bounds:
- 0
- null
ablation:
  arms:
    plain: []
    reward_scale:
    - algo.normalize_reward=true
  gp_seeds:
  - 0
  - 1
  - 2
  evolve:
  - experiment=quick
  - gp.pop=24
  - gp.generations=6
  - evaluator.batch=12
  - gp.fidelity.kind=halving
  - algo.frames=200000
  - algo.compile=false
command: python recipes/reproduce.py result=reward_scale_taxi progress=false
