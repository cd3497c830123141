# DQN (revolverl.rl.DQNConfig), for discrete-action tasks: the paper's cross-algorithm check on Taxi.
# The paper gives no DQN settings: every default is ours, declared (and documented) in DQNConfig;
# `dqn_schema` is that dataclass's defaults (stored by recipes/_common.py).
defaults:
  - dqn_schema
  - _self_

name: dqn
