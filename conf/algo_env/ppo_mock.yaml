# @package algo
# mock's PPO settings (same for every reward)
# Selected by `- optional algo_env: ${algo}_${env}` in the recipe's defaults.
num_envs: 4
minibatch_size: 256
epochs: 2
# the annealed rate and the observation normalisation it was tuned with (the defaults before issue 34)
anneal_lr: true
normalize_obs: true
