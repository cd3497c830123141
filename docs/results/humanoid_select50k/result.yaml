name: humanoid_select50k
env: humanoid
budget: evolve 3 GP seeds x 16 programs x 4 generations (population jobs, halving)
  x 1 seed x 30k frames, validation 4 programs + original x 3 seeds x 50k; comparison
  2 rewards x seeds 1500-1504 x 50k frames x 100 episodes
paper_budget: evolve 50 programs x 100 generations x 10 seeds x 1M frames; comparison
  50 seeds x 1M frames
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
- select.frames=50000
evolved: best
compare:
  overrides:
  - seed=1
  - seeds=5
  - eval_episodes=100
  - algo.frames=50000
  - algo.compile=false
  rewards:
  - original
command: python recipes/reproduce.py result=humanoid_select50k progress=false
bounds: null
