# recipes/evolve.py: the GP outer loop.
defaults:
  - algo: ppo
  - env: taxi
  - optional algo_env: ${algo}_${env}   # the task's settings for this learner (conf/algo_env/)
  - gp: default
  - fitness: default
  - evaluator: processes
  - logger: wandb
  - optional experiment: null
  - _self_

seed: 0
resume: null       # a run directory to continue

hydra:
  run:
    dir: outputs/evolve/${env.name}/${now:%Y-%m-%d_%H-%M-%S}
  sweep:
    dir: multirun/evolve/${now:%Y-%m-%d_%H-%M-%S}
    subdir: ${hydra.job.num}_${env.name}_seed${seed}
  job:
    chdir: false
