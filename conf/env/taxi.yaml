# @package _global_
# Task 'taxi' (revolverl.tasks). Features, metric and original reward: revolverl/tasks/.
env:
  name: taxi
  options:
    native: true         # the native torch simulator (revolverl.envs.simulators.native); false: gymnasium envs
  quick_frames: 200000   # algo.frames under experiment=quick
  rates:                 # frames/s per worker on the 2-core dev machine, for the evolve's time estimate
    population: 38000     # (bench/README.md: the main job's population jobs (76k frames/s on 2 workers) and single runs)
    single: 10800
