# recipes/evolve.py: the GP outer loop.
defaults:
  - evolve_schema   # seed, resume, compare_original: declared in revolverl.api.config.EvolveConfig
  - algo: ppo
  - env: taxi
  - optional algo_env: ${algo}_${env}   # the task's settings for this learner (conf/algo_env/)
  - gp: default
  - fitness: default
  - evaluator: processes
  - logger: wandb
  - _self_
  - optional experiment: null   # last: an experiment overrides the keys below too

# seed: 0                  drives the GP and the training seeds 1000 seed + i
# resume: null             a run directory to continue
# compare_original: false  after the search, train the original reward on the same seeds, for reference

hydra:
  run:
    dir: outputs/evolve/${env.name}/${now:%Y-%m-%d_%H-%M-%S}
  sweep:
    dir: multirun/evolve/${now:%Y-%m-%d_%H-%M-%S}
    subdir: ${hydra.job.num}_${env.name}_seed${seed}
  job:
    chdir: false
