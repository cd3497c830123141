# recipes/train.py: one training run (PPO, or algo=dqn) with one reward.
defaults:
  - train_schema   # reward, seed: declared in revolverl.api.config.TrainConfig
  - algo: ppo
  - env: cartpole
  - optional algo_env: ${algo}_${env}   # the task's settings for this learner (conf/algo_env/)
  - optional experiment: null
  - _self_

# Top-level keys (TrainConfig): reward (original | no_penalty | expr:<prefix expression> |
# file:<reward json>), seed.

hydra:
  run:
    dir: outputs/train/${env.name}/${now:%Y-%m-%d_%H-%M-%S}
  sweep:
    dir: multirun/train/${now:%Y-%m-%d_%H-%M-%S}
    subdir: ${hydra.job.num}
  job:
    chdir: false
