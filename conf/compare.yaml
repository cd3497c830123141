# recipes/compare.py: train several rewards on the same seeds and compare them (the paper's evaluation).
defaults:
  - compare_schema   # the keys below: declared in revolverl.api.config.CompareConfig
  - algo: ppo
  - env: taxi
  - optional algo_env: ${algo}_${env}   # the task's settings for this learner (conf/algo_env/)
  - baselines: default   # settings of rewards=[lisr,eorp,relara,rosa] (conf/baselines/)
  - evaluator: processes
  - logger: wandb
  - optional experiment: null
  - _self_

# Top-level keys (CompareConfig): rewards (each original | no_penalty | expr:<prefix expression> |
# file:<reward json> | lisr | eorp | relara | rosa; the first is the reference), seeds (per reward:
# 1000 seed + 500 + i, never an evolve's training seeds), seed, eval_episodes (greedy episodes per
# trained policy), threshold (learning speed), permutations, resume (a compare run to continue).

hydra:
  run:
    dir: outputs/compare/${env.name}/${now:%Y-%m-%d_%H-%M-%S}
  sweep:
    dir: multirun/compare/${now:%Y-%m-%d_%H-%M-%S}
    subdir: ${hydra.job.num}_${env.name}
  job:
    chdir: false
