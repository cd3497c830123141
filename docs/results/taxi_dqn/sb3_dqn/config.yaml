env:
  name: taxi
rewards:
- original
- expr:mul(-0.5002, 0.4232)
- expr:-1.0
seeds: 5
seed: 0
eval_episodes: 100
threshold: 0.9
permutations: 100000
algo:
  name: sb3_dqn
  frames: 100000
  threads: 1
  learning_rate: 0.0001
  target_update_interval: 10000
  exploration_fraction: 0.1
