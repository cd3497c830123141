# Fitness of a reward program (revolverl.api.config.FitnessConfig, where every key is declared):
#   fitness.mode   total (F_train + F_post, the paper's) | post | train (its ablation)
#   fitness.seeds  training seeds per program (the paper's: 10), 1000 seed + i (revolverl.evaluation.seeds)
#   fitness.worst  fitness of a program whose training fails or is non-finite (ours)
defaults:
  - schema
  - _self_
