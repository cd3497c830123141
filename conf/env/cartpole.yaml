# @package _global_
# Task 'cartpole' (revolverl.tasks). Features, metric and original reward: revolverl/tasks/.
env:
  name: cartpole
  options:
    native: true         # the native torch simulator (revolverl.envs.simulators.native); false: gymnasium envs
  quick_frames: 50000    # algo.frames under experiment=quick
