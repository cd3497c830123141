# @package _global_
# Task 'cartpole' (revolverl.tasks). Features, metric and original reward: revolverl/tasks/.
env:
  name: cartpole
  options: {}            # task factory options, e.g. {derived_blocks: true}
  quick_frames: 100000       # algo.frames under experiment=quick
algo:
  num_envs: 8
  minibatch_size: 256
  epochs: 4
