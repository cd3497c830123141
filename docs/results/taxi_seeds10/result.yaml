name: taxi_seeds10
env: taxi
evolved_from: taxi
budget: 2 rewards (original, the chosen program of result=taxi) x 10 seeds x 200k
  frames x 100 episodes
paper_budget: comparison 50 seeds x 1M frames
evolved: best
compare:
  overrides:
  - seeds=10
  - eval_episodes=100
  - algo.frames=200000
  - algo.compile=false
  - +learner=pre_parity
  rewards:
  - original
command: python recipes/reproduce.py result=taxi_seeds10 progress=false
bounds:
- 0.0
- null
