name: taxi_dqn_500k
env: taxi
budget: our DQN (SB3's settings) 6 seeds x 500k frames x 100 episodes, -1.0 only
paper_budget: DQN 500k steps
bounds:
- 0
- null
labels:
  expr:-1.0: -1 per step (the paper's evolved)
dqn:
  overrides:
  - algo=dqn
  - seeds=6
  - eval_episodes=100
  - algo.frames=500000
  - algo.lr=1.0e-4
  - algo.target_update=2500
  - algo.updates_per_batch=8
  - algo.exploration_fraction=0.1
  - algo.batch_size=32
  - algo.learning_starts=100
  rewards:
  - expr:-1.0
command: python recipes/reproduce.py result=taxi_dqn_500k
