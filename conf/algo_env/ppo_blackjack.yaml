# @package algo
# blackjack's PPO settings (same for every reward)
# Selected by `- optional algo_env: ${algo}_${env}` in the recipe's defaults.
num_envs: 8
minibatch_size: 256
epochs: 4
entropy_coeff: 0.01
