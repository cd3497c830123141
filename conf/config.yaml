# recipes/evolve.py: the GP outer loop.
defaults:
  - evolve_schema   # seed, resume, compare_original: declared in revolverl.api.config.EvolveConfig
  - algo: ppo
  - env: taxi
  - optional algo_env: ${algo}_${env}   # the task's settings for this learner (conf/algo_env/)
  - gp: default
  - fitness: default
  - evaluator: processes
  - select: default
  - logger: wandb
  - _self_
  - optional experiment: null   # last: an experiment overrides the keys below too

# Top-level keys (EvolveConfig): seed (drives the GP, the search seeds 1000 seed + i and the validation
# seeds 1000 seed + 250 + i), resume (a run directory to continue), compare_original (with select.top_k=0
# only: after the search, the best program and the original reward again on the search's seeds).

hydra:
  run:
    dir: outputs/evolve/${env.name}/${now:%Y-%m-%d_%H-%M-%S}
  sweep:
    dir: multirun/evolve/${now:%Y-%m-%d_%H-%M-%S}
    subdir: ${hydra.job.num}_${env.name}_seed${seed}
  job:
    chdir: false
