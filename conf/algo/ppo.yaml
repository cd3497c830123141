# PPO (revolverl.rl.PPOConfig). Every key, its type, its default and whether the paper gives it
# (frames 1M and frames_per_batch 2048 only; the rest are ours) are declared there, once;
# `ppo_schema` is that dataclass's defaults (stored by recipes/_common.py). Every reward of a task
# trains with the same settings; a task's own are in conf/algo_env/ppo_<env>.yaml.
defaults:
  - ppo_schema
  - _self_

name: ppo
