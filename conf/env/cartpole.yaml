# @package _global_
# Task 'cartpole' (revolverl.tasks). Features, metric and original reward: revolverl/tasks/.
env:
  name: cartpole
  options: {}            # task factory options
  quick_frames: 50000    # algo.frames under experiment=quick
algo:                    # CartPole's PPO settings (RL Baselines3 Zoo's tuned ones; same for every reward)
  num_envs: 8
  frames_per_batch: 256  # 32 steps x 8 envs
  minibatch_size: 256
  epochs: 20
  lr: 1.0e-3
  gamma: 0.98
  lmbda: 0.8
