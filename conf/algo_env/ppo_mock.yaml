# @package algo
# mock's PPO settings (same for every reward)
# Selected by `- optional algo_env: ${algo}_${env}` in the recipe's defaults.
num_envs: 4
minibatch_size: 256
epochs: 2
