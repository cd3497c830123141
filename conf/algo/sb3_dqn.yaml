# stable-baselines3's DQN (revolverl.rl.SB3DQNConfig) through EvolvedRewardWrapper, for discrete-action tasks
# with a Box or Discrete observation (taxi, cartpole): the independent learner of the DQN cross-check. SB3's
# defaults but lr 1e-4, target update 10k steps, exploration fraction 0.1; other DQN arguments go in
# `settings` (algo.settings.learning_starts=1000). `sb3_dqn_schema` is that dataclass's defaults (stored
# by recipes/_common.py). python recipes/compare.py env=taxi algo=sb3_dqn
defaults:
  - sb3_dqn_schema
  - _self_

name: sb3_dqn
