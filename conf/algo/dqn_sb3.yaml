# Our DQN with stable-baselines3's DQN settings (the one place of them for the result configs; SB3's own DQN
# is algo=sb3_dqn, revolverl.rl.SB3DQNConfig): lr 1e-4, target update every 10k frames (2500 gradient steps at one
# step per 4 frames), exploration over 10% of training, batch 32. python recipes/compare.py env=taxi algo=dqn_sb3
defaults:
  - dqn
  - _self_

lr: 1.0e-4
target_update: 2500
updates_per_batch: 8
exploration_fraction: 0.1
batch_size: 32
learning_starts: 100
