# @package _global_
# Task 'taxi' (revolverl.tasks). Features, metric and original reward: revolverl/tasks/.
env:
  name: taxi
  options:
    native: true         # batched torch simulator (revolverl.envs.native); false: gymnasium envs
  quick_frames: 200000   # algo.frames under experiment=quick
