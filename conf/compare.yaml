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

# rewards: [original]   each: original | no_penalty | expr:<prefix expression> | file:<reward json> | lisr | eorp
#                       | relara | rosa; the first is the reference
# seeds: 3              training seeds per reward, 1000 seed + 500 + i: never an evolve's (paper: 10 to 50)
# seed: 0
# eval_episodes: 100    greedy episodes per trained policy (F_post, TAC, control costs; paper's Fig. 6: 100)
# threshold: 0.9        learning speed: frames to reach this fraction of the way to the final fitness (ours)
# permutations: 100000  permutation test (paper: 10^5)
# resume: null          a compare run directory: trainings already in its runs.jsonl are kept

hydra:
  run:
    dir: outputs/compare/${env.name}/${now:%Y-%m-%d_%H-%M-%S}
  sweep:
    dir: multirun/compare/${now:%Y-%m-%d_%H-%M-%S}
    subdir: ${hydra.job.num}_${env.name}
  job:
    chdir: false
