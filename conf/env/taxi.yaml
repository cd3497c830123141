# @package _global_
# Task 'taxi' (revolverl.tasks). Features, metric and original reward: revolverl/tasks/.
env:
  name: taxi
  options:
    native: true         # the native torch simulator (revolverl.envs.simulators.native); false: gymnasium envs
  quick_frames: 200000   # algo.frames under experiment=quick
