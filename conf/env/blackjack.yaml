# @package _global_
# Task 'blackjack' (revolverl.tasks). Features, metric and original reward: revolverl/tasks/.
env:
  name: blackjack
  options: {}            # task factory options, e.g. {derived_blocks: true}
  quick_frames: 100000       # algo.frames under experiment=quick
algo:
  num_envs: 8
  minibatch_size: 256
  epochs: 4
  entropy_coeff: 0.01
