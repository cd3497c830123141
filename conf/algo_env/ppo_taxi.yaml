# @package algo
# Taxi's PPO settings (same for every reward): sparse, discrete. 64 envs and lr 1e-3 learn a
# -1-per-step reward to near-optimal in 200k frames (F_post 186 of at most ~190); the original
# reward still never delivers (the paper's finding), at this budget and at 1M frames.
# Selected by `- optional algo_env: ${algo}_${env}` in the recipe's defaults.
num_envs: 64
lr: 1.0e-3
minibatch_size: 256
epochs: 4
entropy_coeff: 0.01
# the annealed rate and the observation normalisation it was tuned with (the defaults before issue 34)
anneal_lr: true
normalize_obs: true
