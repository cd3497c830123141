name: taxi_dqn
env: taxi
evolved_from: taxi
budget: 5 seeds x 100 episodes per reward; PPO 200k frames; our DQN (SB3's settings)
  200k frames; SB3 DQN 100k frames
paper_budget: DQN 2M steps
bounds:
- 0
- null
evolved: best
labels:
  expr:-1.0: -1 per step (the paper's evolved)
compare:
  overrides:
  - seeds=5
  - eval_episodes=100
  - algo.frames=200000
  rewards:
  - original
  - expr:-1.0
dqn:
  overrides:
  - algo=dqn
  - seeds=5
  - eval_episodes=100
  - algo.frames=200000
  - algo.lr=1.0e-4
  - algo.target_update=2500
  - algo.updates_per_batch=8
  - algo.exploration_fraction=0.1
  - algo.batch_size=32
  - algo.learning_starts=100
  rewards:
  - original
  - expr:-1.0
sb3_dqn:
  frames: 100000
  seeds: 5
  eval_episodes: 100
  rewards:
  - original
  - expr:-1.0
  settings: {}
command: python recipes/reproduce.py result=taxi_dqn
