# @package _global_
# Task 'cartpole' (revolverl.tasks). Features, metric and original reward: revolverl/tasks/.
env:
  name: cartpole
  options:
    native: true         # the native torch simulator (revolverl.envs.simulators.native); false: gymnasium envs
  quick_frames: 50000    # algo.frames under experiment=quick
  rates:                 # frames/s per worker on the 2-core dev machine, for the evolve's time estimate
    population: 16300     # (bench/README.md: one population of 16, 2026-12-17, and ppo.train)
    single: 2200
