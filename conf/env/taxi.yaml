# @package _global_
# Task 'taxi' (revolverl.tasks). Features, metric and original reward: revolverl/tasks/.
env:
  name: taxi
  options: {}            # task factory options, e.g. {derived_blocks: true}
  quick_frames: 300000       # algo.frames under experiment=quick
algo:                   # Taxi's PPO settings (same for every reward): sparse, discrete
  num_envs: 8
  minibatch_size: 256
  epochs: 4
  entropy_coeff: 0.01
