name: swimmer_seeds10
env: swimmer
evolved_from: swimmer
budget: 2 rewards (original, the chosen program of result=swimmer) x 10 seeds x 50k
  frames x 100 episodes
paper_budget: comparison 50 seeds x 1M frames
evolved: best
compare:
  overrides:
  - seed=1
  - seeds=10
  - eval_episodes=100
  - algo.frames=50000
  - algo.compile=false
  rewards:
  - original
command: python recipes/reproduce.py result=swimmer_seeds10 progress=false
bounds: null
