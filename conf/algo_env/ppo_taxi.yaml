# @package algo
# Taxi's PPO settings (same for every reward): sparse, discrete
# Selected by `- optional algo_env: ${algo}_${env}` in the recipe's defaults.
num_envs: 8
minibatch_size: 256
epochs: 4
entropy_coeff: 0.01
