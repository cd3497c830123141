# @package algo
# CartPole's PPO settings (RL Baselines3 Zoo's tuned ones; same for every reward)
# Selected by `- optional algo_env: ${algo}_${env}` in the recipe's defaults.
num_envs: 8
frames_per_batch: 256  # 32 steps x 8 envs
minibatch_size: 256
epochs: 20
lr: 1.0e-3
gamma: 0.98
lmbda: 0.8
# the annealed rate and the observation normalisation it was tuned with (the defaults before issue 34)
anneal_lr: true
normalize_obs: true
