# @package algo
# blackjack's PPO settings (same for every reward)
# Selected by `- optional algo_env: ${algo}_${env}` in the recipe's defaults.
num_envs: 8
minibatch_size: 256
epochs: 4
entropy_coeff: 0.01
# the annealed rate and the observation normalisation it was tuned with (the defaults before issue 34)
anneal_lr: true
normalize_obs: true
